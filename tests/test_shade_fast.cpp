// The shade stage's vector paths give the scalar paths' bits: the local terms
// and lights of 16 points at once (pipeline/local_terms.h) against
// Tracer::local_term and Tracer::lights_needed, and formula (3) for a whole
// pixel block from the stored sets (LightMeshMethod::primary_block) against
// the general path (visibility_block).
#include <catch2/catch.hpp>
#include <cstring>
#include <glm/geometric.hpp>
#include <memory>
#include <random>

#include "core/scene.h"
#include "pipeline/camera_depth.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/local_terms.h"
#include "pipeline/module_registry.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Floor, box, a glass box (nodes behind it hold 0.8: sums of values other
// than 0 and 1) and a black object (kd = 0); three lights, one below the floor.
fs::path fast_scene(const TempDir& d, int size) {
  write_quad_obj(d / "floor.obj", 12.0);
  write_box_obj(d / "box.obj", {-1.5, 0.0, -1.2}, {1.2, 2.0, 1.5});
  write_box_obj(d / "glass.obj", {2.0, 1.5, 1.5}, {3.0, 1.7, 2.5});
  write_box_obj(d / "black.obj", {-4.0, 0.0, 2.0}, {-3.0, 0.5, 3.0});
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {0.3, 9, 4}},
           {"look_at", {0, 0, 0}},
           {"fov_y_deg", 60},
           {"width", size},
           {"height", size}}},
         {"ambient", 0.1},
         {"max_depth", 0},  // no secondary rays: the glass only shades the light mesh
         {"lights",
          {{{"type", "point"}, {"position", {3, 7, 1}}, {"intensity", 0.7}},
           {{"type", "point"}, {"position", {-4, 6, -2}}, {"intensity", {0.4, 0.2, 0.1}}},
           {{"type", "point"}, {"position", {0, -3, 0}}, {"intensity", 0.5}}}},
         {"objects",
          {{{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}},
           {{"mesh", "box.obj"}, {"material", {{"kd", {0.7, 0.3, 0.2}}, {"ka", 0.5}}}},
           {{"mesh", "glass.obj"}, {"material", {{"kd", 0.1}, {"kt", 0.8}, {"ior", 1.5}}}},
           {{"mesh", "black.obj"}, {"material", {{"kd", 0.0}}}}}},
         {"render", {{"method", "lmm"}, {"lightmesh", {{"h", 0.3}, {"r_over_h", 2.1}}}}}};
  write_text(d / "scene.json", j.dump());
  return d / "scene.json";
}

// fast_scene at 64x64 with the embree module, the light mesh over it (its h
// and r/h) and the camera's primary hits.
struct FastLmm {
  TempDir d;
  Scene scene;
  EmbreeKernel kernel;
  Tracer tracer;
  ModuleRegistry reg{{LMM_MODULE_DIR}};
  VisibilityModule module;
  LightMeshGrid grid;
  std::unique_ptr<LightMeshMethod> method;
  HitBuffer hits;
  explicit FastLmm(const std::string& tag)
      : d(tag),
        scene(load_scene(fast_scene(d, 64))),
        kernel(kernel_objects(scene), 2),
        tracer(scene, kernel),
        module(reg.select("embree", "test"), ""),
        grid(lightmesh_grid_for(scene, h(), h() * q())),
        hits(camera_depth_embree(scene, kernel, false, nullptr, nullptr)) {
    module.set_scene(scene, float(h() * 1e-4), &grid);
    method = std::make_unique<LightMeshMethod>(scene, tracer, module, grid, q(), true);
  }
  double h() const { return *scene.render.lightmesh.h; }
  double q() const { return scene.render.lightmesh.r_over_h; }
};

}  // namespace

TEST_CASE("shade: the vector local terms and lights equal the scalar ones bit for bit", "[shade]") {
  TempDir d("shadefast");
  const Scene scene = load_scene(fast_scene(d, 8));
  std::vector<KernelObject> objs = kernel_objects(scene);
  EmbreeKernel kernel(objs, 1);
  const Tracer tracer(scene, kernel);
  const size_t nl = scene.lights.size();
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(-5.0f, 5.0f);
  int terms = 0, needed = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 16;
    SurfacePoint sp[16];
    BlockPoints pts;
    pts.n = n;
    std::vector<uint8_t> need(16 * nl, 0);
    std::vector<float> S(16 * nl, 0.0f);
    for (int k = 0; k < 16; ++k) {
      pts.px[k] = pts.py[k] = pts.pz[k] = pts.nx[k] = pts.ny[k] = pts.nz[k] = 0.0f;
      pts.object[k] = 0;
      if (k >= n) continue;
      sp[k].p = glm::vec3(U(rng), U(rng) * 0.3f, U(rng));
      sp[k].n = glm::normalize(glm::vec3(U(rng), U(rng), U(rng)) + glm::vec3(0.0f, 1e-3f, 0.0f));
      sp[k].ng = sp[k].ngf = sp[k].n, sp[k].scale = 10.0f;
      sp[k].object = uint32_t(rng() % scene.objects.size());
      pts.px[k] = sp[k].p.x, pts.py[k] = sp[k].p.y, pts.pz[k] = sp[k].p.z;
      pts.nx[k] = sp[k].n.x, pts.ny[k] = sp[k].n.y, pts.nz[k] = sp[k].n.z;
      pts.object[k] = sp[k].object;
      for (size_t l = 0; l < nl; ++l) {
        need[size_t(k) * nl + l] = uint8_t(rng() % 4 != 0);
        const int kind = int(rng() % 4);  // 0, 1, a fraction, a fraction
        S[size_t(k) * nl + l] = kind == 0 ? 0.0f : kind == 1 ? 1.0f : float(rng() % 1000) / 999.0f;
      }
    }
    glm::vec3 color[16];
    local_terms16(tracer, sp, n, need.data(), S.data(), color);
    for (int k = 0; k < n; ++k) {
      const glm::vec3 ref = tracer.local_term(sp[k], &need[size_t(k) * nl], &S[size_t(k) * nl]);
      for (int c = 0; c < 3; ++c) {
        INFO("trial " << trial << " point " << k << " channel " << c);
        REQUIRE(same_bits(color[k][c], ref[c]));
      }
      ++terms;
    }
    // The lights needed, for the points of a lane mask that skips some; the
    // caller leaves out points with kd = 0 (ObjectShading::lit).
    uint16_t lanes = uint16_t(((1u << n) - 1u) & ~(trial % 3 == 0 ? 2u : 0u));
    for (int k = 0; k < n; ++k)
      if (!tracer.shading()[sp[k].object].lit) lanes = uint16_t(lanes & ~(1u << k));
    std::vector<uint16_t> vneed(nl);
    lights_needed_soa(tracer, pts, lanes, vneed.data());
    for (int k = 0; k < n; ++k) {
      std::vector<uint8_t> ref(nl);
      tracer.lights_needed(sp[k], ref.data());
      for (size_t l = 0; l < nl; ++l) {
        const bool want = ((lanes >> k) & 1u) && ref[l];
        INFO("trial " << trial << " point " << k << " light " << l);
        REQUIRE(bool((vneed[l] >> k) & 1u) == want);
        needed += want;
      }
    }
  }
  INFO("terms " << terms << ", lights needed " << needed);
  REQUIRE(terms > 1500);
  REQUIRE(needed > 1000);
}

TEST_CASE("lmm: a block's S from the stored sets equals the general path's bit for bit",
          "[lmm][shade]") {
  FastLmm f("shadefastblock");
  const Scene& scene = f.scene;
  const Tracer& tracer = f.tracer;
  LightMeshMethod& method = *f.method;
  const HitBuffer& hits = f.hits;
  method.fill(hits, nullptr, nullptr);
  const size_t nl = scene.lights.size();
  int fast_blocks = 0, compared = 0, fractional = 0;
  for (int by = 0; by < hits.height; by += 4)
    for (int bx = 0; bx < hits.width; bx += 4) {
      BlockPoints pts;
      pts.n = 16;
      SurfacePoint sp[16];
      uint16_t lit = 0;
      for (int k = 0; k < 16; ++k) {
        const int x = bx + (k & 3), y = by + (k >> 2);
        const HitSurface& s = hits.surface(x, y);
        pts.px[k] = pts.py[k] = pts.pz[k] = pts.nx[k] = pts.ny[k] = pts.nz[k] = 0.0f;
        pts.object[k] = 0;
        if (!s.hit()) continue;
        Tracer::set_surface_point(s, int64_t(hits.index(x, y)), sp[k]);
        pts.px[k] = s.p.x, pts.py[k] = s.p.y, pts.pz[k] = s.p.z;
        pts.nx[k] = s.n.x, pts.ny[k] = s.n.y, pts.nz[k] = s.n.z;
        pts.object[k] = s.object;
        lit = uint16_t(lit | (tracer.shading()[s.object].lit << k));
      }
      std::vector<uint16_t> need(nl);
      std::vector<float> S(16 * nl, -1.0f);
      lights_needed_soa(tracer, pts, lit, need.data());
      if (!method.primary_block(pts, hits.index(bx, by), need.data(), S.data())) continue;
      ++fast_blocks;
      // The general path, point by point ([point][light]).
      for (int k = 0; k < 16; ++k) {
        std::vector<uint8_t> nk(nl);
        bool any = false;
        for (size_t l = 0; l < nl; ++l) any |= (nk[l] = uint8_t((need[l] >> k) & 1u)) != 0;
        if (!any) continue;
        std::vector<float> ref(nl, -1.0f);
        RayCounters rc;
        method.visibility_block(&sp[k], 1, nk.data(), ref.data(), rc);
        for (size_t l = 0; l < nl; ++l) {
          if (!nk[l]) continue;
          INFO("block " << bx << "," << by << " point " << k << " light " << l << ": "
                        << S[l * 16 + size_t(k)] << " vs " << ref[l]);
          REQUIRE(same_bits(S[l * 16 + size_t(k)], ref[l]));
          ++compared;
          fractional += ref[l] > 0.0f && ref[l] < 1.0f;
        }
      }
    }
  INFO("fast blocks " << fast_blocks << ", values compared " << compared << ", fractional "
                      << fractional);
  REQUIRE(fast_blocks > 200);  // of 256
  REQUIRE(compared > 5000);
  REQUIRE(fractional > 100);  // penumbrae and the glass's 0.8
}

TEST_CASE("lmm: the portable and the native segment packets build the same sets",
          "[lmm][shade][simd]") {
  // On an AVX-512 build the native queue is Avx512Lanes (segment_tests.cpp);
  // elsewhere both are the portable code and this checks the switch only.
  FastLmm f("segmentlanes");
  LightMeshMethod& method = *f.method;
  const HitBuffer& hits = f.hits;
  method.set_streams(false);  // every block in packets, the code compared
  const size_t words = size_t(method.words());
  long blocks = 0, members = 0, differ = 0;
  for (int by = 0; by < hits.height; by += 4)
    for (int bx = 0; bx < hits.width; bx += 4) {
      SurfacePoint sp[16];
      int count = 0;
      // Points of odd blocks drop every third pixel: part-filled queues.
      for (int k = 0; k < 16; ++k) {
        const HitSurface& s = hits.surface(bx + (k & 3), by + (k >> 2));
        if (!s.hit() || ((bx / 4) % 2 && k % 3 == 0)) continue;
        Tracer::set_surface_point(s, int64_t(hits.index(bx + (k & 3), by + (k >> 2))), sp[count++]);
      }
      if (!count) continue;
      glm::ivec3 base[2][16];
      std::vector<uint64_t> bits[2];
      int m[2][16];
      for (int portable = 0; portable < 2; ++portable) {
        method.set_portable_segments(portable == 1);
        bits[portable].assign(16 * words, 0);
        RayCounters rc;
        method.interpolation_sets(sp, count, base[portable], bits[portable].data(), m[portable],
                                  rc);
      }
      ++blocks;
      for (int k = 0; k < count; ++k) {
        members += m[0][k];
        differ += m[0][k] != m[1][k] || base[0][k] != base[1][k];
      }
      differ += bits[0] != bits[1];
    }
  INFO("blocks " << blocks << ", set members " << members);
  REQUIRE(differ == 0);
  REQUIRE(blocks > 200);
  REQUIRE(members > 20000);
}

TEST_CASE("rt: a block's shadow-ray packets give each point's own shadow ray, behind many panes",
          "[rt][shade]") {
  // Twelve panes of different kt over a floor: Embree's packets reported a
  // pane's triangles again when several lanes were active, so a packet's
  // transmittance was a power of the single ray's (core/embree).
  TempDir d("rtpanes");
  write_quad_obj(d / "floor.obj", 8.0);
  Json objs = twelve_panes(d.path);
  objs.push_back({{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}});
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {0, 0.6, 7}},
           {"look_at", {0, 0, 0}},
           {"fov_y_deg", 50},
           {"width", 32},
           {"height", 32}}},
         {"lights", {{{"type", "point"}, {"position", {0.4, 9.0, 0.3}}, {"intensity", 1}}}},
         {"objects", objs}};
  write_text(d / "scene.json", j.dump());
  const Scene scene = load_scene(d / "scene.json");
  std::vector<KernelObject> objects = kernel_objects(scene);
  EmbreeKernel kernel(objects, 2);
  const Tracer tracer(scene, kernel);
  const HitBuffer hits = camera_depth_embree(scene, kernel, false, nullptr, nullptr);
  int compared = 0, dim = 0;
  for (int by = 0; by < hits.height; by += 4)
    for (int bx = 0; bx < hits.width; bx += 4) {
      SurfacePoint sp[16];
      uint8_t need[16];
      int n = 0;
      for (int k = 0; k < 16; ++k) {
        const HitSurface& s = hits.surface(bx + (k & 3), by + (k >> 2));
        if (!s.hit()) continue;
        Tracer::set_surface_point(s, int64_t(hits.index(bx + (k & 3), by + (k >> 2))), sp[n]);
        need[n++] = 1;
      }
      if (!n) continue;
      float S[16];
      RayCounters rc;
      tracer.shadow_rays16(sp, n, need, S, rc);
      for (int k = 0; k < n; ++k) {
        const float one = tracer.shadow_ray(sp[k], 0, rc);
        INFO("block " << bx << "," << by << " point " << k << ": " << S[k] << " vs " << one);
        REQUIRE(same_bits(S[k], one));
        ++compared;
        dim += one > 0.0f && one < 1e-5f;  // seen through several panes
      }
    }
  INFO(compared << " points, " << dim << " behind several panes");
  REQUIRE(compared > 900);
  REQUIRE(dim > 100);
}
