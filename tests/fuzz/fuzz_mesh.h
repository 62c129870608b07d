// Shared body of the mesh-reader fuzz targets: parse the bytes in memory with
// one reader and check what load_mesh relies on. An InputError is the clean
// answer to bad input; any other exception escapes and libFuzzer reports it.
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "core/error.h"
#include "core/mesh_io_detail.h"

namespace lmm::fuzz {

using Parser = mesh_detail::ParsedMesh (*)(const std::filesystem::path&, std::string_view);

inline int run_mesh(Parser parse, const char* name, const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const mesh_detail::ParsedMesh m = parse(name, bytes);
    // The reader's own guarantees: one origin per vertex, indices in range.
    if (m.vertex_origin.size() != m.mesh.positions.size()) {
      std::fprintf(stderr, "%s: %zu vertex origins for %zu vertices\n", name,
                   m.vertex_origin.size(), m.mesh.positions.size());
      std::abort();
    }
    for (const auto& t : m.mesh.triangles)
      for (int k = 0; k < 3; ++k)
        if (t[k] >= m.mesh.positions.size()) {
          std::fprintf(stderr, "%s: index %u out of %zu vertices\n", name, t[k],
                       m.mesh.positions.size());
          std::abort();
        }
  } catch (const InputError& e) {
    // Messages name the file: a message without it tells the user nothing.
    if (std::string_view(e.what()).find(name) != 0) {
      std::fprintf(stderr, "message does not start with the file name: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}

}  // namespace lmm::fuzz
