// Model files through Assimp (Debian's libassimp 5.2.5): glTF 2.0 (.gltf with
// external or embedded buffers, .glb) and, "via Assimp", the other formats it
// reads (FBX, COLLADA, 3DS, X3D, ...). A model is flattened: every node that
// instances a mesh gets its own copy of the mesh's triangles, transformed to
// world space in double (docs/scenes-gltf.md says why, and what it costs).
//
// What it keeps: triangles (polygons of other formats split into fans
// (0,k,k+1); points and lines dropped and counted), each triangle's material
// mapped to a whitted-scene-1 material by the rule of docs/scenes-gltf.md,
// point and spot lights (KHR_lights_punctual; spots as points), directional
// lights as directions, and the first camera a node places (glTF only).
// Limits: textures, normals, skins, morph targets and animations are ignored.
// Bad input is an InputError naming the file; non-finite or too large
// coordinates (core/input_limits.h) are refused here, before Embree sees them.
#pragma once
#include <cstdint>
#include <filesystem>
#include <glm/vec3.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh_io.h"
#include "core/scene.h"

namespace lmm {

struct ModelLight {
  enum class Kind { point, spot, directional };
  Kind kind = Kind::point;
  std::string node;                // the node that places it, for messages
  glm::dvec3 position{0};          // world space (point, spot)
  glm::dvec3 direction{0, 0, -1};  // world space, normalized (spot, directional)
  glm::dvec3 colour{0};            // glTF colour × intensity (as Assimp gives it)
};

struct ModelCamera {
  std::string node;
  glm::dvec3 eye{0}, forward{0, 0, -1}, up{0, 1, 0};  // world space
  double fov_y_deg = 45.0;
  double aspect = 0.0;  // width / height from the file; 0 when it gives none
};

struct Model {
  MeshData mesh;                    // world space; triangle_material and notes filled
  std::vector<Material> materials;  // one per file material, names from the file
  std::optional<ModelCamera> camera;
  std::vector<ModelLight> lights;
  bool is_gltf = false;
  // Counts for messages and docs: nodes in the hierarchy, meshes of the file
  // (Assimp makes one mesh of each glTF primitive), and placed meshes (one
  // node placing a glTF mesh of 3 primitives counts 3).
  std::size_t nodes = 0, meshes = 0, instances = 0;
};

// Whether `load_model` is the reader for this extension (".gltf", ".glb",
// ".fbx", ...; case-insensitive): every format Assimp reads except OBJ, OFF
// and PLY, which have our own stricter readers, and .json (scenes).
bool is_model_extension(const std::filesystem::path& file);

// Reads a model file. Throws InputError "FILE: what" for a file Assimp
// refuses, a file with no triangles, an index out of range, a non-finite or
// too large coordinate, or a material value beyond the scene limits.
Model load_model(const std::filesystem::path& file);

}  // namespace lmm
