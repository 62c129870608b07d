// Triangle-mesh files: OBJ (`v` and `f` only), OFF, and PLY (ascii, binary
// little and big endian; `x,y,z` and `vertex_indices`/`vertex_index`) by our
// own readers; glTF 2.0 (.gltf, .glb) and Assimp's other formats through
// core/mesh_assimp.h (all triangles of the file, node transforms applied).
// Polygons are split into fans (0,k,k+1). Positions are read in double so a
// scene transform (e.g. a translation by 1e5) is applied before rounding.
//
// Limits: normals, texture coordinates, colours and other properties in the
// file are ignored (the scene computes its own normals). Degenerate triangles
// are kept here; the scene loader drops them after the transform and counts them.
#pragma once
#include <cstdint>
#include <filesystem>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

namespace lmm {

struct MeshData {
  std::vector<glm::dvec3> positions;
  std::vector<glm::u32vec3> triangles;  // indices into positions
  // Model files only (core/mesh_assimp.h): the file's material of each
  // triangle, which an object's `mesh_material` selects; empty otherwise.
  std::vector<std::uint32_t> triangle_material;
  std::uint32_t material_count = 0;
  // What the reader could not map and says once (textures ignored, a header
  // line read as a comment...): printed by `lmm render` as warnings.
  std::vector<std::string> notes;
  // Model files only: the other files it was read from (a glTF's .bin
  // buffers), so that no output overwrites them (Scene::inputs).
  std::vector<std::filesystem::path> other_files;
};

// Reads a mesh, choosing the format from the extension (.obj, .off, .ply;
// .gltf, .glb and the other formats Assimp reads; case-insensitive). Throws InputError whose
// message names the file, the line (text formats) or the element and byte offset (binary PLY), and
// what is wrong: unreadable file, unknown extension, truncated or garbled data, a face with fewer
// than 3 vertices, an index out of range, a NaN or infinite coordinate, or a file with no faces at
// all.
MeshData load_mesh(const std::filesystem::path& file);

}  // namespace lmm
