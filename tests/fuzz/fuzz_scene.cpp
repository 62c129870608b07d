// libFuzzer target: load_scene (core/scene_load.cpp) on arbitrary bytes. The
// scene is written to a private folder next to a small valid mesh (m.obj,
// m.off, m.ply), so that inputs naming it reach the object, material and
// transform code past the mesh load. An InputError is the clean answer to
// bad input; any other exception escapes and libFuzzer reports it.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "core/scene.h"

namespace {

namespace fs = std::filesystem;

const fs::path& folder() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("lmm-fuzz-scene-" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::ofstream(d / "m.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n";
    std::ofstream(d / "m.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    std::ofstream(d / "m.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                  "property float y\nproperty float z\nelement face 1\n"
                                  "property list uchar int vertex_indices\nend_header\n"
                                  "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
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
  const fs::path file = folder() / "scene.json";
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    lmm::Scene s = lmm::load_scene(file);
    if (s.triangle_count() == 0) {
      std::fprintf(stderr, "load_scene accepted a scene without triangles\n");
      std::abort();
    }
  } catch (const lmm::InputError& e) {
    if (std::string(e.what()).find(file.string()) != 0) {
      std::fprintf(stderr, "message does not start with the scene file: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}
