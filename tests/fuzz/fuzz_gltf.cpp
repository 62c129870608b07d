// libFuzzer target: load_model (core/mesh_assimp.cpp: Assimp's glTF 2.0
// importer and our flattening and checks) on arbitrary bytes, written as
// fuzz.glb when they start with the binary magic "glTF" and as fuzz.gltf
// otherwise, beside a small valid buffer (b.bin, 64 bytes), so that inputs
// naming it get past the buffer load (harness: fuzz_file.h). Limit: Debian's
// libassimp is not instrumented, so coverage guidance stops at its API.
#include <cstring>

#include "core/mesh_assimp.h"
#include "tests/fuzz/fuzz_file.h"

namespace {

void buffer(const std::filesystem::path& d) {
  // Four vertices (48 bytes) and six 16-bit indices (12 bytes), padded.
  std::ofstream b(d / "b.bin", std::ios::binary);
  const float v[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const uint16_t i[8] = {0, 1, 2, 0, 2, 3, 0, 0};
  b.write(reinterpret_cast<const char*>(v), sizeof v);
  b.write(reinterpret_cast<const char*>(i), sizeof i);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  const auto& dir = lmm::fuzz::private_folder("gltf", buffer);
  return lmm::fuzz::run_file(
      dir / (binary ? "fuzz.glb" : "fuzz.gltf"), data, size, [](const std::filesystem::path& f) {
        const lmm::Model m = lmm::load_model(f);
        // What the scene loader relies on: triangles, indices in range, one
        // material per triangle that exists.
        if (m.mesh.triangles.empty() ||
            m.mesh.triangle_material.size() != m.mesh.triangles.size()) {
          std::fprintf(stderr, "load_model returned %zu triangles and %zu materials\n",
                       m.mesh.triangles.size(), m.mesh.triangle_material.size());
          std::abort();
        }
        for (size_t t = 0; t < m.mesh.triangles.size(); ++t) {
          for (int k = 0; k < 3; ++k)
            if (m.mesh.triangles[t][k] >= m.mesh.positions.size()) std::abort();
          if (m.mesh.triangle_material[t] >= m.materials.size()) std::abort();
        }
      });
}
