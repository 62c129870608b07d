// Helpers shared by the tests: temporary directories, tiny scene and mesh
// files written on the fly, and running the `lmm` program.
#pragma once
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <glm/vec3.hpp>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace lmm::test {

namespace fs = std::filesystem;

// A fresh directory under the system temp dir, removed at scope exit.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag);
  ~TempDir();
  fs::path operator/(const std::string& name) const { return path / name; }
};

void write_text(const fs::path& file, const std::string& text);
std::string read_text(const fs::path& file);

// Writes an OBJ with the given vertices and triangles (0-based indices).
void write_obj(const fs::path& file, const std::vector<glm::dvec3>& v,
               const std::vector<glm::u32vec3>& f);
// An axis-aligned box (12 triangles, counter-clockwise seen from outside).
void write_box_obj(const fs::path& file, glm::dvec3 lo, glm::dvec3 hi);
// A square in the plane y = `y`, |x|,|z| <= half, wound to face +y.
void write_quad_obj(const fs::path& file, double half, double y = 0.0);

// The smallest valid scene (an 8x6 camera, one light, one object whose mesh
// is quad.obj beside the scene file), for tests that change one key of it.
nlohmann::json minimal_scene();

// Twelve thin panes of different kt (kPaneKt, glass with ior 1), tilted
// differently, stacked from y = 1 to about 4.9 over |x|, |z| <= 3: a segment
// from below to a light above crosses all of them, each twice (top and
// bottom). Writes their meshes into `dir` and returns their scene objects.
inline constexpr double kPaneKt[12] = {0.91, 0.83, 0.77, 0.69, 0.61, 0.57,
                                       0.53, 0.47, 0.43, 0.37, 0.31, 0.29};
nlohmann::json twelve_panes(const fs::path& dir);

// Ends the current test as Skipped (CTest's SKIP_REGULAR_EXPRESSION matches
// the line): for a back end whose probe fails here. Says why.
#define LMM_SKIP_TEST(reason)                                \
  do {                                                       \
    std::cout << "LMM_SKIP_TEST: " << (reason) << std::endl; \
    WARN("skipped: " << (reason));                           \
    return;                                                  \
  } while (0)

// An image size for a test: `full`, or `small` when LMM_TEST_SMALL is set (the
// sanitizer run in tools/ci.sh sets it, where code runs ~3-10x slower). For
// tests whose cost is the size, e.g. GPU back ends emulated on the CPU.
inline int test_size(int full, int small) {
  const char* v = std::getenv("LMM_TEST_SMALL");
  return v && *v && std::string(v) != "0" ? small : full;
}

// Runs `lmm ARGS` and returns its exit code; its stderr is captured in `err`.
int run_lmm(const std::string& args, std::string* err = nullptr);

}  // namespace lmm::test
