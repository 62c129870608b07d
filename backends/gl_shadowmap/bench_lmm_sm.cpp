// lmm_bench_sm: node-visibility time of the embree module against
// gl-shadowmap for the same nodes, side by side in one process, repeated.
//
//   lmm_bench_sm SCENE.json [--size N] [--h H] [--r-over-h R] [--maps 1024,2048]
//                [--reps K] [--dense n1,n2,...] [--lookup cpu|gpu] [--options k=v,..]
//
// "used": the nodes method lmm needs for the camera's primary hits at N x N
// (the union of the interpolation sets, rule (2), per light: exactly what
// lightmesh.fill sends to the module). "dense": n nodes spread over the
// whole grid (every k-th 4x4x4 brick), to scale nodes x lights past what one
// image needs (the crossover). Embree gets the batch as the host gives it to a
// thread-safe module (chunks of 4096 over all threads); gl-shadowmap in one
// call per light, as the host gives it to a serial module, after a fresh
// set_scene so no map is cached. Prints one markdown row per case: median
// (min..max) milliseconds over the repetitions, and the ratio.
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/scene.h"
#include "pipeline/camera_depth.h"
#include "pipeline/lightmesh_method.h"

using namespace lmm;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::vector<int> int_list(const std::string& s) {
  std::vector<int> v;
  size_t p = 0;
  while (p < s.size()) {
    size_t e = s.find(',', p);
    if (e == std::string::npos) e = s.size();
    v.push_back(std::atoi(s.substr(p, e - p).c_str()));
    p = e + 1;
  }
  return v;
}

std::string summary(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return fmt::format("{:.1f} ({:.1f}..{:.1f})", v[v.size() / 2], v.front(), v.back());
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

using Nodes = std::vector<std::vector<glm::vec3>>;  // per light

Nodes used_nodes(const Scene& scene, const EmbreeKernel& k, VisibilityModule& em,
                 const LightMeshGrid& grid) {
  Tracer tracer(scene, k);
  const double q = scene.render.lightmesh.r_over_h;
  LightMeshMethod method(scene, tracer, em, grid, q, true);
  HitBuffer hits = camera_depth_embree(scene, k, false, nullptr, nullptr);
  const std::vector<std::vector<glm::ivec3>> nodes = method.frame_nodes(hits);
  Nodes out(nodes.size());
  for (size_t l = 0; l < nodes.size(); ++l)
    for (const glm::ivec3& n : nodes[l]) out[l].push_back(glm::vec3(grid.position(n)));
  return out;
}

// n nodes spread over the whole grid: whole 4x4x4 bricks, every k-th brick
// in brick order (so rays start everywhere, as a frame's nodes do).
Nodes dense_nodes(const LightMeshGrid& grid, size_t n, size_t lights) {
  const glm::ivec3 d = grid.dims, b = (d + 3) / 4;
  const size_t bricks = size_t(b.x) * b.y * b.z;
  const size_t want = std::max<size_t>(1, (n + 63) / 64);
  const double stride = std::max(1.0, double(bricks) / double(want));
  std::vector<glm::vec3> pts;
  for (double s = 0; size_t(s) < bricks && pts.size() < n; s += stride) {
    const size_t i = size_t(s);
    const glm::ivec3 c0(int(i % b.x) * 4, int((i / b.x) % b.y) * 4,
                        int(i / (size_t(b.x) * b.y)) * 4);
    for (int k = 0; k < 64 && pts.size() < n; ++k) {
      const glm::ivec3 c = c0 + glm::ivec3(k & 3, (k >> 2) & 3, k >> 4);
      if (c.x < d.x && c.y < d.y && c.z < d.z) pts.push_back(glm::vec3(grid.position(c)));
    }
  }
  return Nodes(lights, pts);
}

double time_embree(VisibilityModule& em, const Nodes& nodes) {
  auto t0 = Clock::now();
  for (size_t l = 0; l < nodes.size(); ++l) {
    const auto& p = nodes[l];
    std::vector<float> out(p.size());
    const size_t batch = 4096, batches = (p.size() + batch - 1) / batch;
    tbb::parallel_for(size_t(0), batches, [&](size_t i) {
      const size_t a = i * batch, b = std::min(p.size(), a + batch);
      em.query(uint32_t(l), p.data() + a, b - a, out.data() + a);
    });
  }
  return ms_since(t0);
}

double time_gl(VisibilityModule& gl, const Scene& scene, float tol, const LightMeshGrid& grid,
               const Nodes& nodes, nlohmann::json* stats) {
  gl.set_scene(scene, tol, &grid);  // no map cached from an earlier repetition
  auto t0 = Clock::now();
  for (size_t l = 0; l < nodes.size(); ++l) {
    std::vector<float> out(nodes[l].size());
    gl.query(uint32_t(l), nodes[l].data(), nodes[l].size(), out.data());
  }
  const double ms = ms_since(t0);
  *stats = gl.stats();
  return ms;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr,
               "usage: lmm_bench_sm SCENE.json [--size N] [--h H] [--r-over-h R] "
               "[--maps 1024,2048] [--reps K] [--dense n1,n2] [--lookup cpu|gpu]\n");
    return 2;
  }
  int size = 1024, reps = 5;
  double h = 1.0, q = 2.1;
  std::vector<int> maps{1024}, dense;
  std::string lookup = "cpu", extra;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--size")
      size = std::atoi(v.c_str());
    else if (k == "--h")
      h = std::atof(v.c_str());
    else if (k == "--r-over-h")
      q = std::atof(v.c_str());
    else if (k == "--maps")
      maps = int_list(v);
    else if (k == "--reps")
      reps = std::atoi(v.c_str());
    else if (k == "--dense")
      dense = int_list(v);
    else if (k == "--lookup")
      lookup = v;
    else if (k == "--options")
      extra = "," + v;
    else {
      fmt::print(stderr, "lmm_bench_sm: unknown option {}\n", k);
      return 2;
    }
  }
  try {
    Scene scene = load_scene(argv[1]);
    scene.camera.width = scene.camera.height = size;
    scene.render.lightmesh.h = h;
    scene.render.lightmesh.r_over_h = q;
    std::vector<KernelObject> objs = kernel_objects(scene);
    EmbreeKernel k(objs, 0);
    ModuleRegistry reg(ModuleRegistry::default_search_path());
    VisibilityModule em(reg.select("embree", "embree"), "");
    const LightMeshGrid grid = lightmesh_grid_for(scene, h, h * q);
    const float tol = float(h * 1e-4);
    em.set_scene(scene, tol, &grid);
    std::vector<std::pair<std::string, Nodes>> cases;
    cases.push_back(
        {fmt::format("used ({}², h={}, r/h={})", size, h, q), used_nodes(scene, k, em, grid)});
    for (int n : dense)
      cases.push_back(
          {fmt::format("dense {}", n), dense_nodes(grid, size_t(n), scene.lights.size())});
    fmt::print("scene {} ({} triangles, {} lights), grid {}x{}x{}\n\n", argv[1],
               scene.triangle_count(), scene.lights.size(), grid.dims.x, grid.dims.y, grid.dims.z);
    fmt::print(
        "| nodes | nodes x lights | map | embree ms | gl-shadowmap ms | gl / embree | "
        "GPU ms | readback ms | lookup ms | cull ms | faces | triangles drawn (M) | texels (M) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const auto& [label, nodes] : cases) {
      size_t total = 0;
      for (const auto& p : nodes) total += p.size();
      for (int m : maps) {
        VisibilityModule gl(reg.select("gl-shadowmap", "gl"),
                            fmt::format("size={},lookup={}{}", m, lookup, extra));
        std::vector<double> te, tg;
        nlohmann::json st;
        for (int r = 0; r < reps; ++r) {  // alternate: both see the same machine load
          te.push_back(time_embree(em, nodes));
          tg.push_back(time_gl(gl, scene, tol, grid, nodes, &st));
        }
        const auto& s = st["shadow"];
        fmt::print(
            "| {} | {} | {} | {} | {} | {:.2f} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {} | {:.2f} | "
            "{:.1f} |\n",
            label, total, m, summary(te), summary(tg), median(tg) / median(te),
            s["gpu_ms"].get<double>(), s["readback_ms"].get<double>(), s["lookup_ms"].get<double>(),
            s["cull_ms"].get<double>(), s["faces_rendered"].get<int>(),
            s["triangles_drawn"].get<double>() * 1e-6, s["texels_rendered"].get<double>() * 1e-6);
        std::fflush(stdout);
      }
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "lmm_bench_sm: {}\n", e.what());
    return 1;
  }
  return 0;
}
