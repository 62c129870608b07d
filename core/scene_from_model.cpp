// The scene of one model file (core/scene_from_model.h): the defaults where
// the file has no camera or no light, and the mapping of its lights, written
// as a whitted-scene-1 document that the ordinary loader then reads. The rules
// (directions, distances, intensities) are those of docs/scenes-gltf.md; keep
// the two in step. Limits: one default light; spot cones and light ranges
// are not kept (lmm's lights are unattenuated points).
#include "core/scene_from_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/error.h"
#include "core/input_limits.h"

namespace lmm {
namespace {

// Ordered, so that the printed scene reads like the hand-written ones.
using Json = nlohmann::ordered_json;

Json vec(const glm::dvec3& v) {
  return Json::array({v.x, v.y, v.z});
}

// A float value as the shortest decimal that rounds to it ("0.2", not
// 0.20000000298023224): what the file said, and the same float when read back.
double shortest(float f) {
  return std::stod(fmt::format("{}", f));
}

Json vec(const glm::vec3& v) {
  return Json::array({shortest(v.x), shortest(v.y), shortest(v.z)});
}

struct Bounds {
  glm::dvec3 lo{0}, hi{0};
  glm::dvec3 centre() const { return 0.5 * (lo + hi); }
  // Half the diagonal: the radius of a sphere about centre() holding the box.
  double radius() const { return std::max(0.5 * glm::length(hi - lo), 1e-6); }
};

Bounds bounds_of(const MeshData& mesh) {
  Bounds b;
  b.lo = glm::dvec3(INFINITY);
  b.hi = glm::dvec3(-INFINITY);
  for (const glm::u32vec3& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      b.lo = glm::min(b.lo, mesh.positions[t[k]]);
      b.hi = glm::max(b.hi, mesh.positions[t[k]]);
    }
  return b;
}

// The default view: from the +z side, raised 30 degrees and turned 30 degrees
// towards +x (y is up, as in glTF), at the distance where the bounding sphere
// fills the vertical field of view.
constexpr double kDefaultFovY = 40.0;
const glm::dvec3 kDefaultViewDir(0.5 * 0.8660254037844386, 0.5,
                                 0.8660254037844386 * 0.8660254037844386);

// Keeps a derived position within the traceable range: the distance from
// `from` along `dir` is shortened until the point fits.
glm::dvec3 within_limits(const glm::dvec3& from, const glm::dvec3& dir, double distance) {
  glm::dvec3 p = from + dir * distance;
  while (distance > 1e-9 && (std::fabs(p.x) > kMaxCoordinate || std::fabs(p.y) > kMaxCoordinate ||
                             std::fabs(p.z) > kMaxCoordinate)) {
    distance *= 0.5;
    p = from + dir * distance;
  }
  return p;
}

std::string lower_extension(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

Json material_json(const Material& m) {
  Json j{{"kd", vec(m.kd)}};
  if (m.ks != glm::vec3(0.0f)) j["ks"] = vec(m.ks);
  if (m.kt > 0.0f) {
    j["kt"] = shortest(m.kt);
    j["ior"] = shortest(m.ior);
  }
  return j;
}

}  // namespace

bool is_model_file(const std::filesystem::path& file) {
  const std::string ext = lower_extension(file);
  return ext == ".obj" || ext == ".off" || ext == ".ply" || is_model_extension(file);
}

nlohmann::ordered_json model_scene_json(const Model& model, const std::string& mesh_ref,
                                        std::vector<std::string>& notes) {
  const Bounds box = bounds_of(model.mesh);
  const glm::dvec3 centre = box.centre();
  const double radius = box.radius();

  Json doc;
  doc["format"] = "whitted-scene-1";

  Json camera;
  double aspect = 640.0 / 480.0;
  glm::dvec3 eye, view_dir;  // view_dir: from the scene towards the camera
  if (model.camera) {
    const ModelCamera& c = *model.camera;
    eye = c.eye;
    view_dir = -c.forward;
    // look_at on the view axis, as far as the model's centre (any point on
    // the axis gives the same image).
    const double d = std::max(glm::length(centre - eye), radius * 1e-3);
    camera = {{"eye", vec(eye)},
              {"look_at", vec(within_limits(eye, c.forward, d))},
              {"up", vec(c.up)},
              {"fov_y_deg", c.fov_y_deg}};
    if (c.aspect > 0) aspect = c.aspect;
  } else {
    view_dir = glm::normalize(kDefaultViewDir);
    const double half = kDefaultFovY * 0.5 * 3.14159265358979323846 / 180.0;
    eye = within_limits(centre, view_dir, 1.05 * radius / std::sin(half));
    camera = {{"eye", vec(eye)},
              {"look_at", vec(centre)},
              {"up", vec(glm::dvec3(0, 1, 0))},
              {"fov_y_deg", kDefaultFovY}};
    notes.push_back(fmt::format(
        "the file has no camera: a default one frames the model from +z, 30 degrees up and "
        "30 degrees towards +x (docs/scenes-gltf.md)"));
  }
  camera["width"] = 640;
  camera["height"] = std::clamp(int(std::lround(640.0 / aspect)), 1, 65536);
  doc["camera"] = camera;
  doc["background"] = vec(glm::dvec3(0.05));
  doc["ambient"] = vec(glm::dvec3(0.1));
  doc["max_depth"] = 5;
  doc["output"] = {{"encoding", "srgb"}};
  // The light mesh's step follows the model's size: 1/50 of its bounding
  // sphere's radius (documented; --h overrides it).
  doc["render"] = {{"method", "lmm"}, {"lightmesh", {{"h", radius / 50.0}, {"r_over_h", 2.1}}}};

  Json lights = Json::array();
  double brightest = 0;
  for (const ModelLight& l : model.lights)
    brightest = std::max({brightest, l.colour.r, l.colour.g, l.colour.b});
  bool said_spot = false, said_directional = false;
  for (const ModelLight& l : model.lights) {
    glm::dvec3 position = l.position;
    if (l.kind == ModelLight::Kind::spot && !said_spot) {
      said_spot = true;
      notes.push_back("spot lights are rendered as point lights (their cones are not kept)");
    }
    if (l.kind == ModelLight::Kind::directional) {
      // lmm's lights do not fall off with distance, so a point this far away
      // lights the model like the sun: its rays spread by at most ~0.6 degrees.
      position = within_limits(centre, -l.direction, 100.0 * radius);
      if (!said_directional) {
        said_directional = true;
        notes.push_back(
            "directional lights are rendered as point lights 100 model radii away against "
            "their direction");
      }
    }
    // glTF intensities are photometric (candela, lux) and lmm's lights do not
    // fall off: the brightest light is scaled to 1, the others keep their ratio.
    const glm::dvec3 intensity = brightest > 0 ? l.colour / brightest : glm::dvec3(0);
    lights.push_back(
        {{"type", "point"}, {"position", vec(position)}, {"intensity", vec(intensity)}});
  }
  if (lights.empty()) {
    // Above and behind the camera: shadows fall behind the model, away from the viewer.
    const glm::dvec3 behind = within_limits(eye, view_dir, radius);
    lights.push_back({{"type", "point"},
                      {"position", vec(within_limits(behind, glm::dvec3(0, 1, 0), 2 * radius))},
                      {"intensity", vec(glm::dvec3(1))}});
    notes.push_back(
        "the file has no lights: one white point light above and behind the camera "
        "(docs/scenes-gltf.md)");
  }
  doc["lights"] = lights;

  // One object per material the triangles use; models of one material need no
  // mesh_material (so OBJ, OFF and PLY files work as well).
  std::vector<size_t> used(model.materials.size(), 0);
  for (uint32_t m : model.mesh.triangle_material)
    if (m < used.size()) ++used[m];
  const size_t kinds = size_t(std::count_if(used.begin(), used.end(), [](size_t n) { return n; }));
  Json materials = Json::object();
  Json objects = Json::array();
  for (size_t m = 0; m < model.materials.size(); ++m) {
    if (!used[m]) continue;
    // Names from the file may repeat or clash: the index keeps them apart.
    const std::string key = fmt::format("m{}:{}", m, model.materials[m].name);
    materials[key] = material_json(model.materials[m]);
    Json o{{"name", model.materials[m].name}, {"mesh", mesh_ref}, {"material", key}};
    if (kinds > 1) o["mesh_material"] = m;
    objects.push_back(o);
  }
  doc["materials"] = materials;
  doc["objects"] = objects;
  return doc;
}

Scene load_model_scene(const std::filesystem::path& file, nlohmann::ordered_json* document,
                       const std::filesystem::path& document_dir,
                       const std::function<void(nlohmann::ordered_json&)>& edit) {
  Model model;
  if (is_model_extension(file)) {
    model = load_model(file);
  } else {
    // OBJ, OFF, PLY: one material, no camera, no lights.
    model.mesh = load_mesh(file);
    model.mesh.triangle_material.assign(model.mesh.triangles.size(), 0);
    model.mesh.material_count = 1;
    model.materials.push_back(Material{});
    model.materials.back().name = "default";
    // Checked here, before the default camera is derived from the bounds:
    // else the first complaint was about a camera the user never wrote.
    for (size_t v = 0; v < model.mesh.positions.size(); ++v)
      for (int a = 0; a < 3; ++a)
        if (!(std::fabs(model.mesh.positions[v][a]) <= kMaxCoordinate))
          throw InputError(fmt::format(
              "{}: vertex {} (numbered from 0): {} = {:g} is beyond the largest coordinate lmm "
              "traces (|x| <= {:g}, docs/input-limits.md); scale the model down or move it "
              "towards the origin",
              file.string(), v, "xyz"[a], model.mesh.positions[v][a], kMaxCoordinate));
  }
  std::vector<std::string> notes = model.mesh.notes;
  // The loader resolves the mesh relative to the model's own folder and finds
  // it in the cache: the model is not read twice.
  const std::filesystem::path key = (file.parent_path() / file.filename()).lexically_normal();
  Json doc = model_scene_json(model, file.filename().string(), notes);
  if (edit) edit(doc);
  if (document) {
    std::filesystem::path ref = std::filesystem::absolute(file).lexically_normal();
    if (!document_dir.empty()) {
      const std::filesystem::path rel =
          ref.lexically_relative(std::filesystem::absolute(document_dir).lexically_normal());
      if (!rel.empty()) ref = rel;
    }
    Json out = doc;
    for (Json& o : out["objects"]) o["mesh"] = ref.generic_string();
    *document = out;
  }
  MeshCache cache;
  model.mesh.notes.clear();  // said once, below
  cache.emplace(key, std::move(model.mesh));
  Scene scene = load_scene_value(nlohmann::json::parse(doc.dump()), file, std::move(cache));
  for (const std::string& n : notes)
    scene.warnings.push_back(fmt::format("{}: {}", file.string(), n));
  return scene;
}

}  // namespace lmm
