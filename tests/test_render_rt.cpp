// Method rt against analytic answers: the local term on a plane, a mirror, a
// glass slab (Snell's law and kt), and a shadow present and absent.
#include <catch2/catch.hpp>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/scene.h"
#include "pipeline/camera_rays.h"
#include "pipeline/render.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

Json base_scene(Json camera) {
  return Json{{"format", "whitted-scene-1"},
              {"camera", camera},
              {"objects", Json::array()},
              {"lights", Json::array()},
              {"render", {{"method", "rt"}}}};
}

Image render_json(const TempDir& dir, const Json& j, int threads = 2) {
  write_text(dir / "scene.json", j.dump(2));
  Scene s = load_scene(dir / "scene.json");
  RenderOptions opt;
  opt.threads = threads;
  return render(s, opt).image;
}

// The hit of pixel (i, j)'s primary ray with the plane y = 0.
glm::dvec3 hit_on_ground(const Camera& cam, int i, int j) {
  CameraRays rays(cam);
  glm::dvec3 d = rays.direction(i, j);
  double t = -cam.eye.y / d.y;
  return cam.eye + t * d;
}

}  // namespace

TEST_CASE("rt: diffuse plane equals ka*kd*A + kd*I*cos(theta)", "[rt]") {
  TempDir dir("plane");
  write_quad_obj(dir / "quad.obj", 50.0);
  Json j = base_scene({{"eye", {1, 6, 4}},
                       {"look_at", {0, 0, 0}},
                       {"fov_y_deg", 50},
                       {"width", 41},
                       {"height", 31}});
  j["ambient"] = {0.1, 0.2, 0.3};
  j["materials"] = {{"m", {{"kd", {0.7, 0.5, 0.3}}, {"ka", 0.5}}}};
  j["objects"].push_back({{"mesh", "quad.obj"}, {"material", "m"}});
  j["lights"].push_back(
      {{"type", "point"}, {"position", {2, 5, -1}}, {"intensity", {0.9, 0.8, 0.7}}});
  Image img = render_json(dir, j);
  Scene s = load_scene(dir / "scene.json");
  const glm::dvec3 kd(0.7, 0.5, 0.3), A(0.1, 0.2, 0.3), I(0.9, 0.8, 0.7), L(2, 5, -1);
  int checked = 0;
  for (auto [x, y] : {std::pair{0, 0}, {40, 0}, {20, 15}, {7, 29}, {33, 22}, {40, 30}}) {
    glm::dvec3 p = hit_on_ground(s.camera, x, y);
    double cosine = glm::normalize(L - p).y;
    glm::dvec3 expect = 0.5 * kd * A + kd * I * cosine;
    glm::vec3 got = img.at(x, y);
    for (int c = 0; c < 3; ++c) REQUIRE(got[c] == Approx(expect[c]).margin(1e-5));
    ++checked;
  }
  REQUIRE(checked == 6);
}

TEST_CASE("rt: mirror reflects the lit ceiling with factor ks", "[rt]") {
  TempDir dir("mirror");
  write_quad_obj(dir / "floor.obj", 20.0, 0.0);
  write_quad_obj(dir / "ceiling.obj", 20.0, 10.0);
  Json j = base_scene({{"eye", {0, 5, 0}},
                       {"look_at", {0, 0, 0}},
                       {"up", {0, 0, -1}},
                       {"fov_y_deg", 30},
                       {"width", 21},
                       {"height", 21}});
  j["background"] = {0.0, 0.0, 1.0};
  j["objects"].push_back(
      {{"mesh", "floor.obj"}, {"material", {{"kd", 0}, {"ks", {0.5, 0.25, 0.125}}}}});
  j["objects"].push_back({{"mesh", "ceiling.obj"}, {"material", {{"kd", 1.0}}}});
  j["lights"].push_back({{"type", "point"}, {"position", {0, 9, 0}}, {"intensity", 0.8}});
  Image img = render_json(dir, j);
  // Centre pixel: straight down to the mirror, straight up to the ceiling at
  // (0,10,0), lit head-on by the light 1 unit below it.
  glm::vec3 c = img.at(10, 10);
  REQUIRE(c.x == Approx(0.5 * 0.8).margin(1e-5));
  REQUIRE(c.y == Approx(0.25 * 0.8).margin(1e-5));
  REQUIRE(c.z == Approx(0.125 * 0.8).margin(1e-5));
}

TEST_CASE("rt: glass slab refracts by Snell's law and attenuates by kt", "[rt]") {
  TempDir dir("slab");
  write_quad_obj(dir / "floor.obj", 30.0, 0.0);
  write_box_obj(dir / "slab.obj", {-8, 0.5, -8}, {8, 1.0, 8});
  const double kt = 0.9, ior = 1.5;
  Json j = base_scene({{"eye", {0, 4, 4}},
                       {"look_at", {0, 0, 0}},
                       {"fov_y_deg", 40},
                       {"width", 21},
                       {"height", 21}});
  j["objects"].push_back({{"mesh", "floor.obj"}, {"material", {{"kd", 0.6}}}});
  j["objects"].push_back(
      {{"mesh", "slab.obj"}, {"material", {{"kd", 0}, {"kt", kt}, {"ior", ior}}}});
  j["lights"].push_back({{"type", "point"}, {"position", {1, 6, -2}}, {"intensity", 1.0}});
  Image img = render_json(dir, j);
  Scene s = load_scene(dir / "scene.json");
  CameraRays rays(s.camera);

  auto refract = [](glm::dvec3 d, glm::dvec3 n, double eta) {  // n faces against d
    double ci = -glm::dot(d, n);
    double k = 1 - eta * eta * (1 - ci * ci);
    return glm::normalize(eta * d + (eta * ci - std::sqrt(k)) * n);
  };
  for (auto [x, y] : {std::pair{10, 10}, {3, 12}, {17, 6}}) {
    glm::dvec3 d = rays.direction(x, y), o = s.camera.eye;
    glm::dvec3 p1 = o + ((1.0 - o.y) / d.y) * d;  // top face
    glm::dvec3 d1 = refract(d, {0, 1, 0}, 1.0 / ior);
    glm::dvec3 p2 = p1 + ((0.5 - p1.y) / d1.y) * d1;  // bottom face, leaving
    glm::dvec3 d2 = refract(d1, {0, 1, 0}, ior);
    REQUIRE(glm::length(d2 - d) < 1e-7);              // a slab only displaces the ray (d is float)
    glm::dvec3 p3 = p2 + ((0.0 - p2.y) / d2.y) * d2;  // floor
    double cosine = glm::normalize(glm::dvec3(1, 6, -2) - p3).y;
    double S = kt * kt;  // the floor's shadow ray crosses the slab twice
    double expect = kt * kt * 0.6 * cosine * S;
    INFO("pixel " << x << "," << y);
    REQUIRE(img.at(x, y).x == Approx(expect).margin(2e-5));
  }
}

TEST_CASE("rt: a box casts a shadow under the light and none elsewhere", "[rt]") {
  TempDir dir("shadow");
  write_quad_obj(dir / "floor.obj", 30.0, 0.0);
  write_box_obj(dir / "box.obj", {-1, 2, -1}, {1, 2.5, 1});
  Json j = base_scene({{"eye", {0, 12, 0}},
                       {"look_at", {0, 0, 0}},
                       {"up", {0, 0, -1}},
                       {"fov_y_deg", 60},
                       {"width", 64},
                       {"height", 64}});
  j["ambient"] = 0.2;
  j["objects"].push_back({{"mesh", "floor.obj"}, {"material", {{"kd", 0.5}}}});
  j["objects"].push_back({{"mesh", "box.obj"}, {"material", {{"kd", 0.5}}}});
  j["lights"].push_back({{"type", "point"}, {"position", {6, 8, 0}}, {"intensity", 1.0}});
  Image img = render_json(dir, j);
  Scene s = load_scene(dir / "scene.json");
  // Project the box's centre from the light onto the floor: the umbra's centre.
  glm::dvec3 L(6, 8, 0), c(0, 2.25, 0);
  glm::dvec3 g = L + (L.y / (L.y - c.y)) * (c - L);
  CameraRays rays(s.camera);
  int sx = -1, sy = -1;
  double best = 1e9;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      double dd = glm::length(hit_on_ground(s.camera, x, y) - g);
      if (dd < best) best = dd, sx = x, sy = y;
    }
  REQUIRE(best < 0.3);
  REQUIRE(img.at(sx, sy).x == Approx(0.5 * 0.2).margin(1e-6));  // ambient only
  // A floor pixel on the far side from the light is lit.
  glm::dvec3 p = hit_on_ground(s.camera, 3, 32);
  REQUIRE(p.x < -5.0);
  double lit = 0.5 * 0.2 + 0.5 * glm::normalize(L - p).y;
  REQUIRE(img.at(3, 32).x == Approx(lit).margin(1e-5));
}

TEST_CASE("rt: total internal reflection follows the mirror direction", "[rt]") {
  TempDir dir("tir");
  // The camera sits inside a wide glass slab (kt 1, kd 0, ior 1.5). Its centre
  // ray meets the top face at 87 degrees, beyond the critical angle (41.8):
  // total internal reflection keeps it bouncing inside until max_depth, where
  // the kt term turns black. Refracted out instead, it would see the
  // background (1.0).
  write_box_obj(dir / "slab.obj", {-1000, 0, -1000}, {1000, 2, 1000});
  Json j = base_scene({{"eye", {0, 1, 0}},
                       {"look_at", {20, 2.048, 0}},
                       {"fov_y_deg", 1},
                       {"width", 3},
                       {"height", 3}});
  j["background"] = 1.0;
  j["max_depth"] = 6;
  j["objects"].push_back(
      {{"mesh", "slab.obj"}, {"material", {{"kd", 0}, {"kt", 1.0}, {"ior", 1.5}}}});
  j["lights"].push_back({{"type", "point"}, {"position", {0, 50, 0}}, {"intensity", 1}});
  REQUIRE(render_json(dir, j).at(1, 1).x == Approx(0.0).margin(1e-6));
  // Looking up at 30 degrees from vertical (inside the critical angle) the ray
  // leaves through the top face and sees the sky: kt * background = 1.
  j["camera"]["look_at"] = {0.5, 1 + 0.8660254, 0};
  j["camera"]["up"] = {1, 0, 0};
  REQUIRE(render_json(dir, j).at(1, 1).x == Approx(1.0).margin(1e-6));
}
