// Image metrics against hand-computed values, and `lmm compare` as a tool.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "core/metrics.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;

namespace {
Image two_by_one(glm::vec3 p0, glm::vec3 p1) {
  Image im(2, 1);
  im.set(0, 0, p0);
  im.set(1, 0, p1);
  return im;
}
}  // namespace

TEST_CASE("metrics: hand-computed rmse, psnr, max_abs and share over 1/255", "[metrics]") {
  Image a = two_by_one({0.5f, 0.5f, 0.5f}, {1.0f, 0.0f, 0.25f});
  Image b = two_by_one({0.5f, 0.5f, 0.5f}, {0.9f, 0.0f, 0.25f + 0.002f});
  ImageErrors e = compare_images(a, b);
  // Differences: 0,0,0, 0.1,0,0.002 -> sum of squares 0.010004 over 6 values.
  REQUIRE(e.rmse == Approx(std::sqrt(0.010004 / 6.0)).epsilon(1e-5));
  REQUIRE(e.psnr == Approx(20.0 * std::log10(1.0 / std::sqrt(0.010004 / 6.0))).epsilon(1e-5));
  REQUIRE(e.max_abs == Approx(0.1).epsilon(1e-5));
  REQUIRE(e.frac_over_1_255 == 0.5);  // one of two pixels
  // 0.002 < 1/255 = 0.0039: a pixel off by that alone does not count.
  Image c = two_by_one({0.5f, 0.5f, 0.5f}, {1.0f, 0.0f, 0.252f});
  REQUIRE(compare_images(a, c).frac_over_1_255 == 0.0);
  ImageErrors same = compare_images(a, a);
  REQUIRE(same.rmse == 0.0);
  REQUIRE(std::isinf(same.psnr));
}

TEST_CASE("metrics: heat map scales the largest error to white", "[metrics]") {
  Image a = two_by_one({0, 0, 0}, {0, 0, 0});
  Image b = two_by_one({0.05f, 0, 0}, {0.1f, 0, 0});
  Image h = error_heatmap(a, b);
  REQUIRE(h.at(1, 0) == glm::vec3(1.0f, 1.0f, 1.0f));
  // Half the largest error: 1.5 of the 3 colour steps -> full red, half green.
  REQUIRE(h.at(0, 0).x == Approx(1.0f));
  REQUIRE(h.at(0, 0).y == Approx(0.5f));
  REQUIRE(h.at(0, 0).z == Approx(0.0f));
  REQUIRE_THROWS_AS(compare_images(a, Image(3, 1)), InputError);
}

TEST_CASE("cli: lmm compare prints JSON and writes the heat map", "[metrics][cli]") {
  TempDir d("cmp");
  write_image(two_by_one({0.5f, 0.5f, 0.5f}, {1.0f, 0.0f, 0.25f}), d / "a.pfm", Encoding::Linear);
  write_image(two_by_one({0.5f, 0.5f, 0.5f}, {0.9f, 0.0f, 0.25f}), d / "b.pfm", Encoding::Linear);
  const std::string out = (d / "out.json").string();
  int rc = std::system(fmt::format("{} compare {} {} --json --heatmap {} > {}", LMM_BINARY,
                                   (d / "a.pfm").string(), (d / "b.pfm").string(),
                                   (d / "heat.png").string(), out)
                           .c_str());
  REQUIRE(rc == 0);
  nlohmann::json j = nlohmann::json::parse(read_text(out));
  REQUIRE(j["rmse"].get<double>() == Approx(std::sqrt(0.01 / 6.0)).epsilon(1e-5));
  REQUIRE(j["max_abs"].get<double>() == Approx(0.1).epsilon(1e-5));
  REQUIRE(j["frac_over_1_255"].get<double>() == 0.5);
  REQUIRE(j["psnr"].get<double>() ==
          Approx(20.0 * std::log10(1.0 / std::sqrt(0.01 / 6.0))).epsilon(1e-5));
  REQUIRE(read_image(d / "heat.png").width == 2);
  std::string err;
  write_image(Image(3, 1), d / "c.pfm", Encoding::Linear);
  REQUIRE(run_lmm(fmt::format("compare {} {}", (d / "a.pfm").string(), (d / "c.pfm").string()),
                  &err) != 0);
  REQUIRE_THAT(err, Contains("differ in size") && Contains("a.pfm"));
  REQUIRE(run_lmm(fmt::format("compare {} {}", (d / "none.png").string(), (d / "c.pfm").string()),
                  &err) != 0);
  REQUIRE_THAT(err, Contains("none.png"));
}
