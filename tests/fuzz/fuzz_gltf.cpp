// libFuzzer target: load_model (core/mesh_assimp.cpp: Assimp's glTF 2.0
// importer and our flattening and checks) on arbitrary bytes, written as
// fuzz.glb when they start with the binary magic "glTF" and as fuzz.gltf
// otherwise, in a private folder beside a small valid buffer (b.bin, 64
// bytes), so that inputs naming it get past the buffer load. An InputError
// whose message starts with the file name is the clean answer; anything else
// (a crash, a sanitizer report, another exception) is a bug. Limit: Debian's
// libassimp is not instrumented, so coverage guidance stops at its API.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "core/mesh_assimp.h"

namespace {

namespace fs = std::filesystem;

const fs::path& folder() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("lmm-fuzz-gltf-" + std::to_string(::getpid()));
    fs::create_directories(d);
    // Four vertices (48 bytes) and six 16-bit indices (12 bytes), padded.
    std::ofstream b(d / "b.bin", std::ios::binary);
    const float v[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const uint16_t i[8] = {0, 1, 2, 0, 2, 3, 0, 0};
    b.write(reinterpret_cast<const char*>(v), sizeof v);
    b.write(reinterpret_cast<const char*>(i), sizeof i);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(folder(), ec);
    });
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  const fs::path file = folder() / (binary ? "fuzz.glb" : "fuzz.gltf");
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    const lmm::Model m = lmm::load_model(file);
    // What the scene loader relies on: triangles, indices in range, one
    // material per triangle that exists.
    if (m.mesh.triangles.empty() || m.mesh.triangle_material.size() != m.mesh.triangles.size()) {
      std::fprintf(stderr, "load_model returned %zu triangles and %zu materials\n",
                   m.mesh.triangles.size(), m.mesh.triangle_material.size());
      std::abort();
    }
    for (size_t t = 0; t < m.mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k)
        if (m.mesh.triangles[t][k] >= m.mesh.positions.size()) std::abort();
      if (m.mesh.triangle_material[t] >= m.materials.size()) std::abort();
    }
  } catch (const lmm::InputError& e) {
    if (std::string(e.what()).find(file.string()) != 0) {
      std::fprintf(stderr, "message does not start with the model file: %s\n", e.what());
      std::abort();
    }
  }
  fs::remove(file);
  return 0;
}
