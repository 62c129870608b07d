// Shared by the hard.* tests (tests/test_hard_*.cpp): the back ends a hard
// case runs against, and rendering a scene JSON with one of them.
//
// hard_backends() lists method rt, then method lmm with every usable
// visibility module in the build's module folder (the registry's answer, so a
// module that lands later, e.g. gl-shadowmap or vk-shadowvolume, joins every
// loop by itself). A module whose probe fails here is left out with a warning
// naming it and why; a brute-force module (kSlowModules) is left out of cases
// whose scenes are not tiny. LMM_HARD_MODULES=name,name limits the modules
// (e.g. to one being debugged).
#pragma once
#include <catch2/catch.hpp>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "core/scene.h"
#include "pipeline/module_registry.h"
#include "pipeline/render.h"
#include "tests/test_util.h"

namespace lmm::test {

struct Backend {
  std::string method;  // "rt" or "lmm"
  std::string module;  // the visibility module of lmm; "" for rt
  std::string label() const { return module.empty() ? method : method + "/" + module; }
};

// Brute-force modules: cost grows with triangles x nodes.
inline const std::vector<std::string> kSlowModules = {"reference"};

inline bool env_allows(const std::string& name) {
  const char* only = std::getenv("LMM_HARD_MODULES");
  if (!only || !*only) return true;
  std::stringstream ss(only);
  for (std::string item; std::getline(ss, item, ',');)
    if (item == name) return true;
  return false;
}

inline std::vector<Backend> hard_backends(bool tiny_scene) {
  std::vector<Backend> out{{"rt", ""}};
  ModuleRegistry reg({LMM_MODULE_DIR});
  for (const ModuleInfo& m : reg.modules()) {
    if (!m.usable || m.disabled) {
      WARN("module " << m.name << " left out: " << m.probe_message);
      continue;
    }
    bool slow = false;
    for (const std::string& s : kSlowModules) slow |= s == m.name;
    if ((slow && !tiny_scene) || !env_allows(m.name)) continue;
    out.push_back({"lmm", m.name});
  }
  return out;
}

// Loads `j` (written as DIR/scene.json, meshes beside it) and renders it with
// back end `b`.
inline Image render_with(const TempDir& d, const nlohmann::json& j, const Backend& b,
                         int threads = 2, bool reverse = false) {
  write_text(d / "scene.json", j.dump());
  Scene s = load_scene(d / "scene.json");
  s.render.method = b.method;
  if (!b.module.empty()) s.render.visibility = b.module;
  RenderOptions opt;
  opt.threads = threads;
  opt.reverse_tile_order = reverse;
  opt.module_search = {LMM_MODULE_DIR};
  return render(s, opt).image;
}

}  // namespace lmm::test
