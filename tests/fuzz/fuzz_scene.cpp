// libFuzzer target: load_scene (core/scene_load.cpp) on arbitrary bytes,
// written as scene.json beside a small valid mesh (m.obj, m.off, m.ply), so
// that inputs naming it reach the object, material and transform code past
// the mesh load (harness: fuzz_file.h).
#include "core/scene.h"
#include "tests/fuzz/fuzz_file.h"

namespace {

void meshes(const std::filesystem::path& d) {
  std::ofstream(d / "m.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n";
  std::ofstream(d / "m.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  std::ofstream(d / "m.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                "property float y\nproperty float z\nelement face 1\n"
                                "property list uchar int vertex_indices\nend_header\n"
                                "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto& dir = lmm::fuzz::private_folder("scene", meshes);
  return lmm::fuzz::run_file(dir / "scene.json", data, size, [](const std::filesystem::path& f) {
    const lmm::Scene s = lmm::load_scene(f);
    if (s.triangle_count() == 0) {
      std::fprintf(stderr, "load_scene accepted a scene without triangles\n");
      std::abort();
    }
  });
}
