// The render driver: runs the stage graph for one image and reports each
// stage's time. Stages (names shared by logs, statistics and errors):
//   bvh.build     Embree BVH over the scene's triangles
//   camera.depth  the closest hit of every pixel's primary ray (16-wide packets)
//   lightmesh.setup  method lmm: the visibility module gets the scene (its BVH)
//   lightmesh.fill   method lmm: interpolation sets and node visibility
//   shade         formula (1) (rt) or (3) (lmm), recursion for mirrors and glass;
//                 --penumbra light builds its sets here (it has no lightmesh.fill)
//   aa            --aa > 1: the flagged pixels' sub-samples (antialias.h)
// Work is split into 16x16 tiles run by TBB; each pixel depends on nothing but
// its own rays, so the image is bit-identical for any thread count or tile order.
#pragma once
#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/scene.h"
#include "pipeline/stats.h"

namespace lmm {

class Peers;
class EmbreeKernel;
class LightMeshMethod;
struct HitBuffer;
struct Tile;

// A finished render's parts, for an observer (RenderOptions::after_render,
// e.g. tools/bench/replay.h): valid during the call only.
struct FinishedRender {
  const EmbreeKernel& kernel;     // the host's BVH (camera.depth, shade)
  const LightMeshMethod* method;  // method lmm with fixed penumbrae, else null
  const HitBuffer& hits;          // camera.depth's result
  int threads;                    // the render's worker threads
  int width, height;
  // Shades tile `t` into `image` again exactly as the shade stage did
  // (untimed; the light-mesh nodes are all known by now).
  std::function<void(const Tile& t, Image& image)> shade;
};

struct RenderOptions {
  int threads = 0;                            // 0: all cores
  const std::atomic<bool>* cancel = nullptr;  // set (e.g. by SIGINT) to stop early
  // Called now and then with the fraction done (0..1) of the stage `stage`.
  std::function<void(const char* stage, double fraction)> progress;
  // Called with what the user should know but that stops nothing (a
  // misspelt LMM_DISABLE_MODULES), as soon as it is found; unset: dropped.
  std::function<void(const std::string& warning)> warn;
  bool reverse_tile_order = false;  // tests: results must not depend on order
  // Where visibility modules are looked for; empty: ModuleRegistry's default.
  std::vector<std::filesystem::path> module_search;
  std::string module_options;  // passed to the module's create()
  // Where render.visibility, render.camera_depth and render.lightmesh.h came from, for errors:
  // the option, or the scene file's key when the option was not given.
  std::string visibility_from = "--visibility";
  std::string h_from = "render.lightmesh.h";
  std::string origin_from = "render.lightmesh.origin";
  std::string camera_depth_from = "--camera-depth";
  // Called once the image and the render's own statistics are done, inside
  // the render's thread arena, before the ray counters are summed; it may add
  // entries to stats.extra. Benchmarks replay stages with it
  // (tools/bench/replay.h). Not with `peers`: it sees this process's part.
  std::function<void(const FinishedRender&, RenderStats& stats)> after_render;
  // Benchmarks and tests: false turns the lightmesh.fill stage's stream calls
  // off (LightMeshMethod::set_streams): the same image, every segment in packets.
  bool fill_streams = true;
  // Benchmarks and tests: false turns lmm's one-value rule off
  // (LightMeshMethod::set_one_value): the same image, every set built in full.
  bool one_value = true;
  // A render shared with other processes (MPI ranks, pipeline/peers.h):
  // the same image, complete on process 0 only (the others hold their own
  // tiles); statistics merged there. Null: this process renders alone.
  Peers* peers = nullptr;
};

// Thrown when RenderOptions::cancel was set during a render.
struct RenderCancelled : std::runtime_error {
  RenderCancelled() : std::runtime_error("render cancelled") {}
};

struct RenderResult {
  Image image;
  RenderStats stats;
};

RenderResult render(const Scene& scene, const RenderOptions& opt);

}  // namespace lmm
