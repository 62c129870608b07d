// RT's shadow edges for the leak (bench.h rt_shadows; definition in
// core/metrics_leak.h and docs/benchmarks.md): the lit-ness θ_l·S_l of every
// light at every pixel's primary hit, by RT's own shadow rays; edge pixels
// where it changes between 4-neighbours; the exact distance to them.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <thread>

#include "core/embree/embree_kernel.h"
#include "pipeline/camera_depth.h"
#include "pipeline/camera_rays.h"
#include "pipeline/tracer.h"
#include "tools/bench/bench.h"

namespace lmm::bench {

RtShadows rt_shadows(const Scene& scene, int threads) {
  RtShadows s;
  const int W = scene.camera.width, H = scene.camera.height, nl = int(scene.lights.size());
  s.width = W, s.height = H;
  s.focal_px = 0.5 * H / std::tan(scene.camera.fov_y_deg * M_PI / 360.0);
  const int nthreads = threads > 0 ? threads : int(std::thread::hardware_concurrency());
  std::vector<float> vis(size_t(W) * H * size_t(std::max(nl, 1)), 0.0f);
  std::vector<uint8_t> valid(size_t(W) * H, 0);
  s.depth.assign(size_t(W) * H, -1.0f);
  s.points.assign(size_t(W) * H, glm::vec3(0.0f));
  s.domain.assign(size_t(W) * H, 0);
  const glm::dvec3 fwd = glm::normalize(scene.camera.look_at - scene.camera.eye);

  tbb::task_arena arena(nthreads);
  arena.execute([&] {
    std::vector<KernelObject> kobjs = kernel_objects(scene);
    EmbreeKernel es(kobjs, nthreads);
    Tracer tracer(scene, es);
    const CameraRays cam(scene.camera);
    // The same primary hits as the render's camera.depth stage.
    HitBuffer hits = camera_depth_embree(scene, es, false, nullptr, nullptr);
    tbb::parallel_for(0, H, [&](int y) {
      std::vector<uint8_t> need(size_t(std::max(nl, 1)));
      RayCounters rc;
      for (int x = 0; x < W; ++x) {
        const size_t p = size_t(y) * W + x;
        const RayHitRecord& h = hits.at(x, y);
        if (!h.hit()) continue;
        valid[p] = 1;
        const glm::vec3 dir = cam.direction(x, y);
        SurfacePoint sp = tracer.surface_point(h, dir);
        sp.pixel = int64_t(p);
        s.points[p] = sp.p;
        tracer.lights_needed(sp, need.data());
        for (int l = 0; l < nl; ++l)
          vis[p * nl + l] = need[l] ? tracer.shadow_ray(sp, l, rc) : 0.0f;
        // Mirrors and glass show shadows cast elsewhere (their reflected or
        // refracted hits): outside the domain, whose edges are primary ones.
        const Material& m = scene.material_of(h.object);
        if (m.ks == glm::vec3(0.0f) && m.kt == 0.0f) {
          s.depth[p] = float(double(h.t) * glm::dot(glm::dvec3(dir), fwd));
          s.domain[p] = 1;
        }
      }
    });
  });
  s.edge = shadow_edge_mask(W, H, nl, vis, valid);
  for (uint8_t e : s.edge) s.edge_pixels += e;
  s.edge_distance = distance_to_mask(W, H, s.edge);
  return s;
}

std::vector<float> radius_px(const RtShadows& s, double r) {
  std::vector<float> out(s.depth.size(), -1.0f);
  for (size_t p = 0; p < out.size(); ++p)
    if (s.depth[p] > 0.0f) out[p] = float(r * s.focal_px / s.depth[p]);
  return out;
}

}  // namespace lmm::bench
