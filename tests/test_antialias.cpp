// Adaptive supersampling (pipeline/antialias.h): closer to an every-pixel
// 16x16 image than one sample per pixel, for rt, lmm and area; only the
// flagged pixels change; the same bits for any thread count; counted in the
// statistics; bad settings refused.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "core/metrics.h"
#include "pipeline/antialias.h"
#include "pipeline/render.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

// A floor, a tilted box and a mirror seen obliquely: silhouettes, a mirror
// edge and shadow edges, all aliased at one sample per pixel.
fs::path edges_scene(const TempDir& d) {
  write_quad_obj(d / "floor.obj", 6.0);
  write_obj(d / "box.obj",
            {{-1.2, 0, -0.3},
             {0.3, 0, -1.4},
             {1.0, 0, 0.6},
             {-0.5, 0, 1.6},
             {-1.2, 1.4, -0.3},
             {0.3, 1.4, -1.4},
             {1.0, 1.4, 0.6},
             {-0.5, 1.4, 1.6}},
            {{0, 2, 1},
             {0, 3, 2},
             {4, 5, 6},
             {4, 6, 7},
             {0, 1, 5},
             {0, 5, 4},
             {1, 2, 6},
             {1, 6, 5},
             {2, 3, 7},
             {2, 7, 6},
             {3, 0, 4},
             {3, 4, 7}});
  write_box_obj(d / "mirror.obj", {-3.0, 0.0, -2.5}, {-2.8, 2.0, 1.0});
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {2.5, 4.0, 6.0}},
           {"look_at", {-0.5, 0.5, 0}},
           {"fov_y_deg", 50},
           {"width", 48},
           {"height", 40}}},
         {"ambient", 0.1},
         {"lights",
          {{{"type", "point"}, {"position", {3, 7, 2}}, {"intensity", 0.9}, {"radius", 0.5}}}},
         {"objects",
          {{{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}},
           {{"mesh", "box.obj"}, {"material", {{"kd", {0.8, 0.3, 0.2}}}}},
           {{"mesh", "mirror.obj"}, {"material", {{"kd", 0.05}, {"ks", 0.8}}}}}},
         {"render", {{"method", "lmm"}, {"lightmesh", {{"h", 0.4}, {"r_over_h", 2.1}}}}}};
  write_text(d / "scene.json", j.dump());
  return d / "scene.json";
}

RenderResult render_aa(const fs::path& f, const std::string& method, int aa, double threshold,
                       int threads = 2) {
  Scene s = load_scene(f);
  s.render.method = method;
  s.render.aa = aa;
  s.render.aa_threshold = threshold;
  s.render.light_samples = 4;
  RenderOptions opt;
  opt.threads = threads;
  opt.module_search = {LMM_MODULE_DIR};
  return render(s, opt);
}

}  // namespace

TEST_CASE("aa: --aa 4 is closer to the 16x16 image than one sample, for every method", "[aa]") {
  TempDir d("aa");
  const fs::path f = edges_scene(d);
  for (const std::string method : {"rt", "lmm", "area"}) {
    INFO("method " << method);
    const RenderResult ref = render_aa(f, method, 16, 0.0);
    const RenderResult one = render_aa(f, method, 1, 0.3);
    const RenderResult aa = render_aa(f, method, 4, 0.3);
    const double p1 = compare_images(ref.image, one.image).psnr;
    const double p4 = compare_images(ref.image, aa.image).psnr;
    INFO("PSNR one sample " << p1 << " dB, --aa 4 " << p4 << " dB");
    REQUIRE(p4 > p1 + 6.0);  // the target gain, on this small scene
    // Statistics: the flagged pixels, 4 corner sub-samples each and 12 more
    // for those refined, counted as primary rays; none without --aa.
    const Json& st = aa.stats.extra["aa"];
    const uint64_t pixels = st["pixels"].get<uint64_t>();
    const uint64_t refined = st["refined"].get<uint64_t>();
    REQUIRE(pixels > 20);
    REQUIRE(pixels < uint64_t(48 * 40 / 2));  // adaptive: not every pixel
    // Both steps happen: some flagged pixels are uniform inside, some not.
    REQUIRE(refined > 0);
    REQUIRE(refined < pixels);
    REQUIRE(st["samples"].get<uint64_t>() == 4 * pixels + 12 * refined);
    REQUIRE(aa.stats.rays.primary == uint64_t(48 * 40) + 4 * pixels + 12 * refined);
    REQUIRE(!one.stats.extra.contains("aa"));
    // Pixels not flagged keep their one-sample value exactly.
    const std::vector<uint32_t> flagged = aa_pixels(one.image, 0.3);
    REQUIRE(flagged.size() == pixels);
    size_t kept = 0, same = 0;
    std::vector<uint8_t> is_flagged(48 * 40, 0);
    for (uint32_t p : flagged) is_flagged[p] = 1;
    for (size_t p = 0; p < is_flagged.size(); ++p) {
      if (is_flagged[p]) continue;
      ++kept;
      same += std::memcmp(&one.image.rgb[p * 3], &aa.image.rgb[p * 3], 3 * sizeof(float)) == 0;
    }
    REQUIRE(same == kept);
  }
}

TEST_CASE("aa: the same bits for 1 and 2 threads", "[aa][determinism]") {
  TempDir d("aadet");
  const fs::path f = edges_scene(d);
  for (const std::string method : {"rt", "lmm"}) {
    INFO("method " << method);
    const Image a = render_aa(f, method, 3, 0.1, 1).image;
    const Image b = render_aa(f, method, 3, 0.1, 2).image;
    REQUIRE(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0);
  }
}

TEST_CASE("aa: the flagged pixels are those a neighbour differs from by more than T", "[aa]") {
  Image img(4, 3);
  img.set(1, 1, glm::vec3(0.5f, 0.0f, 0.0f));  // one bright pixel
  img.set(3, 2, glm::vec3(0.0f, 0.0f, 2.0f));  // clamped to 1 before comparing
  // T = 0.4: (1,1) and its four neighbours; (3,2) and its two.
  const std::vector<uint32_t> p = aa_pixels(img, 0.4);
  REQUIRE(p == std::vector<uint32_t>{1, 4, 5, 6, 7, 9, 10, 11});
  REQUIRE(aa_pixels(img, 0.6).size() == 3);  // only (3,2)'s gap of 1
  REQUIRE(aa_pixels(img, 1.0).empty());
  REQUIRE(aa_pixels(img, 0.0).size() == 12);  // 0: every pixel
}

TEST_CASE("aa: bad render.aa and render.aa_threshold are refused, naming the key", "[aa]") {
  TempDir d("aabad");
  const fs::path f = edges_scene(d);
  for (const auto& [key, value] : std::vector<std::pair<std::string, Json>>{
           {"aa", 0}, {"aa", 17}, {"aa", 2.5}, {"aa_threshold", -0.1}, {"aa_threshold", 1.5}}) {
    Json j = Json::parse(read_text(f));
    j["render"][key] = value;
    write_text(d / "bad.json", j.dump());
    INFO(key << " = " << value.dump());
    try {
      (void)load_scene(d / "bad.json");
      FAIL("accepted");
    } catch (const std::exception& e) {
      const std::string msg = e.what();
      INFO(msg);
      REQUIRE(msg.find("bad.json") != std::string::npos);
      REQUIRE(msg.find("/render/" + key) != std::string::npos);
    }
  }
}

TEST_CASE("aa: a flagged pixel gets all n x n only where its five samples differ by over 2T",
          "[aa]") {
  const double T = 0.3;
  const glm::vec3 centre(0.5f);
  // Corners within 2T of each other and of the centre: the five's mean.
  glm::vec3 c[4] = {glm::vec3(0.5f), glm::vec3(0.8f, 0.5f, 0.5f), glm::vec3(0.21f),
                    glm::vec3(0.5f, 0.5f, 0.75f)};
  // 0.8 - 0.21 = 0.59 <= 0.6: over T, within 2T.
  REQUIRE(!aa_refines(c, centre, T));
  c[2] = glm::vec3(0.19f);  // 0.61 apart: refined
  REQUIRE(aa_refines(c, centre, T));
  // The centre counts as a fifth sample; values are clamped to [0, 1].
  const glm::vec3 same[4] = {glm::vec3(1.5f), glm::vec3(1.0f), glm::vec3(1.2f), glm::vec3(1.0f)};
  REQUIRE(!aa_refines(same, glm::vec3(0.45f), T));  // 0.55 from the clamped corners
  REQUIRE(aa_refines(same, glm::vec3(0.35f), T));   // 0.65
}
