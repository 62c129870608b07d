// Stage replays after a render (see replay.h).
#include "tools/bench/replay.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>

#include "core/embree/embree_kernel.h"
#include "pipeline/camera_depth.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/tiles.h"

namespace lmm::bench {

namespace {

double stage_seconds(const RenderStats& st, const char* stage) {
  for (const auto& [name, sec] : st.stages)
    if (name == stage) return sec;
  return 0.0;
}

void replay_fill(const FinishedRender& r, RenderStats& st) {
  if (!r.method) return;
  const double fill_s = stage_seconds(st, "lightmesh.fill");
  const LightMeshMethod::Replay rp = r.method->replay_fill(r.hits, r.threads);
  st.extra["fill_replay"] = {{"embree_s", rp.embree_s},
                             {"fill_s", fill_s},
                             {"rays", rp.rays},
                             {"ratio", rp.embree_s > 0 ? fill_s / rp.embree_s : 0.0}};
}

// Shade again, untimed, logging every Embree query (the lazy nodes are known
// by now, so it asks the same questions minus those few), then replay the
// queries alone.
void replay_shade(const FinishedRender& r, RenderStats& st) {
  tbb::enumerable_thread_specific<RayLog> logs;
  Image scratch(r.width, r.height);
  for_each_tile(r.width, r.height, false, nullptr, nullptr, [&](const Tile& t) {
    RayLog::Scope record(&logs.local());
    r.shade(t, scratch);
  });
  std::vector<const RayLog*> all;
  for (const RayLog& l : logs) all.push_back(&l);
  std::atomic<size_t> rays{0};
  const auto t0 = std::chrono::steady_clock::now();
  tbb::parallel_for(size_t(0), all.size(), [&](size_t i) { rays += r.kernel.replay(*all[i]); });
  const double replay_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double shade_s = stage_seconds(st, "shade");
  st.extra["shade_replay"] = {{"embree_s", replay_s},
                              {"shade_s", shade_s},
                              {"rays", rays.load()},
                              {"ratio", replay_s > 0 ? shade_s / replay_s : 0.0}};
}

}  // namespace

std::function<void(const FinishedRender&, RenderStats&)> replay_stages(bool fill, bool shade) {
  if (!fill && !shade) return nullptr;
  return [fill, shade](const FinishedRender& r, RenderStats& st) {
    if (fill) replay_fill(r, st);
    if (shade) replay_shade(r, st);
  };
}

}  // namespace lmm::bench
