// The scene model of `whitted-scene-1` (shared/scene-format.md): camera, point
// lights, materials, triangle meshes already transformed to world space, and
// the `render` block. Geometry is stored per object in float (what Embree and
// the GPU back ends consume); transforms were applied in double first.
#pragma once
#include <cstdint>
#include <filesystem>
#include <glm/vec3.hpp>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/mesh_io.h"

namespace lmm {

struct Material {
  std::string name;  // "" for an inline material
  glm::vec3 kd{0.8f};
  float ka = 1.0f;
  glm::vec3 ks{0.0f};
  float kt = 0.0f;
  float ior = 1.0f;
  // Whether a hit on it spawns a reflection or a refraction ray.
  bool spawns_rays() const { return ks != glm::vec3(0.0f) || kt > 0.0f; }
};

struct PointLight {
  glm::vec3 position{0.0f};
  glm::vec3 intensity{0.0f};
  float radius = 0.0f;  // method area's sphere, --penumbra light's size; unused by rt, lmm fixed
};

struct Camera {
  glm::dvec3 eye{0.0}, look_at{0.0, 0.0, -1.0}, up{0.0, 1.0, 0.0};
  double fov_y_deg = 45.0;
  int width = 0, height = 0;
};

struct Object {
  std::string name;
  uint32_t material = 0;  // index into Scene::materials
  bool smooth = false;
  std::vector<glm::vec3> positions;       // world space
  std::vector<glm::u32vec3> triangles;    // zero-area triangles removed
  std::vector<glm::vec3> vertex_normals;  // only when smooth; normalized
};

// Anti-aliasing: the largest aa (render.aa, --aa) and the default threshold
// (docs/benchmarks.md, "Anti-aliasing", says how it was chosen).
inline constexpr int kMaxAa = 16;
inline constexpr double kDefaultAaThreshold = 0.3;

struct LightMeshSettings {
  std::optional<double> h;  // required for method lmm
  double r_over_h = 2.1;
  std::optional<glm::dvec3> origin;  // chosen by the renderer when absent
  bool secondary = true;
  // "fixed": one radius r = r_over_h * h (the paper's method); "light": a
  // radius per point from the light's radius and its blockers' distance
  // (pipeline/penumbra.h).
  std::string penumbra = "fixed";
};

struct RenderSettings {
  std::string method = "lmm";  // "rt" or "lmm"; "area" from the command line only
  int light_samples = 64;      // method area: samples per light and shading point
  // Adaptive supersampling (pipeline/antialias.h): up to aa x aa sub-samples
  // where a pixel differs from a neighbour by more than aa_threshold.
  int aa = 1;
  double aa_threshold = kDefaultAaThreshold;
  LightMeshSettings lightmesh;
  std::string visibility = "embree";
  std::string camera_depth = "embree";
};

struct Scene {
  std::filesystem::path file;
  Camera camera;
  glm::vec3 background{0.0f};
  glm::vec3 ambient{0.0f};
  int max_depth = 5;
  Encoding encoding = Encoding::Linear;
  std::vector<PointLight> lights;
  std::vector<Material> materials;
  std::vector<Object> objects;
  RenderSettings render;

  size_t dropped_degenerate = 0;  // zero-area triangles removed at load
  // The files it was read from (the scene file, its meshes or the model):
  // an output that names one of them is refused (tools/lmm_main.cpp).
  std::vector<std::filesystem::path> inputs;
  // What the mesh readers could not map (textures ignored, ...), once per
  // mesh file: `lmm render` prints them as warnings.
  std::vector<std::string> warnings;
  size_t triangle_count() const;
  bool has_transparency() const;  // any object whose material has kt > 0
  const Material& material_of(uint32_t object) const { return materials[objects[object].material]; }
};

// Loads and validates a scene file. Throws InputError naming the file and the
// JSON path (or line and column for malformed JSON) of the first problem.
Scene load_scene(const std::filesystem::path& file);

// Mesh files already read, by normalized path (the loader reads each once).
using MeshCache = std::map<std::filesystem::path, MeshData>;

// The same from a parsed document: `file` names it in messages and is what
// relative mesh paths are relative to; meshes found in `cache` are not read
// again (core/scene_from_model.cpp hands over the model it has read).
Scene load_scene_value(const nlohmann::json& root, const std::filesystem::path& file,
                       MeshCache cache = {});

}  // namespace lmm
