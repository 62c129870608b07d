// Inputs the libFuzzer targets (tests/fuzz) found that crashed a loader or
// escaped it with something other than InputError. Each lives in
// tests/fuzz/regressions/<target>/ (which also seeds the fuzzer) and must now
// give a clean InputError whose message names the file and says what to do.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/mesh_io.h"
#include "core/scene.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

const fs::path kRegressions = fs::path(LMM_SOURCE_DIR) / "tests/fuzz/regressions";

// The small meshes fuzz_scene puts beside the scene file.
void write_fuzz_meshes(const TempDir& d) {
  write_text(d / "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n");
  write_text(d / "m.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write_text(d / "m.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
             "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
}

// Loads regression `name` of `target` (copied into a fresh folder, meshes
// with their extension) and returns the InputError's message.
std::string regression_error(const std::string& target, const std::string& name) {
  TempDir d("fuzzreg");
  write_fuzz_meshes(d);
  const fs::path src = kRegressions / target / name;
  REQUIRE(fs::exists(src));
  // A regression keeps its extension (a .glb among the gltf target's).
  const fs::path file =
      d / (target == "scene" ? fs::path("scene.json")
                             : fs::path("input").replace_extension(src.extension()));
  fs::copy_file(src, file);
  try {
    if (target == "scene")
      load_scene(file);
    else
      load_mesh(file);
  } catch (const InputError& e) {
    const std::string msg = e.what();
    REQUIRE_THAT(msg, StartsWith(file.string()));
    return msg;
  }
  FAIL("expected an InputError for " << src);
  return "";
}

}  // namespace

TEST_CASE("hard.fuzz: a number beyond double's range in the scene JSON", "[hard][fuzz][errors]") {
  // nlohmann throws out_of_range.406 for 11e308, not parse_error: it escaped
  // load_scene as a bare library exception without the file or the line.
  const std::string msg = regression_error("scene", "number_overflow.json");
  REQUIRE_THAT(msg, Contains("scene.json:1:190: malformed JSON") &&
                        Contains("number overflow parsing '11e308'") &&
                        Contains("give a finite value"));
}

TEST_CASE("hard.fuzz: a glTF data: URI with a bad base64 character", "[hard][fuzz][errors]") {
  // fuzz_gltf: Assimp's decoder threw (and leaked its buffer: tests/asan/
  // lsan.supp). The bad character is also ill-formed UTF-8, which glTF's JSON
  // may not hold: lmm's own JSON check now refuses the file before Assimp.
  const std::string msg = regression_error("gltf", "assimp_base64_leak.gltf");
  REQUIRE_THAT(msg, Contains("its glTF JSON does not parse") && Contains("ill-formed UTF-8 byte") &&
                        Contains("fix or re-export the file"));
}

TEST_CASE("hard.fuzz: a .glb whose JSON chunk claims more bytes than the file has",
          "[hard][fuzz][errors]") {
  // fuzz_gltf (CI, out-of-memory): Assimp allocated the claimed length, 4 GB,
  // before reading a 50-byte file.
  const std::string msg = regression_error("gltf", "glb_json_chunk_overrun.glb");
  REQUIRE_THAT(msg, Contains("JSON chunk claims 4009755177 bytes but the file has 30 after its "
                             "headers"));
}

// Every stored regression input, including any added without its own case.
TEST_CASE("hard.fuzz: every stored crash input is a clean InputError", "[hard][fuzz][errors]") {
  int n = 0;
  for (const char* target : {"scene", "obj", "off", "ply", "gltf"}) {
    if (!fs::exists(kRegressions / target)) continue;
    for (const auto& e : fs::directory_iterator(kRegressions / target)) {
      INFO(e.path());
      const std::string msg = regression_error(target, e.path().filename().string());
      REQUIRE(msg.size() > 20);
      ++n;
    }
  }
  REQUIRE(n >= 1);
}

TEST_CASE("hard.fuzz: a .gltf that is not JSON", "[hard][fuzz][errors]") {
  // fuzz_gltf (CI, heap-buffer-overflow in strlen inside libassimp): 30
  // bytes of text with a NUL, not JSON; Assimp tried its other importers on
  // them. lmm refuses glTF whose JSON does not parse before Assimp reads it.
  const std::string msg = regression_error("gltf", "not_json_strlen_overrun.gltf");
  REQUIRE_THAT(msg, Contains("its glTF JSON does not parse: [json.exception.parse_error.101]") &&
                        Contains("fix or re-export the file"));
}
