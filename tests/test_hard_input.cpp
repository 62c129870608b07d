// Hostile input, round two (issue 18): values the validator used to accept
// and that then crashed Embree, overflowed the stack, grew without bound or
// gave a silent wrong answer. Each now gets a finite result or one line that
// names the key and says what to do, with exit 1 and no output file.
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>

#include "core/error.h"
#include "core/scene.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

// `lmm render` of scene `j` (written beside quad.obj in `d`) with `args`:
// the exit code, stderr in `err`; the output must not exist after a failure.
int render_cli(const TempDir& d, const Json& j, const std::string& args, std::string* err) {
  write_quad_obj(d / "quad.obj", 2.0);
  write_text(d / "scene.json", j.dump());
  const fs::path out = d / "out.pfm";
  const int rc = run_lmm(
      fmt::format("render {} -o {} --quiet {}", (d / "scene.json").string(), out.string(), args),
      err);
  if (rc != 0) CHECK_FALSE(fs::exists(out));
  return rc;
}

std::string load_error(const TempDir& d, const Json& j) {
  write_quad_obj(d / "quad.obj", 2.0);
  write_text(d / "scene.json", j.dump());
  try {
    load_scene(d / "scene.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("hard.input: coordinates beyond what the float kernels trace are refused",
          "[hard][input][errors]") {
  TempDir d("far");
  std::string err;
  Json j = minimal_scene();
  j["lights"][0]["position"] = {3.5e38, 10, 5};
  for (const char* method : {"rt", "lmm --h 0.5"}) {
    INFO(method);
    CHECK(render_cli(d, j, fmt::format("--method {}", method), &err) == 1);
    CHECK_THAT(err, Contains("/lights/0/position/0: 3.5e+38 is beyond the largest coordinate "
                             "lmm traces (|x| <= 1e+12)"));
  }
  j = minimal_scene();
  j["camera"]["eye"] = {1e19, 5e18, 9e18};
  CHECK(render_cli(d, j, "--method rt", &err) == 1);
  CHECK_THAT(err, Contains("/camera/eye/0: 1e+19 is beyond the largest coordinate"));
  j = minimal_scene();
  j["camera"]["eye"] = {1e308, 0, 0};
  CHECK_THAT(load_error(d, j), Contains("/camera/eye/0: 1e+308 is beyond") &&
                                   !Contains("same point"));
  j = minimal_scene();
  j["camera"]["look_at"] = {0, -2e12, 0};
  CHECK_THAT(load_error(d, j), Contains("/camera/look_at/1: -2e+12 is beyond"));
  j = minimal_scene();
  j["objects"][0]["transform"] = {{{"translate", {0, 0, 5e12}}}};
  CHECK_THAT(load_error(d, j), Contains("/objects/0/transform: vertex 0 of") &&
                                   Contains("is at z = 5e+12, beyond") &&
                                   Contains("use a smaller scale or translation"));
  // At the bound itself the scene renders (a finite image, exit 0).
  j = minimal_scene();
  j["lights"][0]["position"] = {0, 1e12, 0};
  CHECK(render_cli(d, j, "--method rt", &err) == 0);
}

TEST_CASE("hard.input: an index of refraction that float cannot square is refused",
          "[hard][input][errors]") {
  TempDir d("ior");
  std::string err;
  Json j = minimal_scene();
  j["objects"][0]["material"] = {{"kt", 0.9}, {"ior", 1e20}};
  CHECK(render_cli(d, j, "--method rt", &err) == 1);
  CHECK_THAT(err, Contains("/objects/0/material/ior: must be in [0.0001, 10000], got 1e+20"));
  j["objects"][0]["material"]["ior"] = 1e-20;
  CHECK_THAT(load_error(d, j), Contains("/objects/0/material/ior: must be in [0.0001, 10000]"));
  j["objects"][0]["material"]["ior"] = 1e4;
  CHECK(render_cli(d, j, "--method rt", &err) == 0);
}

TEST_CASE("hard.input: deeply nested JSON is refused, not a stack overflow",
          "[hard][input][errors]") {
  TempDir d("deep");
  std::string err;
  for (int depth : {65, 30000, 100000}) {
    INFO(depth);
    write_text(d / "scene.json", std::string(size_t(depth), '['));
    CHECK(run_lmm(fmt::format("render {} -o {}", (d / "scene.json").string(),
                              (d / "o.png").string()),
                  &err) == 1);
    CHECK_THAT(err, Contains("scene.json:1:65: malformed JSON: arrays and objects nested more "
                             "than 64 deep"));
    CHECK_FALSE(fs::exists(d / "o.png"));
  }
  // The same depth of objects, through a dotted key (expand_dotted_keys).
  std::string text;
  for (int i = 0; i < 100000; ++i) text += "{\"a.b\":";
  write_text(d / "scene.json", text);
  try {
    load_scene(d / "scene.json");
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK_THAT(e.what(), Contains("nested more than 64 deep"));
  }
}
