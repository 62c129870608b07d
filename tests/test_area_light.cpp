// Method area (pipeline/area_light.h): radius 0 is rt, an analytic half-hidden
// disk, convergence towards a many-sample image, determinism, bad options.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>

#include "core/embree/embree_kernel.h"
#include "core/metrics.h"
#include "core/scene.h"
#include "pipeline/area_light.h"
#include "pipeline/render.h"
#include "pipeline/tracer.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

Image render_scene(Scene s, const std::string& method, int samples, int threads = 2,
                   bool reverse = false) {
  s.render.method = method;
  s.render.light_samples = samples;
  RenderOptions opt;
  opt.threads = threads;
  opt.reverse_tile_order = reverse;
  return render(s, opt).image;
}

bool same_bits(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height &&
         std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0;
}

// A floor, a box over it and a light of radius 0.6 above: a soft-edged shadow.
Scene box_scene(const TempDir& d, int w, int h) {
  write_quad_obj(d / "floor.obj", 8.0);
  write_box_obj(d / "box.obj", {-0.8, 0.5, -0.8}, {0.8, 1.4, 0.8});
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {0, 6, 6}},
           {"look_at", {0, 0, 0}},
           {"fov_y_deg", 40},
           {"width", w},
           {"height", h}}},
         {"ambient", 0.1},
         {"lights",
          {{{"type", "point"}, {"position", {0.7, 4, 0.3}}, {"intensity", 1}, {"radius", 0.6}}}},
         {"objects", {{{"mesh", "floor.obj"}}, {{"mesh", "box.obj"}}}},
         {"render", {{"method", "rt"}}}};
  write_text(d / "scene.json", j.dump());
  return load_scene(d / "scene.json");
}

}  // namespace

TEST_CASE("area: radius 0, or one sample, gives rt's image bit for bit", "[area]") {
  for (const char* name : {"default.json", "park.json"}) {
    INFO(name);
    Scene s = load_scene(fs::path(LMM_SCENES_DIR) / name);
    s.camera.width = 96, s.camera.height = 72;
    for (PointLight& l : s.lights) l.radius = 0.0f;
    const Image rt = render_scene(s, "rt", 1);
    REQUIRE(same_bits(render_scene(s, "area", 16), rt));
    // A real radius must change it, or the test above proves nothing.
    for (PointLight& l : s.lights) l.radius = 0.5f;
    REQUIRE(compare_images(render_scene(s, "area", 16), rt).rmse > 1e-4);
    // One sample is the centre, whatever the radius: rt again.
    REQUIRE(same_bits(render_scene(s, "area", 1), rt));
  }
}

TEST_CASE("area: a disk light half hidden by a half-plane through its centre gives half",
          "[area]") {
  // Light: centre (0, 5, 0), radius 1. Points on the axis below it see the
  // disk horizontal; an opaque half-plane x < 0 just under the light hides
  // the disk's x < 0 half exactly. Unhidden, a point at depth H below the
  // disk gets the mean of cos = H / sqrt(H^2 + rho^2) over the disk:
  // (2 H / R^2) (sqrt(H^2 + R^2) - H).
  TempDir d("area_half");
  const double y = 5.0 - 1e-3;
  write_obj(d / "half.obj", {{-20, y, -20}, {0, y, -20}, {0, y, 20}, {-20, y, 20}},
            {{0, 2, 1}, {0, 3, 2}});
  Json j = minimal_scene();
  j["objects"] = {{{"mesh", "half.obj"}}};
  j["lights"][0]["radius"] = 1.0;
  write_text(d / "scene.json", j.dump());
  const Scene s = load_scene(d / "scene.json");
  std::vector<KernelObject> ko = kernel_objects(s);
  EmbreeKernel k(ko, 1);
  const int N = 64;
  AreaLights area(s, N);
  Tracer t(s, k, &area);
  double worst = 0.0, mean_rel = 0.0;
  const int points = 64;
  for (int i = 0; i < points; ++i) {
    SurfacePoint sp{};
    const float py = -0.05f * float(i);  // distinct points: distinct sample shifts
    sp.p = {0.0f, py, 0.0f};
    sp.ng = sp.ngf = sp.n = {0.0f, 1.0f, 0.0f};
    sp.scale = std::max(1.0f, std::fabs(py));
    sp.object = 0;
    const uint8_t need = 1;
    float S = -1;
    RayCounters rc;
    area.visibility(t, sp, 0, &need, &S, rc);
    REQUIRE(rc.area_shadow == uint64_t(N));
    const double H = 5.0 - py;
    const double half = 0.5 * (2.0 * H) * (std::sqrt(H * H + 1.0) - H);
    const double rel = (S - half) / half;
    worst = std::max(worst, std::fabs(rel));
    mean_rel += rel / points;
  }
  // The sampling's error for a straight edge through the disk: the edge x = 0
  // is u = 1/2 under the concentric map, and of the first 64 points of the
  // R2 sequence's u (a Kronecker sequence) at most 2 of the 32 expected fall
  // on the wrong side for any shift: 6.25 %, so each point within 7 %; the
  // shifts vary per point, so their mean within 1 %.
  CHECK(worst < 0.07);
  CHECK(std::fabs(mean_rel) < 0.01);

  // Unhidden (beside the half-plane's shadow, H = 5): the mean cosine, a
  // smooth integrand, to 5e-4 (measured 1.6e-4; a square instead of the disk
  // is off by 3.4e-3).
  {
    j["objects"][0]["transform"] = {{{"translate", {0, -1000, 0}}}};  // out of the way
    write_text(d / "open.json", j.dump());
    const Scene so = load_scene(d / "open.json");
    std::vector<KernelObject> kobj = kernel_objects(so);
    EmbreeKernel kopen(kobj, 1);
    Tracer to(so, kopen, &area);
    SurfacePoint sp{};
    sp.ng = sp.ngf = sp.n = {0.0f, 1.0f, 0.0f};
    sp.scale = 1.0f, sp.object = 0;
    const uint8_t need = 1;
    float S = -1;
    RayCounters rc;
    area.visibility(to, sp, 0, &need, &S, rc);
    const double H = 5.0, full = (2.0 * H) * (std::sqrt(H * H + 1.0) - H);
    CHECK(std::fabs(S - full) < 5e-4);
  }

  // Outside the shadow, one sample is the centre: exactly the point light.
  AreaLights one(s, 1);
  Tracer t1(s, k, &one);
  SurfacePoint sp{};
  sp.p = {3.0f, 0.0f, 1.0f};
  sp.ng = sp.ngf = sp.n = glm::normalize(glm::vec3(0.2f, 1.0f, 0.1f));
  sp.scale = 3.0f, sp.object = 0;
  const uint8_t need = 1;
  float S = -1;
  RayCounters rc;
  one.visibility(t1, sp, 0, &need, &S, rc);
  REQUIRE(S == glm::dot(sp.n, glm::normalize(s.lights[0].position - sp.p)));
}

TEST_CASE("area: error against a 4096-sample image falls at least as N^-1/2", "[area]") {
  TempDir d("area_conv");
  const Scene s = box_scene(d, test_size(64, 32), test_size(48, 24));
  const Image ref = render_scene(s, "area", 4096);
  double prev = 0;
  for (int N : {4, 16, 64}) {
    const double e = compare_images(render_scene(s, "area", N), ref).rmse;
    INFO("N " << N << " rmse " << e << " previous " << prev);
    REQUIRE(e > 0.0);
    // 4x the samples: at most half the error (N^-1/2); low discrepancy does better.
    if (prev > 0) REQUIRE(e <= 0.5 * prev);
    prev = e;
  }
}

TEST_CASE("area: the same bits for any thread count and tile order", "[area]") {
  TempDir d("area_det");
  const Scene s = box_scene(d, 61, 37);  // not a multiple of the 16-pixel tile
  const Image a = render_scene(s, "area", 16, 1);
  REQUIRE(same_bits(render_scene(s, "area", 16, 2, /*reverse=*/true), a));
  REQUIRE(same_bits(render_scene(s, "area", 16, 3), a));
  REQUIRE_FALSE(same_bits(render_scene(s, "area", 15, 2), a));
}

TEST_CASE("area: bad --light-samples and --light-radius are one clear line, exit 1",
          "[area][cli]") {
  TempDir d("area_cli");
  write_quad_obj(d / "quad.obj", 3.0);
  write_text(d / "scene.json", minimal_scene().dump());
  const std::string base = fmt::format("render {} -o {} --method area ",
                                       (d / "scene.json").string(), (d / "out.png").string());
  for (const char* bad : {"--light-samples 0", "--light-samples -1", "--light-samples 1000000000",
                          "--light-samples abc", "--light-samples 2.5", "--light-radius -1",
                          "--light-radius nan", "--light-radius inf", "--light-radius 1e30"}) {
    INFO(bad);
    std::string err;
    REQUIRE(run_lmm(base + bad, &err) != 0);
    const std::string opt = std::string(bad).substr(0, std::string(bad).find(' '));
    REQUIRE_THAT(err, Contains(opt));
    REQUIRE_FALSE(fs::exists(d / "out.png"));
  }
  std::string err;
  REQUIRE(run_lmm(fmt::format("render {} -o {} --method rt --light-samples 4",
                              (d / "scene.json").string(), (d / "out.png").string()),
                  &err) == 1);
  REQUIRE_THAT(err, Contains("--method area"));
  REQUIRE(run_lmm(base + "--light-samples 4 --light-radius 0.2 -q", &err) == 0);
  REQUIRE(fs::exists(d / "out.png"));
}
