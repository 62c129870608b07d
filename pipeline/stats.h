// Render statistics, printed at the end of a render as pbrt and POV-Ray do and
// written by --stats-json: time per stage (names as in logs and errors), rays
// by kind, triangles, and per-stage extras (e.g. the light mesh's counters).
#pragma once
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/tracer.h"

namespace lmm {

struct RenderStats {
  std::vector<std::pair<std::string, double>> stages;  // in execution order
  RayCounters rays;
  size_t triangles = 0;
  size_t dropped_degenerate = 0;
  double render_s = 0;  // first ray to last pixel: no load, build or write
  int threads = 0;
  nlohmann::json extra = nlohmann::json::object();  // e.g. "lightmesh": {...}

  void add_stage(std::string name, double seconds) {
    stages.emplace_back(std::move(name), seconds);
  }
  nlohmann::json to_json() const;
  void print(std::FILE* out) const;
};

}  // namespace lmm
