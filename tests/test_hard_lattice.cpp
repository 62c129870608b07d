// Hard light-mesh lattice cases (ctest -R '^hard\.'): node layers exactly in
// the planes of the floor and of a box's faces against the same lattice
// shifted by a hair, and h far too small or far too large for the scene.
#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "tests/test_hard_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

// A floor, a unit box on it, two lights; the lattice origin is set by the
// caller (lightmesh.origin).
Json lattice_scene(glm::dvec3 origin, double h, int size) {
  return Json{
      {"format", "whitted-scene-1"},
      {"camera",
       {{"eye", {3, 4, 5}},
        {"look_at", {0, 0.5, 0}},
        {"fov_y_deg", 50},
        {"width", size},
        {"height", size}}},
      {"ambient", 0.1},
      {"lights",
       {{{"type", "point"}, {"position", {2.1, 5.3, 1.2}}, {"intensity", 0.7}},
        {{"type", "point"}, {"position", {-3.2, 4.1, 2.3}}, {"intensity", 0.5}}}},
      {"objects",
       {{{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}},
        {{"mesh", "box.obj"}, {"material", {{"kd", {0.8, 0.4, 0.2}}}}}}},
      {"render",
       {{"method", "lmm"}, {"lightmesh", {{"h", h}, {"origin", {origin.x, origin.y, origin.z}}}}}}};
}

struct Diff {
  double max_abs = 0;
  int over = 0;  // pixels off by more than 1e-3
};

Diff diff(const Image& a, const Image& b) {
  Diff d;
  for (size_t i = 0; i < a.rgb.size(); i += 3) {
    double m = 0;
    for (int c = 0; c < 3; ++c) m = std::max(m, double(std::fabs(a.rgb[i + c] - b.rgb[i + c])));
    d.max_abs = std::max(d.max_abs, m);
    if (m > 1e-3) ++d.over;
  }
  return d;
}

}  // namespace

// Rule (2) keeps the nodes strictly in front of a point's tangent plane. A node
// layer lying in the receiver's plane is on neither side; rounding decides
// whether it is kept, so a lattice shifted by 1e-6 h would give another
// image. lightmesh_method.cpp treats nodes within kOnPlane (1e-4 h) of the
// tangent plane as on it and drops them: the exact and the shifted lattices
// give the same sets, and images equal to 1e-3 (node values differ only where
// a shadow boundary passes within the shift of a node).
TEST_CASE("hard.nodes_on_surface: nodes in the surface planes give the hair-shifted image",
          "[hard][lmm]") {
  TempDir d("nodeplane");
  write_quad_obj(d / "floor.obj", 3.0);
  write_box_obj(d / "box.obj", {-0.5, 0.0, -0.5}, {0.5, 1.0, 0.5});
  const double h = 0.25, hair = 1e-6 * h;
  // Origin 0: node layers at multiples of 0.25 hold the floor (y = 0) and
  // every face of the box (x, z = +-0.5, y = 1).
  for (const Backend& b : hard_backends(true)) {
    if (b.method != "lmm") continue;
    const Image exact = render_with(d, lattice_scene({0, 0, 0}, h, 48), b);
    for (double s : {hair, -hair}) {
      const Image shifted = render_with(d, lattice_scene({s, s, s}, h, 48), b);
      const Diff e = diff(exact, shifted);
      INFO(b.label() << ", lattice shifted by " << s << ": max abs " << e.max_abs << ", " << e.over
                     << " pixels off by more than 1e-3");
      REQUIRE(e.max_abs < 1e-3);
    }
  }
}

TEST_CASE("hard.h_tiny: the CLI refuses a grid that would not fit, with its memory",
          "[hard][lmm][errors]") {
  TempDir d("htiny");
  write_quad_obj(d / "floor.obj", 3.0);
  write_box_obj(d / "box.obj", {-0.5, 0.0, -0.5}, {0.5, 1.0, 0.5});
  write_text(d / "scene.json", lattice_scene({0, 0, 0}, 1e-4, 16).dump());
  const std::string out = (d / "out.png").string();
  std::string err;
  const int rc = run_lmm("render -q " + (d / "scene.json").string() + " -o " + out, &err);
  INFO(err);
  REQUIRE(rc != 0);
  REQUIRE(rc < 128);  // an exit, not a signal (no out-of-memory kill)
  REQUIRE_THAT(err, Contains("render.lightmesh.h = 0.0001") && Contains("GiB per light") &&
                        Contains("Use a larger h"));
  REQUIRE_FALSE(fs::exists(out));
  // The --h option goes through the same check.
  write_text(d / "scene.json", lattice_scene({0, 0, 0}, 0.25, 16).dump());
  REQUIRE(run_lmm("render -q " + (d / "scene.json").string() + " --h 1e-5 -o " + out, &err) != 0);
  REQUIRE_THAT(err, Contains("GiB") && Contains("Use a larger h"));
}

// h = 1e4 against a scene 6 units wide: 6 x 6 x 6 nodes, the nearest 1e4
// away, every set spans the scene and beyond, so shadows blur away (the
// method's smoothing radius is r = 2.1e4; measured: the 21 nodes used are all
// lit, no set is empty). The render is still sane: it finishes, every pixel is
// finite and between 0 and the unshadowed maximum, and it never darkens what
// rt lights (lmm >= rt to 1e-4: S is a mean of lit nodes).
TEST_CASE("hard.h_huge: h far larger than the scene gives a sane image", "[hard][lmm]") {
  TempDir d("hhuge");
  write_quad_obj(d / "floor.obj", 3.0);
  write_box_obj(d / "box.obj", {-0.5, 0.0, -0.5}, {0.5, 1.0, 0.5});
  int lmm_backends = 0;
  for (const Backend& b : hard_backends(true)) {
    if (b.method != "lmm") continue;
    ++lmm_backends;
    const Json j = lattice_scene({0, 0, 0}, 1e4, 32);
    const Image img = render_with(d, j, b);
    const Image rt = render_with(d, j, {"rt", ""});
    int bad = 0, darker = 0, lighter = 0;
    for (size_t i = 0; i < img.rgb.size(); ++i) {
      const float v = img.rgb[i];
      // ka kd ambient + kd (0.7 + 0.5): at most 0.08 + 0.96 (kd <= 0.8).
      if (!std::isfinite(v) || v < 0.0f || v > 0.08f + 0.8f * 1.2f + 1e-5f) ++bad;
      if (v < rt.rgb[i] - 1e-4f) ++darker;
      if (v > rt.rgb[i] + 1e-3f) ++lighter;
    }
    INFO(b.label() << ": " << bad << " values out of range, " << darker << " darker than rt, "
                   << lighter << " of " << img.rgb.size() << " lighter (shadows blurred away)");
    REQUIRE(bad == 0);
    REQUIRE(darker == 0);
  }
  // The embree module is always built: a run without it checked nothing.
  REQUIRE(lmm_backends >= 1);
}
