// Hard shadow cases (ctest -R '^hard\.'), each against rt and lmm with every
// usable CPU visibility module (test_hard_util.h): a contact shadow under a
// plate 0.02 above the floor, a light on a wall's face, a light inside a
// closed box, and a wall thinner than the light-mesh step h.
#include <catch2/catch.hpp>
#include <cmath>
#include <glm/geometric.hpp>

#include "pipeline/camera_rays.h"
#include "tests/test_hard_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

// Does the segment p -> q meet the box [lo, hi]? (slab test, in double)
bool segment_hits_box(glm::dvec3 p, glm::dvec3 q, glm::dvec3 lo, glm::dvec3 hi) {
  double t0 = 0.0, t1 = 1.0;
  const glm::dvec3 d = q - p;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(d[a]) < 1e-300) {
      if (p[a] < lo[a] || p[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - p[a]) / d[a], tb = (hi[a] - p[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// The floor point (y = 0) seen through pixel (x, y), in double.
glm::dvec3 floor_point(const Camera& c, const CameraRays& rays, int x, int y) {
  const glm::dvec3 dir(rays.direction(x, y));
  return c.eye + (-c.eye.y / dir.y) * dir;
}

Json scene_json(Json camera, Json lights, Json objects, double h, double ambient = 0.0) {
  return Json{
      {"format", "whitted-scene-1"}, {"camera", camera},
      {"ambient", ambient},          {"lights", lights},
      {"objects", objects},          {"render", {{"method", "lmm"}, {"lightmesh", {{"h", h}}}}}};
}

Json point_light(glm::dvec3 p, double intensity = 1.0) {
  return {{"type", "point"}, {"position", {p.x, p.y, p.z}}, {"intensity", intensity}};
}

}  // namespace

// A plate 0.05 thick hovering 0.02 above the floor, lit at 45 degrees from
// -x: the floor is in shadow from the plate's +x edge (x_hi) to x_hi + 0.07
// (the projection of its top edge), right from the contact on. A shadow ray
// offset larger than the gap would light the strip (x_hi, x_hi + 0.02].
TEST_CASE("hard.contact: the shadow of a plate 0.02 above the floor stays attached",
          "[hard][shadow]") {
  TempDir d("contact");
  const double xh = 0.15;
  const glm::dvec3 lo(-0.15, 0.02, -0.15), hi(xh, 0.07, 0.15);
  write_quad_obj(d / "floor.obj", 1.0);
  write_box_obj(d / "plate.obj", lo, hi);
  const glm::dvec3 L(xh - 1000.0, 1000.0, 0.0);
  // Looking straight down at the strip x in [xh - 0.02, xh + 0.18], 64 x 16.
  const Json cam{{"eye", {xh + 0.08, 1.0, 0.0}},
                 {"look_at", {xh + 0.08, 0.0, 0.0}},
                 {"up", {0, 0, -1}},
                 {"fov_y_deg", 2.0 * std::atan(0.025) * 180 / M_PI},
                 {"width", 64},
                 {"height", 16}};
  // h = 0.01: r = 0.021 resolves a 0.07 wide shadow.
  const Json j = scene_json(cam, {point_light(L)},
                            {{{"mesh", "floor.obj"}, {"material", {{"kd", 1.0}}}},
                             {{"mesh", "plate.obj"}, {"material", {{"kd", 1.0}}}}},
                            0.01);
  write_text(d / "scene.json", j.dump());
  const Scene s = load_scene(d / "scene.json");
  const CameraRays rays(s.camera);
  for (const Backend& b : hard_backends(true)) {
    const Image img = render_with(d, j, b);
    double measured = 0, expected = 0, attached = 0;
    int attached_n = 0;
    for (int y = 0; y < 16; ++y)
      for (int x = 1; x < 64; ++x) {
        const glm::dvec3 p = floor_point(s.camera, rays, x, y);
        if (p.x <= xh) continue;  // the camera sees the plate's top there
        const double dx = p.x - floor_point(s.camera, rays, x - 1, y).x;
        const double cosine = glm::normalize(L - p).y;
        const double dark = 1.0 - img.at(x, y).x / cosine;  // 1 - S
        measured += dark * dx / 16;
        expected += (segment_hits_box(p, L, lo, hi) ? 1.0 : 0.0) * dx / 16;
        if (p.x <= xh + 0.01) attached += dark, ++attached_n;
      }
    attached /= attached_n;
    INFO(b.label() << ": shadow length " << measured << " (exact " << expected
                   << "), darkness within 0.01 of the plate " << attached);
    REQUIRE(expected == Approx(0.07).margin(0.004));  // the scene is what it claims
    if (b.method == "rt") {
      REQUIRE(measured == Approx(expected).margin(0.004));  // about one pixel
      REQUIRE(attached > 0.99);
    } else {
      // lmm blurs the far edge over about r = 0.021 (symmetric: the length
      // holds); at the contact every node near the floor is under the plate.
      REQUIRE(measured == Approx(expected).margin(0.008));
      REQUIRE(attached > 0.9);
    }
  }
}

// A light exactly on a wall's face (x = 0, the wall is x in [-0.2, 0]): the
// floor in front is lit as with no wall (S = 1, the surface through the light
// is no occluder), the floor behind the wall is exactly ambient, and no pixel
// is NaN or infinite.
TEST_CASE("hard.light_on_surface: a light on a wall's face lights one side only",
          "[hard][shadow]") {
  TempDir d("lightonwall");
  const glm::dvec3 lo(-0.2, 0.0, -2.0), hi(0.0, 2.0, 2.0), L(0.0, 1.0, 0.3);
  write_quad_obj(d / "floor.obj", 3.0);
  write_box_obj(d / "wall.obj", lo, hi);
  const Json cam{{"eye", {0.4, 9, 0.5}}, {"look_at", {0, 0, 0}}, {"up", {0, 0, -1}},
                 {"fov_y_deg", 40},      {"width", 48},          {"height", 48}};
  const double ambient = 0.1, kd = 0.8;
  const Json j = scene_json(cam, {point_light(L)},
                            {{{"mesh", "floor.obj"}, {"material", {{"kd", kd}}}},
                             {{"mesh", "wall.obj"}, {"material", {{"kd", kd}}}}},
                            0.1, ambient);
  write_text(d / "scene.json", j.dump());
  const Scene s = load_scene(d / "scene.json");
  const CameraRays rays(s.camera);
  const float amb = 1.0f * float(kd) * float(ambient);  // ka * kd * ambient, as the shader does
  for (const Backend& b : hard_backends(true)) {
    const Image img = render_with(d, j, b);
    int behind = 0, front = 0, bad_behind = 0, bad_front = 0, not_finite = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        const glm::vec3 c = img.at(x, y);
        if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z)) ++not_finite;
        const glm::dvec3 p = floor_point(s.camera, rays, x, y);
        // Floor (|x|, |z| < 3) not hidden by the wall, away from its ends (|z| = 2).
        if (segment_hits_box(s.camera.eye, p, lo, hi) || std::fabs(p.z) > 1.9 ||
            std::fabs(p.x) > 2.9)
          continue;
        if (p.x < lo.x - 1e-9) {
          ++behind;
          if (c.x != amb) ++bad_behind;  // exactly ambient: nothing beyond it
        } else if (p.x > 0.25) {         // beyond r = 0.21 of the wall (lmm's reach)
          ++front;
          const double expect = amb + kd * glm::normalize(L - p).y;
          if (std::fabs(c.x - expect) > 1e-4) ++bad_front;
        }
      }
    INFO(b.label() << ": behind " << bad_behind << " of " << behind << " not ambient; front "
                   << bad_front << " of " << front << " off formula (1); " << not_finite
                   << " not finite");
    REQUIRE(behind > 100);
    REQUIRE(front > 100);
    REQUIRE(not_finite == 0);
    REQUIRE(bad_behind == 0);
    REQUIRE(bad_front == 0);
  }
}

// A light inside a closed box hovering over the floor, a second box outside:
// every pixel is exactly ka * kd * ambient (or the background): nothing
// outside the box gets any light, not even through edges or corners.
TEST_CASE("hard.light_in_box: nothing outside a closed box around the light is lit",
          "[hard][shadow]") {
  TempDir d("lightinbox");
  write_quad_obj(d / "floor.obj", 4.0);
  write_box_obj(d / "box.obj", {-0.5, 0.5, -0.5}, {0.5, 1.5, 0.5});
  write_box_obj(d / "other.obj", {1.0, 0.0, 1.0}, {1.5, 0.5, 1.5});
  const Json cam{{"eye", {3, 4, 5}},
                 {"look_at", {0, 0.5, 0}},
                 {"fov_y_deg", 50},
                 {"width", 48},
                 {"height", 48}};
  const double ambient = 0.1, kd = 0.8;
  Json lights = {point_light({0.1, 1.0, -0.2}, 5.0), point_light({0.49, 1.49, 0.49}, 5.0)};
  const Json j = scene_json(cam, lights,
                            {{{"mesh", "floor.obj"}, {"material", {{"kd", kd}}}},
                             {{"mesh", "box.obj"}, {"material", {{"kd", kd}}}},
                             {{"mesh", "other.obj"}, {"material", {{"kd", kd}}}}},
                            0.2, ambient);
  const float amb = 1.0f * float(kd) * float(ambient);
  for (const Backend& b : hard_backends(true)) {
    const Image img = render_with(d, j, b);
    int seen = 0, lit = 0;
    double worst = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        const glm::vec3 c = img.at(x, y);
        if (c == glm::vec3(0.0f)) continue;  // background
        ++seen;
        if (c != glm::vec3(amb)) ++lit, worst = std::max(worst, double(c.x - amb));
      }
    INFO(b.label() << ": " << lit << " of " << seen << " pixels above ambient, worst by " << worst);
    REQUIRE(seen > 1000);
    REQUIRE(lit == 0);
  }
}

// A wall 0.02 thick casting a long shadow. rt: the floor behind it gets
// exactly nothing. lmm: a floor point's set only holds nodes it sees, so a
// node on the lit side never leaks through: the leak (largest S behind the
// wall) must be 0 both for h = 0.25 (much coarser than the wall) and for
// h = 0.01 (finer than it).
TEST_CASE("hard.thin_wall: the leak through a wall thinner than h", "[hard][shadow]") {
  TempDir d("thinwall");
  const double t = 0.02;
  const glm::dvec3 lo(0.0, 0.0, -1.5), hi(t, 1.5, 1.5), L(-2.0, 2.5, 0.3);
  write_quad_obj(d / "floor.obj", 2.0);
  write_box_obj(d / "wall.obj", lo, hi);
  const Json cam{{"eye", {0.8, 5, 0.0}}, {"look_at", {0.8, 0, 0}},
                 {"up", {0, 0, -1}},     {"fov_y_deg", 30},
                 {"width", 48},          {"height", 48}};
  for (double h : {0.25, 0.01}) {
    const Json j = scene_json(cam, {point_light(L)},
                              {{{"mesh", "floor.obj"}, {"material", {{"kd", 1.0}}}},
                               {{"mesh", "wall.obj"}, {"material", {{"kd", 1.0}}}}},
                              h);
    write_text(d / "scene.json", j.dump());
    const Scene s = load_scene(d / "scene.json");
    const CameraRays rays(s.camera);
    for (const Backend& b : hard_backends(true)) {
      if (b.method == "rt" && h != 0.25) continue;  // h does not matter to rt
      const Image img = render_with(d, j, b);
      double leak = 0, sum = 0;
      int n = 0;
      for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) {
          const glm::dvec3 p = floor_point(s.camera, rays, x, y);
          // Behind the wall, > 0.7 from the shadow's true edges (x ~ 3, |z| >= 1.5).
          if (p.x <= t + 1e-9 || p.x > 1.5 || std::fabs(p.z) > 0.8) continue;
          if (segment_hits_box(s.camera.eye, p, lo, hi)) continue;
          REQUIRE(segment_hits_box(p, L, lo, hi));
          const double S = img.at(x, y).x / glm::normalize(L - p).y;
          leak = std::max(leak, S), sum += S, ++n;
        }
      INFO(b.label() << " h = " << h << ": leak max " << leak << ", mean " << sum / n << " over "
                     << n << " floor pixels behind the wall");
      REQUIRE(n > 200);
      REQUIRE(leak <= 1e-6);
    }
  }
}
