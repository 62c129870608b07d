// --penumbra light (pipeline/penumbra.h): the default unchanged, radius 0 is
// rt, shadow profiles against the area reference (contact shadows close,
// far ones widen, a blocker near the light, a receiver inside the light),
// every back end alike, blocker distances of modules and host alike,
// determinism, bad input.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>

#include "core/embree/embree_kernel.h"
#include "core/error.h"
#include "core/metrics.h"
#include "core/scene.h"
#include "pipeline/area_light.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/module_registry.h"
#include "pipeline/penumbra.h"
#include "pipeline/render.h"
#include "pipeline/shade_block.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

bool same_bits(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height &&
         std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0;
}

Image render_light(Scene s, const std::string& method, const std::string& penumbra, int threads = 2,
                   bool reverse = false) {
  s.render.method = method;
  s.render.lightmesh.penumbra = penumbra;
  s.render.light_samples = 256;
  RenderOptions opt;
  opt.threads = threads;
  opt.reverse_tile_order = reverse;
  opt.module_search = {LMM_MODULE_DIR, fs::path(LMM_FIXTURE_DIR) / "lmm_test_opaque.so"};
  return render(s, opt).image;
}

// A floor (y = 0) and a thin wall standing on it, x in [-0.05, 0.05], y in
// [0, 3], z in [-3, 3]; one light of radius R at (-4, 6, 0). The wall's end
// z = 3 casts a shadow edge on the floor that starts at the wall (contact)
// and widens away from it.
Json wall_scene(const TempDir& d, double R, glm::dvec3 light = {-4, 6, 0}) {
  write_quad_obj(d / "floor.obj", 12.0);
  write_box_obj(d / "wall.obj", {-0.05, 0.0, -3.0}, {0.05, 3.0, 3.0});
  return Json{{"format", "whitted-scene-1"},
              {"camera",
               {{"eye", {6, 8, 8}},
                {"look_at", {1, 0, 2}},
                {"fov_y_deg", 45},
                {"width", 64},
                {"height", 48}}},
              {"ambient", 0.1},
              {"lights",
               {{{"type", "point"},
                 {"position", {light.x, light.y, light.z}},
                 {"intensity", 1},
                 {"radius", R}}}},
              {"objects", {{{"mesh", "floor.obj"}}, {{"mesh", "wall.obj"}}}},
              {"render", {{"method", "lmm"}, {"lightmesh", {{"h", 0.2}, {"penumbra", "light"}}}}}};
}

// Everything --penumbra light needs, built as render() builds it.
struct Rig {
  Scene scene;
  std::vector<KernelObject> objs;
  std::unique_ptr<EmbreeKernel> kernel;
  std::unique_ptr<Tracer> tracer;
  std::unique_ptr<VisibilityModule> module;
  std::unique_ptr<PenumbraMesh> mesh;
  std::unique_ptr<AreaLights> area;
  std::unique_ptr<Tracer> area_tracer;
  Rig(const TempDir& d, const Json& j, const std::string& module_name = "embree") {
    write_text(d / "scene.json", j.dump());
    scene = load_scene(d / "scene.json");
    objs = kernel_objects(scene);
    kernel = std::make_unique<EmbreeKernel>(objs, 2);
    tracer = std::make_unique<Tracer>(scene, *kernel);
    ModuleRegistry reg({LMM_MODULE_DIR});
    module = std::make_unique<VisibilityModule>(reg.select(module_name, "test"), "");
    const double h = *scene.render.lightmesh.h;
    const LightMeshGrid grid =
        lightmesh_grid_for(scene, h / PenumbraMesh::kFinest, h * scene.render.lightmesh.r_over_h);
    module->set_scene(scene, float(grid.h * 1e-4), &grid);
    mesh = std::make_unique<PenumbraMesh>(scene, *kernel, *module, grid);
    area = std::make_unique<AreaLights>(scene, 4096);
    area_tracer = std::make_unique<Tracer>(scene, *kernel, area.get());
  }
  static SurfacePoint floor_point(double x, double z) {
    SurfacePoint sp;
    sp.p = glm::vec3(float(x), 0.0f, float(z));
    sp.ng = sp.ngf = sp.n = glm::vec3(0, 1, 0);
    sp.scale = 12.0f;
    sp.object = 0;
    return sp;
  }
  // S of light 0 (the cosine included) at a floor point: lmm, and area:4096.
  float lmm_S(double x, double z) const {
    RayCounters rc;
    uint8_t need[1] = {1};
    float S[1] = {0};
    mesh->visibility(*tracer, floor_point(x, z), 0, need, S, rc);
    return S[0];
  }
  float area_S(double x, double z) const {
    RayCounters rc;
    uint8_t need[1] = {1};
    float S[1] = {0};
    area->visibility(*area_tracer, floor_point(x, z), 0, need, S, rc);
    return S[0];
  }
};

// The shadow edge's profile across z at floor distance x, normalised to the
// lit value: its 10-90 % width and the samples.
struct Profile {
  std::vector<double> v;
  double width = 0;
};
template <class F>
Profile profile(F&& S, double x, double z0, double z1, int n) {
  Profile p;
  const double lit = S(x, z1 + 3.0);
  for (int i = 0; i < n; ++i) p.v.push_back(S(x, z0 + (z1 - z0) * i / (n - 1)) / lit);
  auto cross = [&](double level) -> double {
    for (int i = 1; i < n; ++i)
      if ((p.v[i - 1] - level) * (p.v[i] - level) <= 0 && p.v[i] != p.v[i - 1])
        return z0 + (z1 - z0) * (i - 1 + (level - p.v[i - 1]) / (p.v[i] - p.v[i - 1])) / (n - 1);
    return NAN;
  };
  p.width = std::fabs(cross(0.9) - cross(0.1));
  return p;
}

// Each of n points alone (visibility(): its own search and rays) against its
// S from a batch: within `tol` of it, each point's comparison reported;
// `alone` gets the points' own S. Returns how many interpolate alone.
int check_batch_against_alone(const Rig& rig, const SurfacePoint* sp, int n, const float* S,
                              float tol, float* alone) {
  RayCounters rc;
  const uint8_t need[1] = {1};
  int interpolated = 0;
  for (int k = 0; k < n; ++k) {
    rig.mesh->visibility(*rig.tracer, sp[k], 0, need, &alone[k], rc);
    const PenumbraMesh::Estimate e = rig.mesh->estimate(sp[k], 0, rc);
    INFO("point " << k << ": path " << int(e.path) << ", batch " << S[k] << ", alone " << alone[k]);
    interpolated += e.path == PenumbraMesh::Path::Interpolated;
    CHECK(std::fabs(S[k] - alone[k]) <= tol);
  }
  return interpolated;
}

}  // namespace

TEST_CASE("penumbra: fixed is the default, and the key 'fixed' changes nothing", "[penumbra]") {
  Scene s = load_scene(fs::path(LMM_SCENES_DIR) / "default.json");
  s.camera.width = 96, s.camera.height = 72;
  REQUIRE(s.render.lightmesh.penumbra == "fixed");
  RenderOptions opt;
  opt.threads = 2;
  const Image by_default = render(s, opt).image;
  REQUIRE(same_bits(render_light(s, "lmm", "fixed"), by_default));
  // light must differ, or the comparison above proves nothing.
  REQUIRE(compare_images(render_light(s, "lmm", "light"), by_default).rmse > 1e-3);
}

TEST_CASE("penumbra: lights of radius 0 give rt's image bit for bit", "[penumbra]") {
  for (const char* name : {"default.json", "park.json"}) {
    INFO(name);
    Scene s = load_scene(fs::path(LMM_SCENES_DIR) / name);
    s.camera.width = 96, s.camera.height = 72;
    for (PointLight& l : s.lights) l.radius = 0.0f;
    const Image rt = render_light(s, "rt", "fixed");
    REQUIRE(same_bits(render_light(s, "lmm", "light"), rt));
    for (PointLight& l : s.lights) l.radius = 0.5f;
    REQUIRE(compare_images(render_light(s, "lmm", "light"), rt).rmse > 1e-4);
  }
}

TEST_CASE("penumbra: a contact shadow closes at the wall and widens away, as area's",
          "[penumbra]") {
  TempDir d("penumbra_wall");
  const Rig rig(d, wall_scene(d, 1.0));
  auto lmm = [&](double x, double z) { return double(rig.lmm_S(x, z)); };
  auto area = [&](double x, double z) { return double(rig.area_S(x, z)); };
  // The end z = 3's shadow edge, near the wall (x = 0.4) and far (x = 3).
  const Profile ln = profile(lmm, 0.4, 2.0, 4.5, 101), an = profile(area, 0.4, 2.0, 4.5, 101);
  const Profile lf = profile(lmm, 3.0, 1.5, 6.5, 101), af = profile(area, 3.0, 1.5, 6.5, 101);
  INFO("widths near: lmm " << ln.width << " area " << an.width << "; far: lmm " << lf.width
                           << " area " << af.width);
  // The reference itself: the edge widens with the distance to the wall.
  REQUIRE(an.width < 0.4 * af.width);
  // lmm follows it: within 35 % of area's width far, 0.25 near, and the same contrast.
  CHECK(ln.width < 0.4 * lf.width);
  CHECK(std::fabs(lf.width - af.width) < 0.35 * af.width);
  CHECK(std::fabs(ln.width - an.width) < 0.25);
  double worst = 0, mean = 0;
  for (size_t i = 0; i < lf.v.size(); ++i) {
    worst = std::max({worst, std::fabs(lf.v[i] - af.v[i]), std::fabs(ln.v[i] - an.v[i])});
    mean += std::fabs(lf.v[i] - af.v[i]) + std::fabs(ln.v[i] - an.v[i]);
  }
  mean /= double(2 * lf.v.size());
  INFO("profile error: mean " << mean << " worst " << worst);
  if (std::getenv("LMM_PRINT_PROFILES"))
    for (size_t i = 0; i < lf.v.size(); ++i)
      std::printf("%zu near %.3f %.3f far %.3f %.3f\n", i, ln.v[i], an.v[i], lf.v[i], af.v[i]);
  // The worst point is next to the contact, where r / h < 2 on the finest
  // level: a set of a few nodes, its mean in coarse steps.
  CHECK(mean < 0.05);
  CHECK(worst < 0.3);
}

TEST_CASE("penumbra: a pixel block's points interpolated together get each one's own S",
          "[penumbra]") {
  TempDir d("penumbra_block");
  const Rig rig(d, wall_scene(d, 1.0));
  rig.mesh->set_shared_work(false);  // each point's own rays: exactly visibility()'s S
  // 16 floor points on the wall's far shadow edge, their shading normals
  // tilted apart so that each searches alone and the lanes' planes differ
  // (pipeline/penumbra_ball.cpp groups them all the same): up to 40 degrees
  // (their rays in packets), or up to 86 (a scattered group: one stream).
  const float tilt = GENERATE(0.23f, 0.5f);
  INFO("tilt step " << tilt << " rad");
  SurfacePoint sp[16];
  for (int k = 0; k < 16; ++k) {
    sp[k] = Rig::floor_point(2.0 + 0.05 * (k % 4), 4.35 + 0.08 * (k / 4));
    const float a = (k % 2 ? tilt : -tilt) * float(1 + k % 3);
    sp[k].n = glm::vec3(std::sin(a), std::cos(a), 0.0f);
  }
  uint8_t need[16];
  std::fill(need, need + 16, uint8_t(1));
  float S[16];
  RayCounters rc;
  rig.mesh->visibility16(*rig.tracer, sp, 16, need, S, rc);
  int interpolated = 0, differ = 0;
  for (int k = 0; k < 16; ++k) {
    float one = -1;
    rig.mesh->visibility(*rig.tracer, sp[k], 0, need, &one, rc);
    const PenumbraMesh::Estimate e = rig.mesh->estimate(sp[k], 0, rc);
    interpolated += e.path == PenumbraMesh::Path::Interpolated && e.nodes > 1;
    INFO("point " << k << ": block " << S[k] << ", alone " << one);
    differ += S[k] != one;
  }
  // Most of them on the edge (a mix of lit and dark nodes, rays traced).
  REQUIRE(interpolated >= 10);
  CHECK(differ == 0);
}

TEST_CASE("penumbra: mirror hits batched breadth first equal the depth-first recursion",
          "[penumbra][shade]") {
  TempDir d("penumbra_mirror");
  Json j = wall_scene(d, 1.0);
  // A mirror slab at x = 2.5 whose reflections of the floor fall on the
  // wall's shadow edge (z about 3.6 at x = 0.8).
  write_box_obj(d / "mirror.obj", {2.5, 0.0, -4.0}, {2.6, 2.0, 6.0});
  j["objects"].push_back({{"mesh", "mirror.obj"}, {"material", {{"kd", 0.05}, {"ks", 0.8}}}});
  const Rig rig(d, j);
  rig.mesh->set_shared_work(false);  // each hit's own search and rays: the recursion's S
  const Tracer tracer(rig.scene, *rig.kernel, rig.mesh.get());
  const size_t nl = rig.scene.lights.size();
  SurfacePoint sp[16];
  glm::vec3 dir[16];
  std::vector<uint8_t> need(16 * nl);
  std::vector<float> S(16 * nl, 0.0f);
  for (int k = 0; k < 16; ++k) {
    sp[k].p = glm::vec3(2.5f, 0.4f + 0.05f * float(k % 4), 3.45f + 0.05f * float(k / 4));
    sp[k].ng = sp[k].ngf = sp[k].n = glm::vec3(-1, 0, 0);
    sp[k].scale = 6.0f, sp[k].object = 2;
    dir[k] = glm::normalize(glm::vec3(1.0f, -0.3f, 0.0f));
    tracer.lights_needed(sp[k], &need[size_t(k) * nl]);
  }
  RayCounters rc;
  tracer.block_visibility(sp, 16, need.data(), S.data(), rc);
  const auto interpolated = [&] {
    return rig.mesh->stats()["points"]["interpolated"].get<uint64_t>();
  };
  const uint64_t before = interpolated();
  glm::vec3 batched[16];
  shade_block_batched(tracer, 16, sp, dir, need.data(), S.data(), batched, rc);
  const uint64_t reflected = interpolated() - before;
  int differ = 0;
  for (int k = 0; k < 16; ++k) {
    const glm::vec3 one =
        tracer.shade_point(sp[k], dir[k], 0, &need[size_t(k) * nl], &S[size_t(k) * nl], rc);
    differ += one != batched[k];
  }
  // The reflections land in the penumbra: most interpolate, with rays.
  REQUIRE(reflected >= 10);
  REQUIRE(rc.reflection >= 32);
  CHECK(differ == 0);
}

TEST_CASE("penumbra: a group whose normals scatter shares segment rays in its stream call",
          "[penumbra]") {
  // Eight points 0.004 apart on the wall's shadow edge (x = 0.8, z about
  // 3.6): four facing up, four with normals tilted 60 degrees either way
  // about x (as leaves), so that the group's normals spread too far for
  // packets and its rays go in one stream call. Points facing alike share.
  TempDir d("penumbra_stream_share");
  const Rig rig(d, wall_scene(d, 1.0));
  SurfacePoint sp[8];
  const float c = 0.5f, s = 0.8660254f;
  for (int k = 0; k < 8; ++k) {
    sp[k] = Rig::floor_point(0.8 + 0.004 * (k % 4), 3.6 + 0.004 * (k / 4));
    if (k >= 4) sp[k].n = sp[k].ngf = sp[k].ng = glm::vec3(0.0f, c, k % 2 ? s : -s);
  }
  uint8_t need[8];
  std::fill(need, need + 8, uint8_t(1));
  float S[8], alone[8];
  RayCounters rc;
  const auto stat = [&](const char* key) { return rig.mesh->stats()[key].get<uint64_t>(); };
  const uint64_t streamed0 = stat("segment_tests_in_streams"),
                 shared0 = stat("segment_tests_shared");
  rig.mesh->visibility_batch(*rig.tracer, sp, 8, 0, need, S, rc);
  const uint64_t streamed = stat("segment_tests_in_streams") - streamed0,
                 shared = stat("segment_tests_shared") - shared0;
  // A shared segment moves S by little (a point that lost its share would
  // fall back to its own ray's 0 or 1).
  const int interpolated = check_batch_against_alone(rig, sp, 8, S, 0.02f, alone);
  CHECK(S[0] == alone[0]);  // the first point's rays are its own
  REQUIRE(interpolated >= 6);
  CHECK(streamed > 0);
  CHECK(shared > 0);
}

TEST_CASE("penumbra: a block that lies in two places shares its blocker search by clusters",
          "[penumbra]") {
  // Eight floor points on the wall's shadow edge at x = 0.8 (z about 3.6)
  // and eight at x = 3 (z about 5.25): the block as a whole spreads far over
  // a tenth of the search radius (0.035 for R = 1), each group of eight lies
  // within 0.013 of its first point.
  TempDir d("penumbra_clusters");
  const Rig rig(d, wall_scene(d, 1.0));
  SurfacePoint sp[16];
  for (int k = 0; k < 16; ++k) {
    const double x = k < 8 ? 0.8 : 3.0, z = k < 8 ? 3.6 : 5.25;
    sp[k] = Rig::floor_point(x + 0.004 * (k % 4), z + 0.004 * ((k / 4) % 2));
  }
  uint8_t need[16];
  std::fill(need, need + 16, uint8_t(1));
  float S[16], alone[16];
  RayCounters rc;
  const auto searches = [&] { return rig.mesh->stats()["blocker_searches"].get<uint64_t>(); };
  const uint64_t before = searches();
  rig.mesh->visibility_batch(*rig.tracer, sp, 16, 0, need, S, rc);
  const uint64_t batch = searches() - before;
  // A cluster's search, made at its centroid, moves S by little.
  const int penumbra = check_batch_against_alone(rig, sp, 16, S, 0.02f, alone);
  REQUIRE(penumbra >= 12);
  CHECK(batch == 2);  // one per cluster (each point's own: 16)
}

TEST_CASE("penumbra: nearby points share segment rays, never across a wall between them",
          "[penumbra]") {
  // A plate at y = 3 over x > 0 casts a wide penumbra along x = 0 on the
  // floor; a low fence (x in [-0.01, 0.01], 0.4 high) runs along it, edge-on
  // to the light above x = 0. Floor points 0.06 apart on either side of
  // the fence interpolate on the same coarse level (step 0.4 for radius
  // about 1.1), close enough to share, but each sees nodes the other's
  // segments reach through the fence.
  TempDir d("penumbra_share");
  Json j = wall_scene(d, 1.0, {0, 6, -1});
  write_box_obj(d / "wall.obj", {-0.01, 0.0, -3.0}, {0.01, 0.4, 3.0});
  write_box_obj(d / "plate.obj", {0.0, 2.9, -3.0}, {3.0, 3.0, 3.0});
  j["objects"].push_back({{"mesh", "plate.obj"}});
  const Rig rig(d, j);
  // Lanes: 0 and 1 on the fence's -x side, 2 and 3 on its +x side, 0.05
  // apart along it; all four lie within reach of lane 0.
  const glm::vec2 at[4] = {{-0.03f, 0.0f}, {-0.03f, 0.05f}, {0.03f, 0.0f}, {0.03f, 0.05f}};
  SurfacePoint sp[4];
  for (int k = 0; k < 4; ++k) sp[k] = Rig::floor_point(at[k].x, at[k].y);
  uint8_t need[4] = {1, 1, 1, 1};
  float S[4], alone[4];
  RayCounters rc;
  const auto stat = [&](const char* key) { return rig.mesh->stats()[key].get<uint64_t>(); };
  const uint64_t shared0 = stat("segment_tests_shared"), refused0 = stat("segment_sharing_refused");
  // As one batch (each point's own shadow ray traced inside), then alone.
  rig.mesh->visibility_batch(*rig.tracer, sp, 4, 0, need, S, rc);
  for (int k = 0; k < 4; ++k) {
    rig.mesh->visibility(*rig.tracer, sp[k], 0, need, &alone[k], rc);
    const PenumbraMesh::Estimate e = rig.mesh->estimate(sp[k], 0, rc);
    INFO("point " << k << ": path " << int(e.path) << ", radius " << e.radius << ", level "
                  << e.level << ", batch " << S[k] << ", alone " << alone[k]);
    REQUIRE(e.path == PenumbraMesh::Path::Interpolated);
    REQUIRE(e.level >= 3);  // step 0.4: the four lie within kShareSegment steps
    // Sharing moves S by little, and the clusters' first points not at all.
    CHECK(std::fabs(S[k] - alone[k]) <= 0.02f);
  }
  CHECK(S[0] == alone[0]);
  CHECK(S[2] == alone[2]);
  // Lane 1 shares lane 0's rays; lanes 2 and 3 lie across the fence from
  // lane 0, so they are refused and each traces its own.
  CHECK(stat("segment_sharing_refused") - refused0 == 2);
  CHECK(stat("segment_tests_shared") > shared0);
}

TEST_CASE("penumbra: a blocker near the light, and a receiver inside the light's radius",
          "[penumbra]") {
  SECTION("a small plate just under the light: a faint, wide shadow, as area's") {
    TempDir d("penumbra_near_light");
    Json j = wall_scene(d, 1.0, {0, 6, 0});
    write_box_obj(d / "wall.obj", {-0.3, 5.0, -0.3}, {0.3, 5.05, 0.3});
    const Rig rig(d, j);
    double worst = 0;
    for (double x = -4.0; x <= 4.0; x += 0.25) {
      const double a = rig.area_S(x, 0.0), l = rig.lmm_S(x, 0.0);
      if (std::getenv("LMM_PRINT_PROFILES")) std::printf("x %.2f lmm %.3f area %.3f\n", x, l, a);
      worst = std::max(worst, std::fabs(a - l));
    }
    INFO("worst |lmm - area| " << worst);
    // rt's hard shadow is 0 under the plate, 0.8 from area. lmm's search sees
    // the plate from the nodes under it only (blockers at 5/6 of the way to
    // the light off P's own ray escape it: docs/method.md), so lmm is up to
    // 0.15 too bright beside the hard shadow.
    CHECK(rig.area_S(0.0, 0.0) > 0.6);
    CHECK(worst < 0.15);
  }
  SECTION("the floor within the light's radius: finite, in [0, 1], near area") {
    TempDir d("penumbra_inside");
    const Rig rig(d, wall_scene(d, 2.0, {1.5, 1.0, 0}));
    double worst = 0;
    for (double x = 0.2; x <= 4.0; x += 0.2) {
      const double l = rig.lmm_S(x, 0.5), a = rig.area_S(x, 0.5);
      REQUIRE(std::isfinite(l));
      REQUIRE(l >= 0.0);
      REQUIRE(l <= 1.0);
      worst = std::max(worst, std::fabs(l - a));
    }
    INFO("worst |lmm - area| " << worst);
    CHECK(worst < 0.15);
  }
}

TEST_CASE("penumbra: every back end gives the image of the embree module", "[penumbra]") {
  TempDir d("penumbra_backends");
  write_text(d / "scene.json", wall_scene(d, 1.0).dump());
  Scene s = load_scene(d / "scene.json");
  s.render.visibility = "embree";
  const Image ref = render_light(s, "lmm", "light");
  ModuleRegistry reg({LMM_MODULE_DIR, fs::path(LMM_FIXTURE_DIR) / "lmm_test_opaque.so"});
  int compared = 0;
  for (const ModuleInfo& m : reg.modules()) {
    if (m.name == "embree") continue;
    if (!m.usable) {
      WARN("module " << m.name << " left out: " << m.probe_message);
      continue;
    }
    INFO("module " << m.name);
    s.render.visibility = m.name;
    const ImageErrors c = compare_images(render_light(s, "lmm", "light"), ref);
    // The modules' node values agree to the last bit but for nodes within
    // float rounding of a surface's shadow boundary; their blocker distances
    // (module or host rays) to float precision.
    CHECK(c.rmse < 2e-3);
    CHECK(c.frac_over_1_255 < 0.01);
    ++compared;
  }
  REQUIRE(compared >= 2);  // reference and the opaque-only fixture at least
}

TEST_CASE("penumbra: blocker distances of the modules and the host agree", "[penumbra]") {
  TempDir d("penumbra_distances");
  write_text(d / "scene.json", wall_scene(d, 1.0).dump());
  const Scene s = load_scene(d / "scene.json");
  std::vector<KernelObject> ko = kernel_objects(s);
  EmbreeKernel k(ko, 1);
  ModuleRegistry reg({LMM_MODULE_DIR});
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(-1.0f, 5.0f), uy(0.01f, 2.5f), uz(-4.0f, 4.0f);
  std::vector<glm::vec3> pts(2000);
  for (glm::vec3& p : pts) p = {ux(rng), uy(rng), uz(rng)};
  std::vector<float> host(pts.size());
  int shadowed = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    host[i] = k.opaque_blocker(pts[i], s.lights[0].position, 1e-5f);
    shadowed += host[i] < INFINITY;
  }
  REQUIRE(shadowed > 200);  // the wall hides a good share of the points
  const ModuleInfo* gl = nullptr;
  for (const ModuleInfo& m : reg.modules())
    if (m.name == "gl-shadowmap") gl = &m;
  const bool gl_usable = gl && gl->usable;
  if (!gl_usable) WARN("gl-shadowmap left out: " << (gl ? gl->probe_message : "not found"));
  std::vector<const char*> exact = {"embree", "reference"};
  if (gl_usable) exact.push_back("gl-shadowmap");  // blockers=rays, its default
  for (const char* name : exact) {
    INFO(name);
    VisibilityModule m(reg.select(name, "test"), "");
    REQUIRE(m.has_blocker_distance());
    m.set_scene(s, 1e-5f);
    std::vector<float> v(pts.size()), t(pts.size());
    m.query_blockers(0, pts.data(), pts.size(), v.data(), t.data());
    int mismatched = 0;
    double worst = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      if ((v[i] == 0.0f) != (t[i] < INFINITY)) ++mismatched;  // shadow <=> a blocker
      if ((t[i] < INFINITY) != (host[i] < INFINITY)) {
        ++mismatched;
        continue;
      }
      if (t[i] < INFINITY) worst = std::max(worst, double(std::fabs(t[i] - host[i])));
    }
    INFO("mismatched " << mismatched << " worst distance difference " << worst);
    CHECK(mismatched == 0);
    CHECK(worst < 1e-4);
  }
  // gl-shadowmap's blockers=map: the wall's distance from the light through
  // the node's texel plus the slope bias, so near, not equal (the bias is up
  // to 8 texel footprints, 1.6 % of the distance at 1024 texels); shadow and
  // light as the host's rays but for points within a texel of the wall's
  // silhouette (the edge rays re-test those).
  if (!gl_usable) return;
  VisibilityModule m(reg.select("gl-shadowmap", "test"), "blockers=map");
  REQUIRE(m.has_blocker_distance());
  m.set_scene(s, 1e-5f);
  std::vector<float> v(pts.size()), t(pts.size());
  m.query_blockers(0, pts.data(), pts.size(), v.data(), t.data());
  int mismatched = 0, compared = 0;
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    if ((v[i] == 0.0f) != (t[i] < INFINITY)) mismatched += 1000;  // never allowed
    if ((t[i] < INFINITY) != (host[i] < INFINITY)) {
      ++mismatched;
      continue;
    }
    if (!(t[i] < INFINITY)) continue;
    // Relative to the point's distance from the light: the map's texel
    // footprint and bias scale with it.
    const double dl = glm::length(s.lights[0].position - pts[i]);
    worst = std::max(worst, std::fabs(double(t[i]) - double(host[i])) / dl);
    ++compared;
  }
  INFO("gl-shadowmap: mismatched " << mismatched << " of " << pts.size() << ", compared "
                                   << compared << ", worst difference / distance " << worst);
  REQUIRE(compared > 200);
  CHECK(mismatched <= 20);
  CHECK(worst < 0.03);
}

TEST_CASE("penumbra: the same bits for 1 and 2 threads and either tile order", "[penumbra]") {
  Scene s = load_scene(fs::path(LMM_SCENES_DIR) / "default.json");
  s.camera.width = 128, s.camera.height = 96;
  const Image two = render_light(s, "lmm", "light", 2);
  REQUIRE(same_bits(render_light(s, "lmm", "light", 1), two));
  REQUIRE(same_bits(render_light(s, "lmm", "light", 2, true), two));
}

TEST_CASE("penumbra: a bad penumbra value or a misplaced --light-radius is one clear error",
          "[penumbra]") {
  TempDir d("penumbra_bad");
  Json j = minimal_scene();
  write_quad_obj(d / "quad.obj", 1.0);
  j["render"] = {{"method", "lmm"}, {"lightmesh", {{"h", 0.5}, {"penumbra", "soft"}}}};
  write_text(d / "scene.json", j.dump());
  REQUIRE_THROWS_WITH(load_scene(d / "scene.json"),
                      Contains("/render/lightmesh/penumbra") && Contains("\"light\""));
  j["render"]["lightmesh"]["penumbra"] = "fixed";
  write_text(d / "scene.json", j.dump());
  std::string err;
  REQUIRE(run_lmm(fmt::format("render {} -o {} --penumbra soft", (d / "scene.json").string(),
                              (d / "a.png").string()),
                  &err) != 0);
  REQUIRE_THAT(err, Contains("--penumbra"));
  REQUIRE(run_lmm(fmt::format("render {} -o {} --light-radius 1", (d / "scene.json").string(),
                              (d / "b.png").string()),
                  &err) != 0);
  REQUIRE_THAT(err, Contains("--penumbra light"));
  REQUIRE_FALSE(fs::exists(d / "a.png"));
  REQUIRE_FALSE(fs::exists(d / "b.png"));
}

TEST_CASE("penumbra: closest opaque blockers in packets equal the single rays'", "[penumbra]") {
  // prepare's closest hits of a block's shadowed points go in one packet
  // (EmbreeKernel::opaque_blockers16); a lane whose first hit is glass goes
  // on alone. Each lane must give opaque_blocker's distance exactly: through
  // panes (kt) onto an opaque box inside their stack, and onto nothing.
  TempDir d("penumbra_packets");
  Json objs = twelve_panes(d.path);
  write_box_obj(d / "box.obj", {-1.0, 1.5, -1.0}, {0.2, 1.9, 0.4});
  objs.push_back({{"mesh", "box.obj"}});
  Json j = minimal_scene();
  j["objects"] = objs;
  j["lights"] = {{{"type", "point"}, {"position", {0.4, 9.0, 0.3}}, {"intensity", 1}}};
  write_text(d / "scene.json", j.dump());
  const Scene s = load_scene(d / "scene.json");
  const EmbreeKernel k(kernel_objects(s), 1);
  const glm::vec3 c = s.lights[0].position;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> ux(-2.5f, 2.5f), uy(0.1f, 0.9f), uz(-2.5f, 2.5f);
  int differ = 0, through_glass = 0, unblocked = 0;
  for (int p = 0; p < 64; ++p) {
    glm::vec3 from[16];
    alignas(64) int valid[16];
    for (int l = 0; l < 16; ++l) {
      from[l] = {ux(rng), uy(rng), uz(rng)};
      valid[l] = (l + p) % 5 == 0 ? 0 : -1;  // some lanes masked off
    }
    float t[16];
    k.opaque_blockers16(valid, from, c, 0.0f, t);
    for (int l = 0; l < 16; ++l) {
      const float single = valid[l] ? k.opaque_blocker(from[l], c, 0.0f) : INFINITY;
      differ += !(t[l] == single || (std::isinf(t[l]) && std::isinf(single)));
      if (!valid[l]) continue;
      through_glass += single < INFINITY && k.transparent_transmittance(from[l], c) < 1.0f;
      unblocked += std::isinf(single);
    }
  }
  INFO(differ << " lanes differ; " << through_glass << " blocked behind glass, " << unblocked
              << " unblocked");
  REQUIRE(differ == 0);  // tolerance 0: the same rays
  REQUIRE(through_glass > 50);
  REQUIRE(unblocked > 50);
}
