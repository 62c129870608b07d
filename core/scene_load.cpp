// Reads a `whitted-scene-1` file (shared/scene-format.md) strictly: unknown
// keys, wrong types, out-of-range values, unreadable meshes and degenerate
// cameras are errors naming the file and the JSON path. Mesh files are read
// once even when several objects use them.
#include <fmt/format.h>

#include <cmath>
#include <glm/geometric.hpp>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "core/error.h"
#include "core/input_file.h"
#include "core/input_limits.h"
#include "core/json_reader.h"
#include "core/mesh_io.h"
#include "core/ray_tree.h"
#include "core/scene.h"
#include "core/transform.h"

namespace lmm {

size_t Scene::triangle_count() const {
  size_t n = 0;
  for (const Object& o : objects) n += o.triangles.size();
  return n;
}

bool Scene::has_transparency() const {
  for (const Object& o : objects)
    if (materials[o.material].kt > 0.0f) return true;
  return false;
}

namespace {

glm::vec3 to_f(glm::dvec3 v) {
  return glm::vec3(v);
}

double read_nonneg(const Json& v, const JsonAt& at) {
  double d = read_number(v, at);
  if (d < 0) at.fail(fmt::format("must be >= 0, got {}", d));
  if (d > kMaxColour)
    at.fail(fmt::format("must be <= {:g} (so that pixels stay finite), got {:g}", kMaxColour, d));
  return d;
}

glm::dvec3 read_nonneg_rgb(const Json& v, const JsonAt& at) {
  glm::dvec3 c = read_rgb(v, at);
  for (int i = 0; i < 3; ++i) {
    if (c[i] < 0) at.fail(fmt::format("colour components must be >= 0, got {}", c[i]));
    if (c[i] > kMaxColour)
      at.fail(fmt::format(
          "colour components must be <= {:g} (so that pixels stay finite), got {:g}; scale "
          "the scene's colours down",
          kMaxColour, c[i]));
  }
  return c;
}

// A position the float kernels can trace (core/input_limits.h).
glm::dvec3 read_point(const Json& v, const JsonAt& at) {
  const glm::dvec3 p = read_vec3(v, at);
  for (int i = 0; i < 3; ++i)
    if (std::fabs(p[i]) > kMaxCoordinate)
      at.child(size_t(i)).fail(fmt::format(
          "{:g} is beyond the largest coordinate lmm traces (|x| <= {:g}, docs/input-limits.md); "
          "move the scene closer to the origin or use smaller units",
          p[i], kMaxCoordinate));
  return p;
}

Camera read_camera(JsonObject o) {
  Camera c;
  c.eye = read_point(o.require("eye"), o.at("eye"));
  c.look_at = read_point(o.require("look_at"), o.at("look_at"));
  if (const Json* v = o.find("up")) c.up = read_vec3(*v, o.at("up"));
  c.fov_y_deg = read_number(o.require("fov_y_deg"), o.at("fov_y_deg"));
  c.width = read_int(o.require("width"), o.at("width"));
  c.height = read_int(o.require("height"), o.at("height"));
  o.finish();
  if (!(c.fov_y_deg > 0 && c.fov_y_deg < 180))
    o.at("fov_y_deg").fail(fmt::format("must be in (0, 180) degrees, got {}", c.fov_y_deg));
  if (c.width <= 0 || c.width > 65536)
    o.at("width").fail(fmt::format("must be in 1..65536 pixels, got {}", c.width));
  if (c.height <= 0 || c.height > 65536)
    o.at("height").fail(fmt::format("must be in 1..65536 pixels, got {}", c.height));
  glm::dvec3 f = c.look_at - c.eye;
  double fl = glm::length(f);
  if (!(fl > 0) || fl <= 1e-12 * std::max(glm::length(c.eye), 1.0))
    o.where().fail(
        "eye and look_at are the same point; the view direction is undefined: move look_at to "
        "the point the camera should look at");
  // Only up's direction counts: one whose length squared over- or
  // underflows double is scaled to a unit-sized one first (ordinary ones
  // keep their bits).
  const double up_max = std::max({std::fabs(c.up.x), std::fabs(c.up.y), std::fabs(c.up.z)});
  if (up_max > 0 && (up_max > 1e150 || up_max < 1e-150)) c.up /= up_max;
  if (glm::length(c.up) == 0)
    o.at("up").fail("up is the zero vector; give the image's up direction, e.g. [0, 1, 0]");
  double s = glm::length(glm::cross(f / fl, glm::normalize(c.up)));
  if (s < 1e-9)
    o.at("up").fail("up is parallel to the view direction (look_at - eye); choose another up");
  return c;
}

PointLight read_light(JsonObject o) {
  PointLight l;
  std::string type = read_string(o.require("type"), o.at("type"));
  if (type != "point")
    o.at("type").fail(fmt::format("unknown light type \"{}\"; only \"point\" exists", type));
  l.position = to_f(read_point(o.require("position"), o.at("position")));
  l.intensity = to_f(read_nonneg_rgb(o.require("intensity"), o.at("intensity")));
  if (const Json* v = o.find("radius")) l.radius = float(read_nonneg(*v, o.at("radius")));
  o.finish();
  return l;
}

Material read_material(JsonObject o, std::string name) {
  Material m;
  m.name = std::move(name);
  if (const Json* v = o.find("kd")) m.kd = to_f(read_nonneg_rgb(*v, o.at("kd")));
  if (const Json* v = o.find("ka")) m.ka = float(read_nonneg(*v, o.at("ka")));
  if (const Json* v = o.find("ks")) m.ks = to_f(read_nonneg_rgb(*v, o.at("ks")));
  if (const Json* v = o.find("kt")) {
    m.kt = float(read_number(*v, o.at("kt")));
    if (m.kt < 0 || m.kt > 1) o.at("kt").fail(fmt::format("must be in [0, 1], got {}", m.kt));
  }
  if (const Json* v = o.find("ior")) {
    const double ior = read_number(*v, o.at("ior"));
    if (!(ior >= kMinIor && ior <= kMaxIor))
      o.at("ior").fail(
          fmt::format("must be in [{:g}, {:g}] (Snell's law squares it in float), got {:g}",
                      kMinIor, kMaxIor, ior));
    m.ior = float(ior);
  }
  o.finish();
  return m;
}

void read_render(JsonObject o, RenderSettings& r) {
  if (const Json* v = o.find("method")) {
    r.method = read_string(*v, o.at("method"));
    if (r.method != "rt" && r.method != "lmm")
      o.at("method").fail(fmt::format("unknown method \"{}\"; use \"rt\" or \"lmm\"", r.method));
  }
  if (const Json* v = o.find("visibility"))
    r.visibility = read_name(*v, o.at("visibility"),
                             "name a module (lmm modules lists them) or a .so path, or leave the "
                             "key out (embree)");
  if (const Json* v = o.find("aa")) {
    r.aa = read_int(*v, o.at("aa"));
    if (r.aa < 1 || r.aa > kMaxAa)
      o.at("aa").fail(
          fmt::format("sub-samples per pixel side: use 1 (off) to {}, got {}", kMaxAa, r.aa));
  }
  if (const Json* v = o.find("aa_threshold")) {
    r.aa_threshold = read_number(*v, o.at("aa_threshold"));
    if (!(r.aa_threshold >= 0.0 && r.aa_threshold <= 1.0))
      o.at("aa_threshold")
          .fail(fmt::format("use 0 (every pixel) to 1 (a difference on the 0-1 scale), got {:g}",
                            r.aa_threshold));
  }
  if (const Json* v = o.find("camera_depth"))
    r.camera_depth = read_name(*v, o.at("camera_depth"),
                               "use \"embree\" or a module with the camera-depth capability, or "
                               "leave the key out (embree)");
  if (const Json* v = o.find("lightmesh")) {
    JsonObject lm(*v, o.at("lightmesh"));
    if (const Json* h = lm.find("h")) {
      double hv = read_number(*h, lm.at("h"));
      if (!(hv > 0)) lm.at("h").fail(fmt::format("the grid step must be > 0, got {}", hv));
      r.lightmesh.h = hv;
    }
    if (const Json* q = lm.find("r_over_h")) {
      r.lightmesh.r_over_h = read_number(*q, lm.at("r_over_h"));
      if (!(r.lightmesh.r_over_h > 0))
        lm.at("r_over_h")
            .fail(fmt::format("must be > 0 (the default is 2.1), got {}", r.lightmesh.r_over_h));
    }
    if (const Json* q = lm.find("origin")) r.lightmesh.origin = read_point(*q, lm.at("origin"));
    if (const Json* q = lm.find("secondary"))
      r.lightmesh.secondary = read_bool(*q, lm.at("secondary"));
    if (const Json* q = lm.find("penumbra")) {
      r.lightmesh.penumbra = read_string(*q, lm.at("penumbra"));
      if (r.lightmesh.penumbra != "fixed" && r.lightmesh.penumbra != "light")
        lm.at("penumbra")
            .fail(fmt::format(
                "use \"fixed\" (one radius, r_over_h * h) or \"light\" (sized by the light's "
                "radius and the blockers' distance), got \"{}\"",
                r.lightmesh.penumbra));
    }
    lm.finish();
  }
  o.finish();
}

// Drops zero-area triangles (in the float positions the renderer will use) and
// returns how many were dropped.
size_t drop_degenerate(Object& obj) {
  size_t kept = 0;
  for (const glm::u32vec3& t : obj.triangles) {
    glm::vec3 n = glm::cross(obj.positions[t[1]] - obj.positions[t[0]],
                             obj.positions[t[2]] - obj.positions[t[0]]);
    const float n2 = glm::dot(n, n);
    // A huge triangle's float square overflows (edges over ~1e9): it has an
    // area, which double shows; a tiny one's underflow drops it.
    const bool has_area =
        std::isfinite(n2)
            ? n2 > 0.0f
            : glm::length(glm::cross(glm::dvec3(obj.positions[t[1]] - obj.positions[t[0]]),
                                     glm::dvec3(obj.positions[t[2]] - obj.positions[t[0]]))) > 0.0;
    if (has_area) obj.triangles[kept++] = t;
  }
  size_t dropped = obj.triangles.size() - kept;
  obj.triangles.resize(kept);
  return dropped;
}

// The triangles of one material of a model file, with only the vertices
// they use (renumbered in order of first use).
MeshData select_material(const MeshData& mesh, uint32_t material) {
  MeshData part;
  std::vector<uint32_t> index(mesh.positions.size(), UINT32_MAX);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (mesh.triangle_material[t] != material) continue;
    glm::u32vec3 tri;
    for (int k = 0; k < 3; ++k) {
      uint32_t& i = index[mesh.triangles[t][k]];
      if (i == UINT32_MAX) {
        i = uint32_t(part.positions.size());
        part.positions.push_back(mesh.positions[mesh.triangles[t][k]]);
      }
      tri[k] = i;
    }
    part.triangles.push_back(tri);
  }
  return part;
}

void compute_vertex_normals(Object& obj) {
  std::vector<glm::dvec3> acc(obj.positions.size(), glm::dvec3(0.0));
  for (const glm::u32vec3& t : obj.triangles) {
    glm::dvec3 p0 = obj.positions[t[0]], p1 = obj.positions[t[1]], p2 = obj.positions[t[2]];
    glm::dvec3 n = glm::cross(p1 - p0, p2 - p0);  // unnormalized: area-weighted
    for (int k = 0; k < 3; ++k) acc[t[k]] += n;
  }
  obj.vertex_normals.resize(obj.positions.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    double l = glm::length(acc[i]);
    // A vertex whose face normals cancel has no defined normal; the shader
    // falls back to the geometric normal there (zero marks it).
    obj.vertex_normals[i] = l > 0 ? glm::vec3(acc[i] / l) : glm::vec3(0.0f);
  }
}

// A parser callback that refuses a key given twice in one object: JSON
// leaves it undefined and nlohmann keeps the last, so a typo'd copy of a key
// would pass silently, which the strict unknown-key rule exists to prevent.
Json::parser_callback_t duplicate_key_check(const std::string& fname) {
  struct Frame {
    bool array = false;
    long index = -1;  // arrays: the element being read
    std::string key;  // objects: the member being read
    std::set<std::string> keys;
  };
  auto stack = std::make_shared<std::vector<Frame>>();
  return [stack, fname](int, Json::parse_event_t event, Json& parsed) {
    std::vector<Frame>& st = *stack;
    const auto element = [&] {
      if (!st.empty() && st.back().array) ++st.back().index;
    };
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        element();
        st.push_back(Frame{event == Json::parse_event_t::array_start});
        break;
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        if (!st.empty()) st.pop_back();
        break;
      case Json::parse_event_t::key: {
        Frame& f = st.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) {
          std::string path;
          for (const Frame& g : st) path += "/" + (g.array ? std::to_string(g.index) : g.key);
          throw InputError(fmt::format(
              "{}: {}: the key is given twice in one object (JSON keeps only one of them); keep "
              "one",
              fname, path));
        }
        break;
      }
      case Json::parse_event_t::value:
        element();
        break;
    }
    return true;
  };
}

}  // namespace

Scene load_scene(const std::filesystem::path& file) {
  const std::string fname = file.string();
  // Scenes are a few kilobytes; meshes live in their own files.
  const std::string text = read_input_file(file, "the scene file", uint64_t(256) << 20);
  if (const std::optional<size_t> deep = json_too_deep(text)) {
    size_t line = 1, col = 1;
    for (size_t i = 0; i < *deep; ++i) {
      if (text[i] == '\n')
        ++line, col = 1;
      else
        ++col;
    }
    throw InputError(
        fmt::format("{}:{}:{}: malformed JSON: arrays and objects nested more than {} deep; a "
                    "scene needs about 6",
                    fname, line, col, kMaxJsonDepth));
  }

  Json root;
  try {
    root = Json::parse(text, duplicate_key_check(fname));
  } catch (const Json::parse_error& e) {
    size_t byte = std::min(e.byte == 0 ? 0 : e.byte - 1, text.size());
    size_t line = 1, col = 1;
    for (size_t i = 0; i < byte; ++i) {
      if (text[i] == '\n')
        ++line, col = 1;
      else
        ++col;
    }
    std::string what = e.what();
    if (auto p = what.find("parse error"); p != std::string::npos) what = what.substr(p);
    throw InputError(fmt::format("{}:{}:{}: malformed JSON: {}", fname, line, col, what));
  } catch (const Json::out_of_range& e) {
    // A number beyond double's range (e.g. 1e999): nlohmann reports no
    // position, so the number it quotes is looked up in the text.
    std::string what = e.what();
    if (auto p = what.find("number overflow"); p != std::string::npos) what = what.substr(p);
    size_t line = 1, col = 1;
    const size_t q = what.find('\''), q2 = what.rfind('\'');
    if (q != std::string::npos && q2 > q) {
      const size_t at = text.find(what.substr(q + 1, q2 - q - 1));
      for (size_t i = 0; i < std::min(at, text.size()); ++i) {
        if (text[i] == '\n')
          ++line, col = 1;
        else
          ++col;
      }
    }
    throw InputError(fmt::format(
        "{}:{}:{}: malformed JSON: {}: the number is beyond double's range (1.8e308); give a "
        "finite value",
        fname, line, col, what));
  } catch (const Json::exception& e) {
    throw InputError(fmt::format("{}: malformed JSON: {}", fname, e.what()));
  }

  return load_scene_value(root, file);
}

Scene load_scene_value(const Json& document, const std::filesystem::path& file,
                       MeshCache mesh_cache) {
  const std::string fname = file.string();
  Json root = document;
  JsonAt at{&fname, ""};
  expand_dotted_keys(root, at);
  JsonObject top(root, at);

  Scene scene;
  scene.file = file;
  std::string format = read_string(top.require("format"), top.at("format"));
  if (format != "whitted-scene-1")
    top.at("format").fail(
        fmt::format("unsupported format \"{}\"; expected \"whitted-scene-1\"", format));
  scene.camera = read_camera(JsonObject(top.require("camera"), top.at("camera")));
  if (const Json* v = top.find("background"))
    scene.background = to_f(read_nonneg_rgb(*v, top.at("background")));
  if (const Json* v = top.find("ambient"))
    scene.ambient = to_f(read_nonneg_rgb(*v, top.at("ambient")));
  if (const Json* v = top.find("max_depth")) {
    scene.max_depth = read_int(*v, top.at("max_depth"));
    if (scene.max_depth < 0 || scene.max_depth > 64)
      top.at("max_depth").fail(fmt::format("must be in 0..64, got {}", scene.max_depth));
  }
  if (const Json* v = top.find("output")) {
    JsonObject out(*v, top.at("output"));
    if (const Json* e = out.find("encoding")) {
      std::string enc = read_string(*e, out.at("encoding"));
      if (enc == "linear")
        scene.encoding = Encoding::Linear;
      else if (enc == "srgb")
        scene.encoding = Encoding::Srgb;
      else
        out.at("encoding")
            .fail(fmt::format("unknown encoding \"{}\"; use \"linear\" or \"srgb\"", enc));
    }
    out.finish();
  }

  const Json& lights = read_array(top.require("lights"), top.at("lights"));
  for (size_t i = 0; i < lights.size(); ++i)
    scene.lights.push_back(read_light(JsonObject(lights[i], top.at("lights").child(i))));
  if (scene.lights.empty())
    top.at("lights").fail("the scene has no lights; add at least one point light");

  // Material 0 is the default material, used by objects that name none.
  scene.materials.push_back(Material{});
  std::map<std::string, uint32_t> by_name;
  if (const Json* v = top.find("materials")) {
    JsonObject mats(*v, top.at("materials"));
    for (auto it = v->begin(); it != v->end(); ++it) {
      mats.find(it.key());
      by_name[it.key()] = uint32_t(scene.materials.size());
      scene.materials.push_back(read_material(JsonObject(*it, mats.at(it.key())), it.key()));
    }
  }

  const std::filesystem::path base = file.parent_path();
  const Json& objects = read_array(top.require("objects"), top.at("objects"));
  for (size_t i = 0; i < objects.size(); ++i) {
    JsonObject o(objects[i], top.at("objects").child(i));
    Object obj;
    obj.name = fmt::format("objects[{}]", i);
    if (const Json* v = o.find("name")) obj.name = read_string(*v, o.at("name"));
    std::string mesh = read_name(o.require("mesh"), o.at("mesh"),
                                 "name a mesh file (relative to the scene file's folder)");
    if (const Json* v = o.find("material")) {
      if (v->is_string()) {
        std::string m = v->get<std::string>();
        auto it = by_name.find(m);
        if (it == by_name.end())
          o.at("material")
              .fail(fmt::format(
                  "no material named \"{}\" in /materials; define it there or give the material "
                  "inline as an object",
                  m));
        obj.material = it->second;
      } else if (v->is_object()) {
        obj.material = uint32_t(scene.materials.size());
        scene.materials.push_back(read_material(JsonObject(*v, o.at("material")), ""));
      } else {
        o.at("material")
            .fail("expected a material name or an inline material object, got " +
                  json_type_name(*v));
      }
    }
    if (const Json* v = o.find("smooth")) obj.smooth = read_bool(*v, o.at("smooth"));
    // Extension (docs/scenes-gltf.md): the triangles of one of a model file's
    // materials, so that --print-scene can keep a model's materials apart.
    std::optional<int> mesh_material;
    if (const Json* v = o.find("mesh_material")) {
      mesh_material = read_int(*v, o.at("mesh_material"));
      if (*mesh_material < 0)
        o.at("mesh_material").fail(fmt::format("must be >= 0, got {}", *mesh_material));
    }
    std::vector<TransformOp> ops;
    if (const Json* v = o.find("transform")) ops = read_transform(*v, o.at("transform"));
    o.finish();

    std::filesystem::path mpath = std::filesystem::path(mesh);
    if (mpath.is_relative()) mpath = base / mpath;
    std::filesystem::path key = mpath.lexically_normal();
    auto cached = mesh_cache.find(key);
    if (cached == mesh_cache.end()) {
      try {
        cached = mesh_cache.emplace(key, load_mesh(mpath)).first;
      } catch (const InputError& e) {
        throw InputError(fmt::format("{}: {}: {}\n  (mesh of object \"{}\")", fname,
                                     o.at("mesh").path, e.what(), obj.name));
      }
      for (const std::string& note : cached->second.notes)
        scene.warnings.push_back(fmt::format("{}: {}", mpath.string(), note));
    }
    const MeshData* source = &cached->second;
    MeshData part;
    if (mesh_material) {
      if (source->triangle_material.empty())
        o.at("mesh_material")
            .fail(fmt::format("{} has no materials to select from; mesh_material applies to "
                              "model files (.gltf, .glb, ...) only, remove it",
                              mpath.string()));
      if (uint32_t(*mesh_material) >= source->material_count)
        o.at("mesh_material")
            .fail(fmt::format("{} has {} materials (numbered from 0), got {}", mpath.string(),
                              source->material_count, *mesh_material));
      part = select_material(*source, uint32_t(*mesh_material));
      source = &part;
    }
    std::vector<glm::dvec3> pos = source->positions;
    apply_transform(ops, pos, o.at("transform"));
    obj.positions.reserve(pos.size());
    for (size_t k = 0; k < pos.size(); ++k) {
      for (int a = 0; a < 3; ++a)
        if (!(std::fabs(pos[k][a]) <= kMaxCoordinate))
          o.at(ops.empty() ? "mesh" : "transform")
              .fail(fmt::format(
                  "vertex {} of {} is at {} = {:g}, beyond the largest coordinate lmm traces "
                  "(|x| <= {:g}, docs/input-limits.md); use a smaller scale or translation",
                  k, mpath.string(), "xyz"[a], pos[k][a], kMaxCoordinate));
      obj.positions.push_back(glm::vec3(pos[k]));
    }
    obj.triangles = source->triangles;
    scene.dropped_degenerate += drop_degenerate(obj);
    if (obj.smooth) compute_vertex_normals(obj);
    if (!obj.triangles.empty()) scene.objects.push_back(std::move(obj));
  }

  if (const Json* v = top.find("render"))
    read_render(JsonObject(*v, top.at("render")), scene.render);
  top.finish();

  std::vector<Material> used;
  for (const Object& o : scene.objects) used.push_back(scene.materials[o.material]);
  if (const double rays = worst_ray_tree(used, scene.max_depth); !(rays <= kMaxRayTree)) {
    int depth = scene.max_depth;
    while (depth > 0 && !(worst_ray_tree(used, depth) <= kMaxRayTree)) --depth;
    top.at("max_depth")
        .fail(fmt::format(
            "{}: a pixel's ray tree could grow to {:.3g} rays through these mirrors and glass "
            "(branches stop at max_depth or where their product of ks and kt falls below 2^-20); "
            "at most {:.3g} are traced: lower max_depth to {} or less, or lower ks or kt",
            scene.max_depth, rays, kMaxRayTree, depth));
  }

  if (scene.triangle_count() == 0)
    top.at("objects").fail(
        "the scene has no triangles to render (no objects, or only zero-area triangles); add an "
        "object whose mesh has faces of non-zero area");
  if (!file.empty()) scene.inputs.push_back(file);
  for (const auto& [path, mesh] : mesh_cache) {
    scene.inputs.push_back(path);
    scene.inputs.insert(scene.inputs.end(), mesh.other_files.begin(), mesh.other_files.end());
  }
  return scene;
}

}  // namespace lmm
