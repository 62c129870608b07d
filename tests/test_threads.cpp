// Threads at once on one module context: both CPU modules declare
// LMM_CAP_THREAD_SAFE_QUERY, so the host's fill stage (TBB) and the penumbra
// light's on-demand bricks query them from several threads. Each answer must
// be the one a single thread gets, bit for bit. The ThreadSanitizer build
// (the `tsan` preset, tools/ci.sh) runs these with the module and fill cases
// of test_modules.cpp, test_fill_streams.cpp, test_lmm.cpp and
// test_lightmesh_store.cpp (tests/CMakeLists.txt).
#include <tbb/global_control.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <thread>

#include "core/scene.h"
#include "pipeline/module_registry.h"
#include "pipeline/render.h"
#include "pipeline/visibility_module.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

// A floor, an opaque box and a glass slab (values other than 0 and 1), two
// lights of radius 0.4 (used by the penumbra light only), seen from above.
fs::path threads_scene(const TempDir& d, int size) {
  write_quad_obj(d / "floor.obj", 6.0);
  write_box_obj(d / "box.obj", {-1.4, 0.0, -0.9}, {0.3, 1.3, 0.8});
  write_box_obj(d / "glass.obj", {0.9, 0.4, -2.1}, {2.3, 1.1, -0.7});
  Json j{
      {"format", "whitted-scene-1"},
      {"camera",
       {{"eye", {0.4, 7, 5}},
        {"look_at", {0, 0, 0}},
        {"fov_y_deg", 55},
        {"width", size},
        {"height", size}}},
      {"ambient", 0.1},
      {"lights",
       {{{"type", "point"}, {"position", {2.3, 5.1, 1.7}}, {"intensity", 0.7}, {"radius", 0.4}},
        {{"type", "point"}, {"position", {-3.1, 3.9, -2.2}}, {"intensity", 0.4}, {"radius", 0.4}}}},
      {"objects",
       {{{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}},
        {{"mesh", "box.obj"}, {"material", {{"kd", {0.7, 0.3, 0.2}}}}},
        {{"mesh", "glass.obj"}, {"material", {{"kd", 0.0}, {"kt", 0.7}, {"ior", 1.0}}}}}},
      {"render", {{"method", "lmm"}, {"lightmesh", {{"h", 0.3}, {"r_over_h", 2.1}}}}}};
  write_text(d / "scene.json", j.dump());
  return d / "scene.json";
}

// 1014 points on a lattice generic with respect to the scene's planes.
std::vector<glm::vec3> lattice_points() {
  std::vector<glm::vec3> pts;
  for (int k = 0; k < 13; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 13; ++i)
        pts.push_back({-4.93f + 0.77f * i, 0.137f + 0.29f * j, -4.87f + 0.75f * k});
  return pts;
}

// A counter of the light mesh's stats: one number, or one per light (summed).
uint64_t total(const Json& v) {
  if (!v.is_array()) return v.get<uint64_t>();
  uint64_t sum = 0;
  for (const Json& x : v) sum += x.get<uint64_t>();
  return sum;
}

// The counter of queried points in the module's stats: "occlusion_rays"
// (embree: one ray a point) or "points" (reference).
uint64_t points_counted(VisibilityModule& m) {
  const Json s = m.stats();
  return s.contains("occlusion_rays") ? s["occlusion_rays"].get<uint64_t>()
                                      : s["points"].get<uint64_t>();
}

}  // namespace

TEST_CASE("threads: four threads querying one module context at once get one thread's answers",
          "[modules][threads]") {
  TempDir d("threads_query");
  const Scene scene = load_scene(threads_scene(d, 8));
  const std::vector<glm::vec3> pts = lattice_points();
  const size_t n = pts.size();
  ModuleRegistry reg({LMM_MODULE_DIR}, {});
  for (const char* name : {"embree", "reference"}) {
    INFO("module " << name);
    VisibilityModule m(reg.select(name, "--visibility"), "");
    m.set_scene(scene, 1e-4f);
    REQUIRE(m.thread_safe());
    REQUIRE(m.has_blocker_distance());
    // One thread's answers: visibility and blocker distance, per light.
    std::vector<float> want_v[2], want_d[2];
    size_t lit = 0, shadowed = 0, partial = 0;
    for (uint32_t l = 0; l < 2; ++l) {
      want_v[l].resize(n), want_d[l].resize(n);
      m.query_blockers(l, pts.data(), n, want_v[l].data(), want_d[l].data());
      for (float v : want_v[l]) (v == 1.0f ? lit : v == 0.0f ? shadowed : partial) += 1;
    }
    // The scene must give all three kinds of answer for the comparison to
    // mean something (measured: 1892 lit, 84 shadowed, 52 behind glass).
    INFO(lit << " lit, " << shadowed << " shadowed, " << partial << " behind glass");
    REQUIRE(lit > 1500);
    REQUIRE(shadowed > 40);
    REQUIRE(partial > 25);
    const uint64_t counted_before = points_counted(m);

    // Each thread asks chunks of varying start and length, of both lights,
    // by query and by query_blockers in turn.
    constexpr int kThreads = 4, kRounds = 24;
    std::atomic<uint64_t> compared{0}, differ{0}, queried{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t)
      threads.emplace_back([&, t] {
        std::vector<float> v(n), dist(n);
        for (int r = 0; r < kRounds; ++r) {
          const uint32_t l = uint32_t((t + r) % 2);
          const size_t start = size_t(97 * t + 131 * r) % n;
          const size_t count = std::min(n - start, size_t(40 + 61 * ((t + 3 * r) % 7)));
          uint64_t bad = 0;
          if (r % 2 == 0) {
            m.query(l, &pts[start], count, v.data());
            for (size_t i = 0; i < count; ++i) bad += v[i] != want_v[l][start + i];
          } else {
            m.query_blockers(l, &pts[start], count, v.data(), dist.data());
            for (size_t i = 0; i < count; ++i)
              bad += v[i] != want_v[l][start + i] || dist[i] != want_d[l][start + i];
          }
          differ += bad;
          compared += count;
          queried += count;
        }
      });
    for (std::thread& th : threads) th.join();
    // Tolerance 0: the same rays in the same order give the same bits.
    CHECK(differ == 0);
    uint64_t expect = 0;  // the chunk lengths above, summed on one thread
    for (int t = 0; t < kThreads; ++t)
      for (int r = 0; r < kRounds; ++r)
        expect += std::min(n - size_t(97 * t + 131 * r) % n, size_t(40 + 61 * ((t + 3 * r) % 7)));
    REQUIRE(compared == expect);
    // The module's own counter (atomic in both) saw every point once.
    REQUIRE(points_counted(m) - counted_before == queried.load());
  }
}

TEST_CASE(
    "threads: the fill stage and the penumbra light on 4 threads give the 1-thread image "
    "with each CPU module",
    "[lmm][fill][threads]") {
  TempDir d("threads_fill");
  const fs::path file = threads_scene(d, 40);
  // More workers than this machine may have cores: TBB's default caps an
  // arena at the core count, and several threads must run the fill at once.
  tbb::global_control workers(tbb::global_control::max_allowed_parallelism, 4);
  for (const char* module : {"embree", "reference"})
    for (const char* penumbra : {"fixed", "light"}) {
      INFO("module " << module << ", penumbra " << penumbra);
      auto render_with = [&](int threads) {
        Scene s = load_scene(file);
        s.render.visibility = module;
        s.render.lightmesh.penumbra = penumbra;
        RenderOptions opt;
        opt.threads = threads;
        opt.module_search = {LMM_MODULE_DIR};
        return render(s, opt);
      };
      const RenderResult one = render_with(1), four = render_with(4);
      REQUIRE(four.stats.threads == 4);
      REQUIRE(one.image.rgb.size() == four.image.rgb.size());
      size_t differ = 0;
      float lo = INFINITY, hi = 0;
      for (size_t i = 0; i < one.image.rgb.size(); ++i) {
        differ += one.image.rgb[i] != four.image.rgb[i];
        lo = std::min(lo, one.image.rgb[i]);
        hi = std::max(hi, one.image.rgb[i]);
      }
      CHECK(differ == 0);  // bit for bit: tolerance 0
      // A picture with shadows in it, not a blank one any race would match.
      REQUIRE(hi > 0.1f);
      REQUIRE(lo < 0.5f * hi);
      // The same nodes asked of the module either way: each node once by
      // the fixed method; by the penumbra light, each brick kept once (two
      // threads may both compute a brick, and the one stored second is
      // dropped, so node queries may only grow).
      const Json& a = one.stats.extra["lightmesh"];
      const Json& b = four.stats.extra["lightmesh"];
      REQUIRE(total(a["nodes_touched"]) > 1000);
      if (std::string(penumbra) == "light") {
        REQUIRE(a["bricks"].get<uint64_t>() == b["bricks"].get<uint64_t>());
        REQUIRE(total(b["nodes_touched"]) >= total(a["nodes_touched"]));
      } else {
        REQUIRE(total(a["nodes_touched"]) == total(b["nodes_touched"]));
      }
    }
}
