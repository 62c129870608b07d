// Method lmm, exact shortcuts of rule (2) give the image without them, bit
// for bit, with every back end that runs on the CPU: stage lightmesh.fill's
// Embree stream calls for the segment rays of blocks of scattered normals
// (against 16-wide packets), and the one-value rule of the anti-aliasing
// sub-samples' sets (pipeline/one_value.cpp, against full sets). In the
// ThreadSanitizer build too: both run on several threads.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "pipeline/render.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

// A floor, a box, a glass slab (node values other than 0 and 1), a cloud of
// small tilted triangles (foliage: blocks on no plane, mixed visibility) and a
// plate, two lights, seen from above at an angle.
fs::path foliage_scene(const TempDir& d, int size) {
  write_quad_obj(d / "floor.obj", 10.0);
  write_box_obj(d / "box.obj", {-2.5, 0.0, -1.0}, {-1.0, 1.5, 0.5});
  write_box_obj(d / "glass.obj", {1.5, 0.3, -2.5}, {2.5, 1.0, -1.5});
  std::vector<glm::dvec3> v;
  std::vector<glm::u32vec3> f;
  uint32_t s = 12345u;
  auto rnd = [&s] {  // a fixed LCG: the same cloud on every machine
    s = s * 1664525u + 1013904223u;
    return double(s >> 8) / double(1u << 24);
  };
  for (int k = 0; k < 400; ++k) {
    const glm::dvec3 c(1.0 + 2.0 * rnd(), 1.5 + 1.5 * rnd(), 0.5 + 2.0 * rnd());
    const uint32_t i = uint32_t(v.size());
    v.push_back(c);
    v.push_back(c + glm::dvec3(0.25 * rnd() - 0.05, 0.2 * rnd(), 0.25 * rnd()));
    v.push_back(c + glm::dvec3(0.25 * rnd(), 0.2 * rnd() - 0.1, 0.25 * rnd() - 0.05));
    f.push_back({i, i + 1, i + 2});
  }
  // A small plate just above the open floor: a thin occluder between
  // points and their nearest nodes.
  const uint32_t p = uint32_t(v.size());
  for (glm::dvec3 c : {glm::dvec3(-1.5, 0.05, 3.0), glm::dvec3(-1.5, 0.05, 3.5),
                       glm::dvec3(-1.0, 0.05, 3.5), glm::dvec3(-1.0, 0.05, 3.0)})
    v.push_back(c);
  f.push_back({p, p + 1, p + 2}), f.push_back({p, p + 2, p + 3});
  write_obj(d / "leaves.obj", v, f);
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {1.0, 9, 7}},
           {"look_at", {0, 0.5, 0}},
           {"fov_y_deg", 55},
           {"width", size},
           {"height", size}}},
         {"ambient", 0.1},
         {"lights",
          {{{"type", "point"}, {"position", {3, 8, 2}}, {"intensity", 0.7}},
           {{"type", "point"}, {"position", {-4, 6, -3}}, {"intensity", 0.4}}}},
         {"objects",
          {{{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}},
           {{"mesh", "box.obj"}, {"material", {{"kd", {0.7, 0.3, 0.2}}}}},
           {{"mesh", "glass.obj"}, {"material", {{"kd", 0.0}, {"kt", 0.8}, {"ior", 1.5}}}},
           {{"mesh", "leaves.obj"}, {"material", {{"kd", {0.2, 0.5, 0.2}}}}}}},
         {"render", {{"method", "lmm"}, {"lightmesh", {{"h", 0.5}, {"r_over_h", 2.1}}}}}};
  write_text(d / "scene.json", j.dump());
  return d / "scene.json";
}

RenderResult render_with(const fs::path& file, const std::string& module, bool streams, int aa = 1,
                         bool one_value = true) {
  Scene s = load_scene(file);
  s.render.visibility = module;
  s.render.aa = aa;
  s.render.aa_threshold = 0.0;  // every pixel
  RenderOptions opt;
  opt.threads = 2;
  opt.module_search = {LMM_MODULE_DIR};
  opt.fill_streams = streams;
  opt.one_value = one_value;
  return render(s, opt);
}

size_t differing(const Image& a, const Image& b) {
  REQUIRE(a.rgb.size() == b.rgb.size());
  size_t n = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) n += std::memcmp(&a.rgb[i], &b.rgb[i], 4) != 0;
  return n;
}

}  // namespace

TEST_CASE("lmm: the fill stage's stream calls give the image of packets", "[lmm][fill]") {
  TempDir d("fillcut");
  const fs::path f = foliage_scene(d, 96);
  for (const std::string module : {"embree", "reference"}) {
    INFO("module " << module);
    const RenderResult on = render_with(f, module, true);
    const RenderResult off = render_with(f, module, false);
    CHECK(differing(on.image, off.image) == 0);  // bit for bit: tolerance 0

    const Json a = on.stats.extra["lightmesh"]["fill_segment_tests"];
    const Json b = off.stats.extra["lightmesh"]["fill_segment_tests"];
    INFO("with streams " << a.dump() << ", without " << b.dump());
    // The same rays either way; with streams the foliage's and the box
    // edges' blocks go to stream calls, without them none does.
    REQUIRE(a["traced"].get<uint64_t>() == b["traced"].get<uint64_t>());
    REQUIRE(b["traced_in_streams"].get<uint64_t>() == 0);
    REQUIRE(a["traced_in_streams"].get<double>() > 0.05 * a["traced"].get<double>());
  }
}

TEST_CASE("lmm: the one-value rule gives anti-aliasing sub-samples the image of full sets",
          "[lmm][aa]") {
  TempDir d("onevalue");
  fs::path f = foliage_scene(d, 40);
  // A slab over the floor that hides the second light from part of it: sets
  // whose candidates are all dark for one light and all lit for the other.
  write_box_obj(d / "slab.obj", {-4.5, 2.5, -4.5}, {-2.5, 2.7, -2.5});
  Json j = Json::parse(read_text(f));
  j["objects"].push_back({{"mesh", "slab.obj"}, {"material", {{"kd", 0.5}}}});
  write_text(f, j.dump());
  for (const std::string module : {"embree", "reference"}) {
    INFO("module " << module);
    const RenderResult on = render_with(f, module, true, 3, true);
    const RenderResult off = render_with(f, module, true, 3, false);
    CHECK(differing(on.image, off.image) == 0);  // bit for bit: tolerance 0

    const Json a = on.stats.extra["lightmesh"], b = off.stats.extra["lightmesh"];
    INFO("with the rule " << a.dump() << "\nwithout " << b.dump());
    // The same sets counted either way; with the rule a share of them (the
    // open floor's: every candidate lit, or every one dark, for each light)
    // is settled by one probe, without it none is.
    REQUIRE(on.stats.extra["aa"]["samples"].get<double>() > 2000);
    REQUIRE(a["sets"] == b["sets"]);
    REQUIRE(b["one_value_sets"].get<uint64_t>() == 0);
    // Every segment test of the full sets is traced or answered by the rule,
    // and the sub-samples' sets (all but the fill stage's) answer more than
    // five per sub-sample.
    const uint64_t answered = a["segment_tests_answered_by_one_value"].get<uint64_t>();
    CHECK(a["segment_tests"].get<uint64_t>() + answered == b["segment_tests"].get<uint64_t>());
    const double in_aa =
        double(answered) - a["fill_segment_tests"]["answered_by_one_value"].get<double>();
    CHECK(in_aa > 5.0 * on.stats.extra["aa"]["samples"].get<double>());
  }
}

TEST_CASE("lmm: the one-value rule gives the fill stage's sets the image of full sets",
          "[lmm][fill]") {
  TempDir d("onevaluefill");
  const fs::path f = foliage_scene(d, 96);
  for (const std::string module : {"embree", "reference"}) {
    INFO("module " << module);
    const RenderResult on = render_with(f, module, true, 1, true);
    const RenderResult off = render_with(f, module, true, 1, false);
    CHECK(differing(on.image, off.image) == 0);  // bit for bit: tolerance 0

    const Json a = on.stats.extra["lightmesh"], b = off.stats.extra["lightmesh"];
    INFO("with the rule " << a.dump() << "\nwithout " << b.dump());
    // Every segment test the full sets trace is either traced or answered
    // by the rule (the probes are among the traced); the open floor's sets
    // are settled (a share of 0.2 at least), the foliage's are not.
    const Json fa = a["fill_segment_tests"], fb = b["fill_segment_tests"];
    REQUIRE(a["sets"] == b["sets"]);
    REQUIRE(fb["answered_by_one_value"].get<uint64_t>() == 0);
    CHECK(fa["traced"].get<uint64_t>() + fa["answered_by_one_value"].get<uint64_t>() ==
          fb["traced"].get<uint64_t>());
    CHECK(fa["asked"] == fb["asked"]);
    CHECK(fb["asked"] == fb["traced"]);
    CHECK(a["one_value_sets"].get<double>() > 0.2 * a["sets"].get<double>());
    CHECK(a["one_value_sets"].get<double>() < 0.9 * a["sets"].get<double>());
  }
}
