// Node-visibility disagreement of a module against the embree module (bench.h).
// The render keeps its node stores to itself, so the bench asks both modules
// afresh about the same nodes: the candidate nodes of a sample of pixels,
// i.e. rule (2) of the paper without its segment test (nodes within r of the
// pixel's primary hit, on the front side of its surface). That is a superset
// of the nodes the render fills for those pixels. Values are post-processed
// as lightmesh.fill does (clamped to [0, 1], NaN as 0, host transparency pass
// for modules without LMM_CAP_TRANSPARENT_OCCLUDERS).
#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <thread>
#include <unordered_set>

#include "core/embree/embree_kernel.h"
#include "pipeline/camera_rays.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"
#include "tools/bench/bench.h"

namespace lmm::bench {

namespace {

std::vector<float> ask(const ModuleInfo& info, const Scene& scene, const LightMeshGrid& grid,
                       const EmbreeKernel& es, int threads, const std::vector<glm::vec3>& pts) {
  // The same options and tolerance the render gives the module.
  VisibilityModule m(info, options_with_host_settings(info, "", threads));
  m.set_scene(scene, float(grid.h * 1e-4), &grid);
  const bool host_kt = !m.handles_transparency() && scene.has_transparency();
  const size_t n = pts.size(), nl = scene.lights.size();
  std::vector<float> out(n * nl);
  for (size_t l = 0; l < nl; ++l) {
    m.query(uint32_t(l), pts.data(), n, &out[l * n]);
    for (size_t i = 0; i < n; ++i) {
      float& v = out[l * n + i];
      v = v == v ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
      if (host_kt && v > 0.0f) v *= es.transparent_transmittance(pts[i], scene.lights[l].position);
    }
  }
  return out;
}

}  // namespace

NodeDisagreement node_disagreement(const Scene& scene, const ModuleInfo& candidate,
                                   const ModuleInfo& embree, double h, double r_over_h, int threads,
                                   int sample_side) {
  NodeDisagreement d;
  if (sample_side <= 0) return d;
  const int nthreads = threads > 0 ? threads : int(std::thread::hardware_concurrency());
  const double r = h * r_over_h;
  const LightMeshGrid grid = lightmesh_grid_for(scene, h, r);
  std::vector<KernelObject> kobjs = kernel_objects(scene);
  EmbreeKernel es(kobjs, nthreads);
  Tracer tracer(scene, es);
  const CameraRays cam(scene.camera);
  const int W = scene.camera.width, H = scene.camera.height;
  const int K = int(std::floor(2.0 * r_over_h)) + 1;
  std::unordered_set<uint64_t> seen;
  std::vector<glm::vec3> pts;
  std::vector<uint8_t> need(scene.lights.size());
  for (int j = 0; j < sample_side; ++j)
    for (int i = 0; i < sample_side; ++i) {
      // Pixel centres of a regular sample_side x sample_side lattice.
      const int x = std::min(W - 1, int((i + 0.5) * W / sample_side));
      const int y = std::min(H - 1, int((j + 0.5) * H / sample_side));
      const glm::vec3 dir = cam.direction(x, y);
      const RayHitRecord hit = tracer.closest_hit(cam.origin(), dir);
      if (!hit.hit()) continue;
      const SurfacePoint sp = tracer.surface_point(hit, dir);
      if (!tracer.lights_needed(sp, need.data())) continue;
      glm::ivec3 base;
      for (int a = 0; a < 3; ++a)
        base[a] = int(std::ceil((double(sp.p[a]) - r - grid.origin[a]) / grid.h));
      for (int dz = 0; dz < K; ++dz)
        for (int dy = 0; dy < K; ++dy)
          for (int dx = 0; dx < K; ++dx) {
            const glm::ivec3 n = base + glm::ivec3(dx, dy, dz);
            if (glm::any(glm::lessThan(n, glm::ivec3(0))) ||
                glm::any(glm::greaterThanEqual(n, grid.dims)))
              continue;
            const glm::dvec3 x_n = grid.position(n);
            const glm::dvec3 v = x_n - glm::dvec3(sp.p);
            if (glm::dot(v, v) >= r * r || glm::dot(v, glm::dvec3(sp.n)) <= 0.0) continue;
            const uint64_t key = (uint64_t(n.z) << 42) | (uint64_t(n.y) << 21) | uint64_t(n.x);
            if (seen.insert(key).second) pts.push_back(glm::vec3(x_n));
          }
    }
  if (pts.empty()) return d;
  const std::vector<float> a = ask(candidate, scene, grid, es, nthreads, pts);
  const std::vector<float> b = ask(embree, scene, grid, es, nthreads, pts);
  d.samples = a.size();
  for (size_t i = 0; i < a.size(); ++i)
    if (std::fabs(double(a[i]) - double(b[i])) > 1.0 / 255.0) ++d.differ;
  return d;
}

}  // namespace lmm::bench
