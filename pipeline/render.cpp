// The render driver (see render.h): builds the BVH, runs camera.depth then
// shade, times every stage, and sums the per-thread ray counters.
#include "pipeline/render.h"

#include <chrono>
#include <thread>

#include <tbb/combinable.h>
#include <tbb/task_arena.h>

#include "pipeline/camera_depth.h"
#include "pipeline/camera_rays.h"
#include "backends/embree/embree_kernel.h"
#include "pipeline/tiles.h"
#include "pipeline/tracer.h"

namespace lmm {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Runs `work` while a watcher thread reports progress of `done` out of `total`.
template <class Work>
void with_progress(const RenderOptions& opt, const char* stage, int total, std::atomic<int>& done,
                   Work&& work) {
  if (!opt.progress) {
    work();
    return;
  }
  std::atomic<bool> finished{false};
  std::thread watcher([&] {
    while (!finished.load()) {
      opt.progress(stage, double(done.load()) / total);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  try {
    work();
  } catch (...) {
    finished = true;
    watcher.join();
    throw;
  }
  finished = true;
  watcher.join();
  opt.progress(stage, 1.0);
}

void check_cancel(const RenderOptions& opt) {
  if (opt.cancel && opt.cancel->load()) throw RenderCancelled();
}

}  // namespace

RenderResult render(const Scene& scene, const RenderOptions& opt) {
  RenderResult res;
  RenderStats& st = res.stats;
  st.triangles = scene.triangle_count();
  st.dropped_degenerate = scene.dropped_degenerate;
  const int threads = opt.threads > 0 ? opt.threads : int(std::thread::hardware_concurrency());
  st.threads = threads;
  const int W = scene.camera.width, H = scene.camera.height;
  const int ntiles = tile_count(W, H);

  tbb::task_arena arena(threads);
  arena.execute([&] {
    auto t0 = Clock::now();
    std::vector<KernelObject> kobjs = kernel_objects(scene);
    EmbreeKernel es(kobjs, threads);
    st.add_stage("bvh.build", seconds_since(t0));
    check_cancel(opt);

    auto render_start = Clock::now();
    std::atomic<int> done{0};
    HitBuffer hits;
    with_progress(opt, "camera.depth", ntiles, done, [&] {
      hits = camera_depth_embree(scene, es, opt.reverse_tile_order, opt.cancel, &done);
    });
    st.add_stage("camera.depth", seconds_since(render_start));
    st.rays.primary = uint64_t(W) * H;
    check_cancel(opt);

    auto t_shade = Clock::now();
    Tracer tracer(scene, es);
    const CameraRays cam(scene.camera);
    res.image = Image(W, H);
    tbb::combinable<RayCounters> counters;
    done = 0;
    with_progress(opt, "shade", ntiles, done, [&] {
      for_each_tile(W, H, opt.reverse_tile_order, opt.cancel, &done, [&](const Tile& t) {
        RayCounters& rc = counters.local();
        for (int y = t.y0; y < t.y1; ++y)
          for (int x = t.x0; x < t.x1; ++x)
            res.image.set(x, y, tracer.shade(cam.origin(), cam.direction(x, y), hits.at(x, y), 0, rc));
      });
    });
    st.add_stage("shade", seconds_since(t_shade));
    st.render_s = seconds_since(render_start);
    check_cancel(opt);
    RayCounters sum;
    counters.combine_each([&](const RayCounters& c) { sum += c; });
    sum.primary = st.rays.primary;
    st.rays = sum;
  });
  return res;
}

}  // namespace lmm
