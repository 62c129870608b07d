// load_mesh: picks the reader from the file extension, reads the whole file
// into memory (the readers parse from the buffer), and applies the checks
// every format shares: finite coordinates, indices in range, at least one face.
// Also the small helpers the readers share (messages, number parsing).
#include "core/mesh_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <system_error>

#include "core/error.h"
#include "core/input_file.h"
#include "core/mesh_assimp.h"
#include "core/mesh_io_detail.h"

namespace lmm {
namespace mesh_detail {

void fail_at_line(const std::filesystem::path& file, std::uint64_t line, std::string_view what) {
  throw InputError(fmt::format("{}:{}: {}", file.string(), line, what));
}

void fail(const std::filesystem::path& file, std::string_view what) {
  throw InputError(fmt::format("{}: {}", file.string(), what));
}

bool parse_double(std::string_view token, double& out) {
  // from_chars rejects a leading '+', which a few exporters write.
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') {
    token.remove_prefix(1);
  }
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, out);
  if (ptr != end || token.empty()) return false;
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves `out` alone here; strtod gives +-HUGE_VAL or the
    // underflowed value, which is what the file means.
    std::string copy(token);
    out = std::strtod(copy.c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

bool parse_int(std::string_view token, std::int64_t& out) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') {
    token.remove_prefix(1);
  }
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, out);
  return ec == std::errc() && ptr == end && !token.empty();
}

std::string quoted(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string s = "'";
  for (char c : token.substr(0, kMax)) {
    s += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  }
  s += token.size() > kMax ? "...'" : "'";
  return s;
}

}  // namespace mesh_detail

namespace {

using mesh_detail::fail;

std::string read_whole_file(const std::filesystem::path& file) {
  // The readers support 2^32 - 1 vertices; no mesh file near that is plausible
  // beyond half the machine's memory.
  return read_input_file(file, "mesh file",
                         std::min<uint64_t>(usable_memory_bytes() / 2, uint64_t(1) << 40));
}

void check_parsed(const std::filesystem::path& file, const mesh_detail::ParsedMesh& parsed) {
  const MeshData& mesh = parsed.mesh;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::dvec3& p = mesh.positions[i];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) continue;
    const std::size_t number = i + parsed.first_vertex_number;
    const std::string problem = fmt::format(
        "non-finite coordinate ({}, {}, {}); the exporter wrote NaN or infinity, fix or remove "
        "this vertex",
        p.x, p.y, p.z);
    if (i >= parsed.vertex_origin.size()) fail(file, fmt::format("vertex {}: {}", number, problem));
    if (parsed.origin_is_byte_offset) {
      fail(file, fmt::format("vertex {} (byte {}): {}", number, parsed.vertex_origin[i], problem));
    }
    mesh_detail::fail_at_line(file, parsed.vertex_origin[i],
                              fmt::format("vertex {}: {}", number, problem));
  }

  // The readers check their indices where they can name the line or byte;
  // this only guards against a reader bug turning into a renderer crash.
  const std::size_t n = mesh.positions.size();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const glm::u32vec3& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      if (tri[k] >= n) {
        fail(file, fmt::format("triangle {} refers to vertex {} but the file has only {} vertices",
                               t, tri[k], n));
      }
    }
  }

  if (mesh.triangles.empty()) {
    fail(file,
         fmt::format("the mesh has no faces ({}); a point cloud cannot be rendered, "
                     "export the surface with its faces",
                     mesh_detail::count_of(static_cast<std::int64_t>(n), "vertex", "vertices")));
  }
}

}  // namespace

MeshData load_mesh(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });

  mesh_detail::ParsedMesh (*parse)(const std::filesystem::path&, std::string_view) = nullptr;
  if (ext == ".obj") {
    parse = &mesh_detail::parse_obj;
  } else if (ext == ".off") {
    parse = &mesh_detail::parse_off;
  } else if (ext == ".ply") {
    parse = &mesh_detail::parse_ply;
  } else if (is_model_extension(file)) {
    // All the model's triangles, node transforms applied (core/mesh_assimp.h).
    return std::move(load_model(file).mesh);
  } else if (ext.empty()) {
    fail(file,
         "unknown mesh format (no file extension); use .obj, .off, .ply, .gltf or .glb (or "
         "another format Assimp reads, docs/scenes-gltf.md)");
  } else {
    fail(file, fmt::format("unknown mesh format '{}'; use .obj, .off, .ply, .gltf or .glb (or "
                           "another format Assimp reads, docs/scenes-gltf.md)",
                           file.extension().string()));
  }

  const std::string data = read_whole_file(file);
  mesh_detail::ParsedMesh parsed = parse(file, data);
  check_parsed(file, parsed);
  return std::move(parsed.mesh);
}

}  // namespace lmm
