// Hard cases (tests named hard.*, run them all with ctest -R '^hard\.'): each
// a small scene with an invariant, a number and a tolerance.
#include <catch2/catch.hpp>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/scene.h"
#include "pipeline/camera_rays.h"
#include "pipeline/render.h"
#include "tests/test_hard_util.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

TEST_CASE("hard.grazing: a plane lit at 85 to 89.9 degrees is fully lit, no acne", "[hard]") {
  TempDir d("grazing");
  // A large plane made of many triangles (a 20x20 grid), so that shadow rays
  // start on interior edges too.
  std::vector<glm::dvec3> v;
  std::vector<glm::u32vec3> f;
  const int n = 20;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.push_back({-10.0 + 20.0 * i / n, 0.0, -10.0 + 20.0 * j / n});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      unsigned a = j * (n + 1) + i, b = a + 1, c = a + n + 1, e = c + 1;
      f.push_back({a, c, e});
      f.push_back({a, e, b});
    }
  write_obj(d / "plane.obj", v, f);
  for (double angle : {85.0, 88.0, 89.0, 89.5, 89.9}) {
    // Light far away at `angle` from the normal (elevation 90 - angle).
    const double el = (90.0 - angle) * M_PI / 180.0;
    const glm::dvec3 L(1000.0 * std::cos(el), 1000.0 * std::sin(el), 0.0);
    for (const Backend& b : hard_backends(true)) {
      Json j{{"format", "whitted-scene-1"},
             {"camera",
              {{"eye", {0, 6, 0}},
               {"look_at", {0, 0, 0}},
               {"up", {0, 0, -1}},
               {"fov_y_deg", 80},
               {"width", 48},
               {"height", 48}}},
             {"lights", {{{"type", "point"}, {"position", {L.x, L.y, L.z}}, {"intensity", 1}}}},
             {"objects", {{{"mesh", "plane.obj"}, {"material", {{"kd", 1.0}}}}}},
             {"render", {{"lightmesh", {{"h", 0.25}}}}}};
      Image img = render_with(d, j, b);
      Scene s = load_scene(d / "scene.json");
      const CameraRays cam(s.camera);
      int lit = 0, total = 0;
      for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) {
          glm::dvec3 dir = cam.direction(x, y);
          glm::dvec3 p = s.camera.eye + (-s.camera.eye.y / dir.y) * dir;
          const double expect = glm::normalize(L - p).y;  // kd * I * cos, S = 1
          ++total;
          if (std::fabs(img.at(x, y).x - expect) <= 1e-4 * std::max(expect, 1e-3)) ++lit;
        }
      INFO(b.label() << " at " << angle << " degrees: " << lit << " of " << total << " pixels lit");
      REQUIRE(lit == total);  // lit fraction 1: not one pixel of acne
    }
  }
}
