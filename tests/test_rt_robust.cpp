// The same scene far from the origin (translated by 1e5) and tiny (scaled by
// 1e-3) renders the same image: the ray offsets scale with the geometry. And
// the image is bit-identical for any thread count and tile order; the
// offsets' next_up / next_down are std::nextafter's bits.
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <limits>

#include "core/ray_offset.h"
#include "core/scene.h"
#include "pipeline/camera_rays.h"
#include "pipeline/render.h"
#include "tests/test_hard_util.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

// A floor, an occluder close above it (contact shadow), a mirror and a glass
// box, two lights. Everything is mapped by p -> p * s + t.
Json robust_scene(double s, glm::dvec3 t, int size) {
  auto P = [&](glm::dvec3 p) {
    glm::dvec3 q = p * s + t;
    return Json{q.x, q.y, q.z};
  };
  Json xf = Json::array({{{"scale", s}}, {{"translate", {t.x, t.y, t.z}}}});
  auto obj = [&](const char* mesh, Json mat) {
    return Json{{"mesh", mesh}, {"material", mat}, {"transform", xf}};
  };
  return Json{{"format", "whitted-scene-1"},
              {"camera",
               {{"eye", P({3, 4, 6})},
                {"look_at", P({0, 0.5, 0})},
                {"fov_y_deg", 50},
                {"width", size},
                {"height", size}}},
              {"ambient", 0.1},
              {"lights",
               {{{"type", "point"}, {"position", P({2, 6, 1})}, {"intensity", 0.7}},
                {{"type", "point"}, {"position", P({-3, 5, 2})}, {"intensity", 0.5}}}},
              {"objects",
               {obj("floor.obj", {{"kd", 0.8}}), obj("block.obj", {{"kd", {0.8, 0.3, 0.2}}}),
                obj("plate.obj", {{"kd", 0.6}}), obj("mirror.obj", {{"kd", 0.05}, {"ks", 0.9}}),
                obj("glass.obj", {{"kd", 0.0}, {"kt", 0.85}, {"ior", 1.5}})}},
              {"render", {{"method", "rt"}, {"lightmesh", {{"h", 0.25 * s}}}}}};
}

void write_meshes(const TempDir& d) {
  write_quad_obj(d / "floor.obj", 10.0);
  write_box_obj(d / "block.obj", {-0.5, 0.0, -0.5}, {0.5, 1.0, 0.5});
  // A thin plate hovering 0.02 above the floor: its shadow must stay attached.
  write_box_obj(d / "plate.obj", {1.0, 0.02, -1.5}, {2.0, 0.07, -0.5});
  write_box_obj(d / "mirror.obj", {-2.5, 0.1, -2.0}, {-2.4, 2.0, 0.5});
  write_box_obj(d / "glass.obj", {0.8, 0.1, 0.8}, {1.6, 0.8, 1.6});
}

Image render_scene(const TempDir& d, const Json& j, int threads, bool reverse = false) {
  return render_with(d, j, Backend{"rt", ""}, threads, reverse);
}

struct Diff {
  double mean_abs = 0;
  double frac_over = 0;  // share of pixels off by more than 2/255
};

Diff compare(const Image& a, const Image& b) {
  Diff d;
  size_t over = 0, n = size_t(a.width) * a.height;
  for (size_t i = 0; i < n; ++i) {
    double m = 0;
    for (int c = 0; c < 3; ++c) {
      double e = std::fabs(double(a.rgb[3 * i + c]) - b.rgb[3 * i + c]);
      d.mean_abs += e / (3.0 * n);
      m = std::max(m, e);
    }
    if (m > 2.0 / 255) ++over;
  }
  d.frac_over = double(over) / n;
  return d;
}

}  // namespace

TEST_CASE("hard.far: scene translated by 1e5 renders the original image", "[rt][robust][hard]") {
  TempDir d("far");
  write_meshes(d);
  for (const Backend& b : hard_backends(false)) {
    Image ref = render_with(d, robust_scene(1.0, {0, 0, 0}, 96), b);
    Image far = render_with(d, robust_scene(1.0, {1e5, -1e5, 1e5}, 96), b);
    Diff e = compare(ref, far);
    INFO(b.label() << ": mean abs " << e.mean_abs << ", share over 2/255 " << e.frac_over);
    // Float spacing at 1e5 is 0.0078: vertices move by that much, so edge
    // Float spacing at 1e5 is 0.0078: every vertex moves by up to half of that,
    // so pixels on edges flip (measured: 0.8% of pixels, mean 0.0019). Acne or
    // lost shadows change far more pixels; acne shared by both images is
    // caught by the next test.
    // lmm: node positions and segment ends are floats too, so at 1e5 each
    // node moves by up to 0.004 (1.6 % of h) and the wide penumbrae shift a
    // little (measured: lmm/embree 2.9 % of pixels, mean 0.0016).
    REQUIRE(e.frac_over < (b.method == "rt" ? 0.025 : 0.04));
    REQUIRE(e.mean_abs < 0.005);
  }
}

// Comparing with the original alone cannot see acne that both images share:
// check lit floor pixels of the far scene against formula (1) as well.
TEST_CASE("hard.far_lit: floor 1e5 from the origin is lit as formula (1) says",
          "[rt][robust][hard]") {
  TempDir d("faracne");
  write_meshes(d);
  const glm::dvec3 t(1e5, -1e5, 1e5);
  const int size = 96;
  for (const Backend& b : hard_backends(false)) {
    Image far = render_with(d, robust_scene(1.0, t, size), b);
    Scene s = load_scene(d / "scene.json");
    CameraRays rays(s.camera);
    int checked = 0;
    for (auto [x, y] : {std::pair{2, 93}, {10, 90}, {90, 93}, {5, 80}}) {
      // The floor point in scene coordinates relative to t, in double.
      glm::dvec3 dir = rays.direction(x, y), eye = glm::dvec3(s.camera.eye) - t;
      glm::dvec3 p = eye + (-eye.y / dir.y) * dir;
      double expect = 0.8 * 0.1;
      for (auto [L, I] : {std::pair{glm::dvec3(2, 6, 1), 0.7}, {glm::dvec3(-3, 5, 2), 0.5}})
        expect += 0.8 * I * glm::normalize(L - p).y;
      INFO(b.label() << ": pixel " << x << "," << y << " at " << p.x << "," << p.z);
      REQUIRE(far.at(x, y).x == Approx(expect).margin(2e-3));
      ++checked;
    }
    REQUIRE(checked == 4);
  }
}

TEST_CASE("hard.tiny: scene scaled by 1e-3 renders the original image", "[rt][robust][hard]") {
  TempDir d("tiny");
  write_meshes(d);
  for (const Backend& b : hard_backends(false)) {
    Image ref = render_with(d, robust_scene(1.0, {0, 0, 0}, 96), b);
    Image tiny = render_with(d, robust_scene(1e-3, {0, 0, 0}, 96), b);
    Diff e = compare(ref, tiny);
    INFO(b.label() << ": mean abs " << e.mean_abs << ", share over 2/255 " << e.frac_over);
    REQUIRE(e.frac_over < 0.002);
    REQUIRE(e.mean_abs < 2e-4);
  }
}

TEST_CASE("rt: same image bit for bit for 1 and 2 threads and any tile order",
          "[rt][determinism]") {
  TempDir d("det");
  write_meshes(d);
  Json j = robust_scene(1.0, {0, 0, 0}, 83);  // not a multiple of the tile or packet size
  Image a = render_scene(d, j, 1);
  Image b = render_scene(d, j, 2);
  Image c = render_scene(d, j, 2, true);
  REQUIRE(a.rgb.size() == b.rgb.size());
  REQUIRE(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0);
  REQUIRE(std::memcmp(a.rgb.data(), c.rgb.data(), a.rgb.size() * sizeof(float)) == 0);
}

TEST_CASE("rt: next_up / next_down are std::nextafter towards +-infinity, bit for bit",
          "[rt][robust]") {
  std::vector<float> xs = {0.0f,
                           -0.0f,
                           std::numeric_limits<float>::denorm_min(),
                           -std::numeric_limits<float>::denorm_min(),
                           std::numeric_limits<float>::min(),
                           -std::numeric_limits<float>::min(),
                           std::numeric_limits<float>::max(),
                           -std::numeric_limits<float>::max(),
                           std::numeric_limits<float>::infinity(),
                           -std::numeric_limits<float>::infinity(),
                           1.0f,
                           -1.0f,
                           1e5f,
                           -3.25e-3f};
  uint32_t state = 12345u;
  for (int i = 0; i < 100000; ++i) {  // bit patterns over the whole range
    state = state * 1664525u + 1013904223u;
    const float f = std::bit_cast<float>(state);
    if (f == f) xs.push_back(f);
  }
  int compared = 0;
  for (float x : xs) {
    INFO("x = " << x);
    REQUIRE(std::bit_cast<uint32_t>(next_up(x)) ==
            std::bit_cast<uint32_t>(std::nextafter(x, INFINITY)));
    REQUIRE(std::bit_cast<uint32_t>(next_down(x)) ==
            std::bit_cast<uint32_t>(std::nextafter(x, -INFINITY)));
    ++compared;
  }
  REQUIRE(compared > 99000);
  REQUIRE(std::isnan(next_up(std::numeric_limits<float>::quiet_NaN())));
}
