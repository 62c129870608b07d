// Method lmm: equal to rt away from shadow edges, the rt fallback for empty
// interpolation sets, a monotonic penumbra about r wide across a straight
// edge, determinism, and rule (2) itself.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>

#include "core/scene.h"
#include "pipeline/camera_rays.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/planar_groups.h"
#include "pipeline/render.h"
#include "pipeline/shade_block.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

// Everything method lmm needs, built the way render() builds it.
struct LmmRig {
  Scene scene;
  std::vector<KernelObject> objs;
  std::unique_ptr<EmbreeKernel> kernel;
  std::unique_ptr<Tracer> tracer;
  std::unique_ptr<VisibilityModule> module;
  std::unique_ptr<LightMeshMethod> method;
  explicit LmmRig(const fs::path& file, const std::string& module_name = "embree") {
    scene = load_scene(file);
    objs = kernel_objects(scene);
    kernel = std::make_unique<EmbreeKernel>(objs, 2);
    tracer = std::make_unique<Tracer>(scene, *kernel);
    ModuleRegistry reg({LMM_MODULE_DIR});
    module = std::make_unique<VisibilityModule>(reg.select(module_name, "test"), "");
    module->set_scene(scene, 1e-5f);
    const double h = *scene.render.lightmesh.h, q = scene.render.lightmesh.r_over_h;
    method = std::make_unique<LightMeshMethod>(scene, *tracer, *module,
                                               lightmesh_grid_for(scene, h, h * q), q, true);
  }
  // S_l of light 0 at a point on the floor (y = 0, normal +y), seen from above.
  float floor_S(double x, double z) const {
    SurfacePoint sp;
    sp.p = glm::vec3(float(x), 0.0f, float(z));
    sp.ng = sp.ngf = sp.n = glm::vec3(0, 1, 0);
    sp.scale = 10.0f;
    sp.object = 0;
    uint8_t need[8] = {1, 0, 0, 0, 0, 0, 0, 0};
    float S[8] = {0};
    RayCounters rc;
    method->visibility(*tracer, sp, 0, need, S, rc);
    return S[0];
  }
};

// A floor and a large horizontal occluder whose edge is the line x = 0 at
// height 2, lit from straight above the edge: the rt shadow edge on the floor
// is the line x = 0 (shadow for x < 0).
fs::path edge_scene(const TempDir& d, double h, double r_over_h) {
  write_quad_obj(d / "floor.obj", 20.0);
  write_obj(d / "board.obj", {{-15, 2, -15}, {-15, 2, 15}, {0, 2, 15}, {0, 2, -15}},
            {{0, 1, 2}, {0, 2, 3}});
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {0, 8, 0.01}},
           {"look_at", {0, 0, 0}},
           {"up", {0, 0, -1}},
           {"fov_y_deg", 60},
           {"width", 8},
           {"height", 8}}},
         {"lights", {{{"type", "point"}, {"position", {0, 12, 0}}, {"intensity", 1}}}},
         {"objects", {{{"mesh", "floor.obj"}}, {{"mesh", "board.obj"}}}},
         {"render", {{"method", "lmm"}, {"lightmesh", {{"h", h}, {"r_over_h", r_over_h}}}}}};
  write_text(d / "scene.json", j.dump());
  return d / "scene.json";
}

// Floor, a box occluder and a plate, two lights; the camera looks down.
Json shadow_scene(double h, double r_over_h, int size) {
  return Json{{"format", "whitted-scene-1"},
              {"camera",
               {{"eye", {0.3, 9, 4}},
                {"look_at", {0, 0, 0}},
                {"fov_y_deg", 60},
                {"width", size},
                {"height", size}}},
              {"ambient", 0.1},
              {"lights",
               {{{"type", "point"}, {"position", {3, 7, 1}}, {"intensity", 0.7}},
                {{"type", "point"}, {"position", {-4, 6, -2}}, {"intensity", 0.4}}}},
              {"objects",
               {{{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}},
                {{"mesh", "box.obj"}, {"material", {{"kd", {0.7, 0.3, 0.2}}}}},
                {{"mesh", "mirror.obj"}, {"material", {{"kd", 0.05}, {"ks", 0.8}}}},
                {{"mesh", "glass.obj"}, {"material", {{"kd", 0.0}, {"kt", 0.8}, {"ior", 1.5}}}}}},
              {"render", {{"method", "lmm"}, {"lightmesh", {{"h", h}, {"r_over_h", r_over_h}}}}}};
}

void write_shadow_meshes(const TempDir& d) {
  write_quad_obj(d / "floor.obj", 12.0);
  write_box_obj(d / "box.obj", {-1.5, 0.0, -1.2}, {1.2, 2.0, 1.5});
  write_box_obj(d / "mirror.obj", {-4.0, 0.2, -3.0}, {-3.8, 2.5, 1.0});
  write_box_obj(d / "glass.obj", {2.0, 0.2, 1.5}, {3.0, 1.2, 2.5});
}

Image render_file(const fs::path& f, const std::string& method, int threads, bool reverse = false) {
  Scene s = load_scene(f);
  s.render.method = method;
  RenderOptions opt;
  opt.threads = threads;
  opt.reverse_tile_order = reverse;
  opt.module_search = {LMM_MODULE_DIR};
  return render(s, opt).image;
}

}  // namespace

TEST_CASE("lmm: equals rt where no shadow edge lies within r", "[lmm]") {
  TempDir d("lmmrt");
  write_shadow_meshes(d);
  const double h = 0.25, q = 2.1, r = h * q;
  write_text(d / "scene.json", shadow_scene(h, q, 64).dump());
  Image lmm = render_file(d / "scene.json", "lmm", 2);
  Image rt = render_file(d / "scene.json", "rt", 2);
  LmmRig rig(d / "scene.json");
  // A pixel is edge-free when every point of the ball of radius r + h around
  // its floor point has the same light visibility as the point itself, for
  // both lights: sampled densely with shadow rays, independent of the grid.
  Scene s = load_scene(d / "scene.json");
  const CameraRays cam(s.camera);
  int checked_lit = 0, checked_shadow = 0;
  for (int y = 1; y < 64; y += 2)
    for (int x = 1; x < 64; x += 2) {
      const RayHitRecord hit = rig.tracer->closest_hit(cam.origin(), cam.direction(x, y));
      if (hit.object != 0) continue;  // floor pixels: no mirror or glass on the path
      const glm::dvec3 p = rig.tracer->surface_point(hit, cam.direction(x, y)).p;
      bool uniform = true;
      float v0[2];
      for (int l = 0; l < 2; ++l) {
        glm::vec3 L = s.lights[l].position;
        v0[l] = rig.kernel->transmittance(glm::vec3(p) + glm::vec3(0, 1e-3f, 0), L);
        for (int k = 0; k < 200 && uniform; ++k) {
          // A fixed spiral of points in the upper ball.
          double t = (k + 0.5) / 200.0, phi = k * 2.39996323, rr = (r + h) * std::cbrt(t);
          double cy = 1.0 - t;
          glm::dvec3 q3 = p + rr * glm::dvec3(std::sqrt(1 - cy * cy) * std::cos(phi), cy,
                                              std::sqrt(1 - cy * cy) * std::sin(phi));
          if (q3.y < 1e-3) continue;
          if (rig.kernel->transmittance(glm::vec3(q3), L) != v0[l]) uniform = false;
        }
      }
      if (!uniform) continue;
      INFO("pixel " << x << "," << y);
      for (int c = 0; c < 3; ++c) REQUIRE(lmm.at(x, y)[c] == Approx(rt.at(x, y)[c]).margin(1e-6));
      if (v0[0] == 1.0f && v0[1] == 1.0f)
        ++checked_lit;
      else
        ++checked_shadow;
    }
  INFO("lit " << checked_lit << ", shadowed " << checked_shadow);
  REQUIRE(checked_lit > 100);
  REQUIRE(checked_shadow > 10);
}

TEST_CASE("lmm: an empty interpolation set falls back to rt exactly", "[lmm]") {
  TempDir d("lmmempty");
  write_shadow_meshes(d);
  // r = 0.3 h: most floor points have no node within r.
  write_text(d / "scene.json", shadow_scene(0.5, 0.3, 48).dump());
  Image lmm = render_file(d / "scene.json", "lmm", 2);
  Image rt = render_file(d / "scene.json", "rt", 2);
  LmmRig rig(d / "scene.json");
  Scene& s = rig.scene;
  const CameraRays cam(s.camera);
  int empty = 0, nonempty = 0;
  std::vector<uint64_t> bits(size_t(rig.method->words()));
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const glm::vec3 dir = cam.direction(x, y);
      const RayHitRecord h = rig.tracer->closest_hit(cam.origin(), cam.direction(x, y));
      if (h.object != 0) continue;  // floor pixels only
      SurfacePoint sp = rig.tracer->surface_point(h, dir);
      glm::ivec3 base;
      RayCounters rc;
      if (rig.method->interpolation_set(sp, &base, bits.data(), rc) != 0) {
        ++nonempty;
        continue;
      }
      ++empty;
      INFO("pixel " << x << "," << y);
      const glm::vec3 a = lmm.at(x, y), b = rt.at(x, y);
      REQUIRE(std::memcmp(&a, &b, sizeof a) == 0);
    }
  REQUIRE(empty > 200);
  REQUIRE(nonempty > 20);
}

TEST_CASE("lmm: the penumbra across a straight edge is monotonic and about r wide", "[lmm]") {
  TempDir d("lmmedge");
  const double h = 0.2, q = 2.1, r = h * q;
  LmmRig rig(edge_scene(d, h, q));
  std::vector<double> xs, S;
  for (int i = 0; i <= 600; ++i) {
    xs.push_back(-1.5 + 3.0 * i / 600.0);
    S.push_back(rig.floor_S(xs.back(), 0.37));
  }
  double x10 = NAN, x90 = NAN, worst_drop = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    INFO("x = " << xs[i] << ", S = " << S[i]);
    if (xs[i] < -(r + h)) REQUIRE(S[i] == 0.0);
    if (xs[i] > r + h) REQUIRE(S[i] == 1.0);
    if (i) worst_drop = std::max(worst_drop, S[i - 1] - S[i]);
    if (std::isnan(x10) && S[i] >= 0.1) x10 = xs[i];
    if (std::isnan(x90) && S[i] >= 0.9) x90 = xs[i];
  }
  if (std::getenv("LMM_PRINT_PROFILE"))
    for (size_t i = 0; i < xs.size(); i += 5) std::printf("%.4f %.5f\n", xs[i], S[i]);
  // Monotonic up to the discreteness of the set: a node entering the sphere
  // on its leading side may still be in shadow while m grows, so the mean
  // can dip by a fraction of one node's weight 1/m (m is about 20 here).
  INFO("largest drop " << worst_drop);
  REQUIRE(worst_drop < 0.25 / 20);
  // The band spreads the hard edge over the interpolation sphere: from 10%
  // to 90% it spans about r (measured 0.47 r... 1.1 r depending on h).
  const double width = x90 - x10;
  INFO("10-90% width " << width << " for r = " << r);
  REQUIRE(width > 0.4 * r);
  REQUIRE(width < 1.6 * r);
  REQUIRE(std::fabs(0.5 * (x10 + x90)) < 0.5 * r);  // centred on the rt edge
}

TEST_CASE("lmm: same image bit for bit for 1 and 2 threads and any tile order",
          "[lmm][determinism]") {
  TempDir d("lmmdet");
  write_shadow_meshes(d);
  write_text(d / "scene.json", shadow_scene(0.3, 2.1, 77).dump());
  Image a = render_file(d / "scene.json", "lmm", 1);
  Image b = render_file(d / "scene.json", "lmm", 2);
  Image c = render_file(d / "scene.json", "lmm", 2, true);
  REQUIRE(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0);
  REQUIRE(std::memcmp(a.rgb.data(), c.rgb.data(), a.rgb.size() * sizeof(float)) == 0);
}

TEST_CASE("lmm: interpolation sets follow rule (2)", "[lmm]") {
  TempDir d("lmmrule");
  const double h = 0.25, q = 3.1, r = h * q;
  LmmRig rig(edge_scene(d, h, q));
  const LightMeshGrid& g = rig.method->grid();
  // No node layer on the floor by default (the lattice's irrational phase).
  double frac = std::fmod(-g.origin.y / h, 1.0);
  REQUIRE(std::min(frac, 1.0 - frac) > 0.1);
  SurfacePoint sp;
  sp.p = glm::vec3(3.3f, 0.0f, -2.1f);
  sp.ng = sp.ngf = sp.n = glm::vec3(0, 1, 0);
  sp.scale = 20.0f, sp.object = 0;
  std::vector<uint64_t> bits(size_t(rig.method->words()));
  glm::ivec3 base;
  RayCounters rc;
  int m = rig.method->interpolation_set(sp, &base, bits.data(), rc);
  // Count by brute force: nodes inside the sphere and above the floor. The
  // board is at height 2 > r, so no segment is blocked.
  int expect = 0;
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i) {
        glm::dvec3 x = g.position({i, j, k}) - glm::dvec3(sp.p);
        if (glm::dot(x, x) < r * r && x.y > 0) ++expect;
      }
  REQUIRE(m == expect);
  REQUIRE(m > 40);
  REQUIRE(rc.segment == uint64_t(m));
  // Under the board, nodes above it are cut off by the segment test.
  LmmRig low(edge_scene(d, h, q));
  sp.p = glm::vec3(-3.3f, 1.8f, -2.1f);  // a point just below the board (normal +y)
  int m_blocked = low.method->interpolation_set(sp, &base, bits.data(), rc);
  int below = 0;
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i) {
        glm::dvec3 x = g.position({i, j, k});
        glm::dvec3 v = x - glm::dvec3(sp.p);
        if (glm::dot(v, v) < r * r && v.y > 0 && x.y < 2.0) ++below;
      }
  REQUIRE(m_blocked == below);
}

TEST_CASE("lmm: a module that ignores glass gets it right through the host's pass",
          "[lmm][modules]") {
  TempDir d("lmmopaque");
  write_shadow_meshes(d);
  write_text(d / "scene.json", shadow_scene(0.3, 2.1, 48).dump());
  auto render_with = [&](const std::string& module) {
    Scene s = load_scene(d / "scene.json");
    s.render.visibility = module;
    RenderOptions opt;
    opt.threads = 2;
    opt.module_search = {LMM_MODULE_DIR, fs::path(LMM_FIXTURE_DIR) / "lmm_test_opaque.so"};
    return render(s, opt);
  };
  RenderResult a = render_with("embree");
  RenderResult b = render_with("reference-opaque");
  REQUIRE(b.stats.extra["lightmesh"]["module"] == "reference-opaque");
  // The glass box's shadow is in the picture: some pixels see kt-attenuated light.
  int differ_from_opaque = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x)
      for (int c = 0; c < 3; ++c) {
        INFO("pixel " << x << "," << y);
        REQUIRE(b.image.at(x, y)[c] == Approx(a.image.at(x, y)[c]).margin(1e-6));
      }
  // Without the host's pass the module's answer would be 1 behind the glass:
  // make sure the scene has such nodes (the glass shadow falls on the floor).
  Scene s = load_scene(d / "scene.json");
  std::vector<KernelObject> objs = kernel_objects(s);
  EmbreeKernel k(objs, 1);
  for (double x = 2.0; x < 4.5; x += 0.1)
    if (k.transparent_transmittance({float(x), 0.05f, 2.0f}, s.lights[0].position) < 1.0f)
      ++differ_from_opaque;
  REQUIRE(differ_from_opaque > 3);
}

TEST_CASE("lmm: planar objects are grouped by plane (the blocks traced coherently)",
          "[lmm][planar]") {
  Scene s;
  s.materials.resize(2);
  s.materials[0].kd = glm::vec3(0.5f);
  s.materials[1].kd = glm::vec3(0.0f);  // no light term: never grouped
  auto quad = [](float x0, float y, float lift, uint32_t material) {
    Object o;
    o.material = material;
    o.positions = {
        {x0, y, -1.0f}, {x0 + 2.0f, y, -1.0f}, {x0 + 2.0f, y + lift, 1.0f}, {x0, y, 1.0f}};
    o.triangles = {{0, 1, 2}, {0, 2, 3}};
    return o;
  };
  s.objects = {quad(-1.0f, 0.0f, 0.0f, 0),   // the ground plane y = 0
               quad(5.0f, 0.0f, 0.0f, 0),    // the same plane: the same group
               quad(-1.0f, 0.0f, 1e-3f, 0),  // one corner lifted: not planar
               quad(-1.0f, 1.0f, 0.0f, 0),   // y = 1: a second group
               quad(-1.0f, 0.0f, 0.0f, 1),   // kd = 0
               quad(5.0f, 0.0f, 2e-7f, 0)};  // lifted by less than an ulp of 7: planar
  Object tet;
  tet.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  s.objects.push_back(tet);
  const PlanarGroups pg(s);
  REQUIRE(pg.groups() == 2);
  REQUIRE(pg.group_of(0) == 0);
  REQUIRE(pg.group_of(1) == 0);
  REQUIRE(pg.group_of(2) == -1);
  REQUIRE(pg.group_of(3) == 1);
  REQUIRE(pg.group_of(4) == -1);
  REQUIRE(pg.group_of(5) == 0);
  REQUIRE(pg.group_of(6) == -1);
  REQUIRE(pg.group_of(7) == -1);  // no such object
}

TEST_CASE("lmm: the breadth-first block shading equals the depth-first recursion", "[lmm][shade]") {
  // Rays from above at the mirror slab and the glass box (and the floor and
  // box around them), 4x4 at a time: every radiance exactly as shade_point's
  // recursion with the light mesh as its visibility gives it.
  TempDir d("lmmtree");
  write_shadow_meshes(d);
  write_text(d / "scene.json", shadow_scene(0.3, 2.1, 8).dump());
  LmmRig rig(d / "scene.json");
  const Tracer recursive(rig.scene, *rig.kernel, rig.method.get());
  const size_t nl = rig.scene.lights.size();
  const glm::vec3 eye(0.3f, 9.0f, 4.0f);
  int compared = 0, with_secondary = 0;
  for (glm::vec3 target : {glm::vec3(-3.9f, 1.5f, -1.0f), glm::vec3(2.5f, 1.2f, 2.0f),
                           glm::vec3(-2.0f, 0.0f, 0.5f), glm::vec3(2.2f, 0.6f, 1.5f)})
    for (int by = 0; by < 4; ++by)
      for (int bx = 0; bx < 4; ++bx) {
        SurfacePoint sp[16];
        glm::vec3 dir[16];
        std::vector<uint8_t> need(16 * nl);
        std::vector<float> S(16 * nl, 0.0f);
        int n = 0;
        for (int k = 0; k < 16; ++k) {
          const glm::vec3 t =
              target + 0.07f * glm::vec3(bx * 4 + k % 4 - 8, 0.0f, by * 4 + k / 4 - 8);
          dir[n] = glm::normalize(t - eye);
          const RayHitRecord h = rig.tracer->closest_hit(eye, dir[n]);
          if (!h.hit()) continue;
          sp[n] = rig.tracer->surface_point(h, dir[n]);
          rig.tracer->lights_needed(sp[n], &need[size_t(n) * nl]);
          ++n;
        }
        RayCounters rc;
        for (int k = 0; k < n; ++k)
          rig.method->visibility(*rig.tracer, sp[k], 0, &need[size_t(k) * nl], &S[size_t(k) * nl],
                                 rc);
        glm::vec3 color[16];
        RayCounters rb;
        shade_block_lmm(*rig.tracer, *rig.method, n, sp, dir, need.data(), S.data(), color, rb);
        RayCounters rr;
        for (int k = 0; k < n; ++k) {
          const glm::vec3 ref = recursive.shade_point(sp[k], dir[k], 0, &need[size_t(k) * nl],
                                                      &S[size_t(k) * nl], rr);
          for (int c = 0; c < 3; ++c) {
            INFO("target " << target.x << "," << target.z << " point " << k);
            REQUIRE(color[k][c] == ref[c]);
          }
          ++compared;
        }
        REQUIRE(rb.reflection == rr.reflection);
        REQUIRE(rb.refraction == rr.refraction);
        if (rb.reflection + rb.refraction > 0) ++with_secondary;
      }
  INFO("points " << compared);
  REQUIRE(compared > 200);
  REQUIRE(with_secondary > 8);  // the blocks aimed at the mirror and the glass
}
