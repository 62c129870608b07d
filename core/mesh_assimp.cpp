// load_model: runs Assimp on a model file and flattens what it returns into
// world-space triangles, lmm materials, lights and a camera
// (core/mesh_assimp.h). Written by hand here only what Assimp does not do:
// vetting every file it opens (regular file, size bound), bounding what its
// recursion and copying would blow up on (glTF JSON nesting, node depth, nodes
// with two parents, the flattened size), turning the warnings it only logs
// (faces dropped for out-of-range indices) into errors, composing node
// transforms in double, and checking coordinates against the scene limits.
#include "core/mesh_assimp.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/material.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include <algorithm>
#include <assimp/DefaultLogger.hpp>
#include <assimp/IOStream.hpp>
#include <assimp/Importer.hpp>
#include <assimp/LogStream.hpp>
#include <cctype>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <map>
#include <memory>
#include <numbers>
#include <string_view>

#include "core/error.h"
#include "core/input_file.h"
#include "core/input_limits.h"
#include "core/json_reader.h"

namespace lmm {
namespace {

std::string lower_extension(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

[[noreturn]] void fail(const std::filesystem::path& file, std::string_view what) {
  throw InputError(fmt::format("{}: {}", file.string(), what));
}

// An Assimp stream over bytes already read (and vetted) by read_input_file.
class StringStream : public Assimp::IOStream {
 public:
  explicit StringStream(std::string data) : data_(std::move(data)) {}
  size_t Read(void* out, size_t size, size_t count) override {
    if (size == 0) return 0;
    const size_t n = std::min(count, (data_.size() - pos_) / size);
    std::memcpy(out, data_.data() + pos_, n * size);
    pos_ += n * size;
    return n;
  }
  size_t Write(const void*, size_t, size_t) override { return 0; }
  aiReturn Seek(size_t offset, aiOrigin origin) override {
    size_t to = offset;
    if (origin == aiOrigin_CUR) to = pos_ + offset;
    if (origin == aiOrigin_END) to = data_.size() - std::min(offset, data_.size());
    if (to > data_.size()) return aiReturn_FAILURE;
    pos_ = to;
    return aiReturn_SUCCESS;
  }
  size_t Tell() const override { return pos_; }
  size_t FileSize() const override { return data_.size(); }
  void Flush() override {}

 private:
  std::string data_;
  size_t pos_ = 0;
};

// Every file Assimp opens (the model, its .bin buffers) goes through
// read_input_file: a buffer that names /dev/zero or a FIFO is refused like a
// mesh file would be, and no file beyond half the usable memory is read. The
// first refusal's message is kept, since Assimp only says it "could not open".
class VettingIOSystem : public Assimp::DefaultIOSystem {
 public:
  explicit VettingIOSystem(std::filesystem::path model) : model_(std::move(model)) {}
  Assimp::IOStream* Open(const char* path, const char* mode) override {
    if (std::strchr(mode, 'w') || std::strchr(mode, 'a') || std::strchr(mode, '+')) return nullptr;
    try {
      const uint64_t limit = std::min<uint64_t>(usable_memory_bytes() / 2, uint64_t(1) << 40);
      const char* what =
          std::filesystem::path(path) == model_ ? "model file" : "file the model refers to";
      auto* stream = new StringStream(read_input_file(path, what, limit));
      opened.emplace_back(path);
      return stream;
    } catch (const InputError& e) {
      if (refusal.empty()) refusal = e.what();
      return nullptr;
    }
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }
  std::string refusal;
  std::vector<std::filesystem::path> opened;  // every file read, the model too

 private:
  std::filesystem::path model_;
};

// Assimp reports some problems only as log warnings and goes on; the one that
// changes the geometry (faces dropped for indices out of range) is an error
// here. The logger is global in Assimp, so it lives for one import.
class WarningCollector : public Assimp::LogStream {
 public:
  explicit WarningCollector(std::vector<std::string>* out) : out_(out) {}
  void write(const char* message) override {
    std::string m(message);
    while (!m.empty() && (m.back() == '\n' || m.back() == '\r')) m.pop_back();
    out_->push_back(std::move(m));
  }

 private:
  std::vector<std::string>* out_;
};

struct LoggerScope {
  explicit LoggerScope(std::vector<std::string>* out) {
    Assimp::DefaultLogger::create(nullptr, Assimp::Logger::NORMAL, 0);
    Assimp::DefaultLogger::get()->attachStream(new WarningCollector(out),
                                               Assimp::Logger::Warn | Assimp::Logger::Err);
  }
  ~LoggerScope() { Assimp::DefaultLogger::kill(); }
  LoggerScope(const LoggerScope&) = delete;
  LoggerScope& operator=(const LoggerScope&) = delete;
};

// Assimp prefixes its messages with the severity and thread ("Warn,  T0: ").
std::string strip_log_prefix(const std::string& m) {
  const size_t at = m.find(": ");
  return at != std::string::npos && at < 16 ? m.substr(at + 2) : m;
}

glm::dmat4 to_dmat4(const aiMatrix4x4& m) {
  // aiMatrix4x4 is row-major (a1..a4 is the first row); glm is column-major.
  glm::dmat4 r;
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) r[col][row] = double(m[row][col]);
  return r;
}

glm::dvec3 point(const glm::dmat4& m, const aiVector3D& v) {
  return glm::dvec3(m * glm::dvec4(double(v.x), double(v.y), double(v.z), 1.0));
}

glm::dvec3 direction(const glm::dmat4& m, const aiVector3D& v) {
  return glm::dvec3(m * glm::dvec4(double(v.x), double(v.y), double(v.z), 0.0));
}

std::string count_of(size_t n, std::string_view one, std::string_view many) {
  return std::to_string(n) + " " + std::string(n == 1 ? one : many);
}

std::string node_name(const aiNode* n) {
  return n->mName.length ? std::string(n->mName.C_Str()) : std::string("(unnamed node)");
}

// A world-space point the float kernels can trace (core/input_limits.h).
void check_point(const std::filesystem::path& file, const glm::dvec3& p, const std::string& what) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(p[a]))
      fail(file, fmt::format("{} has a non-finite {} ({}) after the node transforms; the "
                             "exporter wrote NaN or infinity, fix the file",
                             what, "xyz"[a], p[a]));
    if (std::fabs(p[a]) > kMaxCoordinate)
      fail(file, fmt::format("{} is at {} = {:g} after the node transforms, beyond the largest "
                             "coordinate lmm traces (|x| <= {:g}, docs/input-limits.md); scale "
                             "the model down or move it closer to the origin",
                             what, "xyz"[a], p[a], kMaxCoordinate));
  }
}

float get_float(const aiMaterial* m, const char* key, unsigned type, unsigned index, float dflt,
                bool* present = nullptr) {
  float v = dflt;
  const bool ok = m->Get(key, type, index, v) == AI_SUCCESS;
  if (present) *present = ok;
  return ok ? v : dflt;
}

// The material rule of docs/scenes-gltf.md.
Material map_material(const std::filesystem::path& file, const aiMaterial* am, unsigned index,
                      bool is_gltf, bool& textured) {
  Material m;
  aiString name;
  m.name = am->Get(AI_MATKEY_NAME, name) == AI_SUCCESS && name.length
               ? std::string(name.C_Str())
               : fmt::format("material{}", index);
  const std::string where = fmt::format("material {} (\"{}\")", index, m.name);
  aiColor4D base(0.8f, 0.8f, 0.8f, 1.0f);
  if (am->Get(AI_MATKEY_BASE_COLOR, base) != AI_SUCCESS) am->Get(AI_MATKEY_COLOR_DIFFUSE, base);
  const glm::dvec3 colour(base.r, base.g, base.b);
  for (int c = 0; c < 3; ++c)
    if (!(colour[c] >= 0 && colour[c] <= kMaxColour))
      fail(file, fmt::format("{}: base colour component {} is {}; it must be in [0, {:g}]", where,
                             c, colour[c], kMaxColour));
  // glTF's defaults are metallic 1, roughness 1; formats without the keys get
  // no mirror.
  const float metallic = get_float(am, AI_MATKEY_METALLIC_FACTOR, 0.0f);
  const float roughness = get_float(am, AI_MATKEY_ROUGHNESS_FACTOR, 1.0f);
  const float transmission = get_float(am, AI_MATKEY_TRANSMISSION_FACTOR, 0.0f);
  bool has_ior = false;
  const float ior = get_float(am, AI_MATKEY_REFRACTI, 1.5f, &has_ior);
  if (!(transmission >= 0.0f && transmission <= 1.0f))
    fail(file,
         fmt::format("{}: transmissionFactor is {}; it must be in [0, 1]", where, transmission));
  if (!(metallic >= 0.0f && metallic <= 1.0f) || !(roughness >= 0.0f && roughness <= 1.0f))
    fail(file, fmt::format("{}: metallicFactor {} and roughnessFactor {} must be in [0, 1]", where,
                           metallic, roughness));

  const bool mirror = metallic >= 0.9f && roughness <= 0.1f;
  // A metal's colour is its reflectance; what is left of its diffuse part is
  // (1 - metallic). Transmission takes its share of the diffuse part.
  m.kd = glm::vec3(colour * double(mirror ? 1.0f - metallic : 1.0f) * double(1.0f - transmission));
  m.ks = mirror ? glm::vec3(colour) : glm::vec3(0.0f);
  m.kt = transmission;
  if (transmission > 0.0f) {
    // KHR_materials_ior's default is 1.5; formats via Assimp give theirs.
    if (!(ior >= kMinIor && ior <= kMaxIor))
      fail(file, fmt::format("{}: ior is {}; lmm traces [{:g}, {:g}] (docs/input-limits.md)", where,
                             ior, kMinIor, kMaxIor));
    m.ior = (has_ior || is_gltf) ? ior : 1.0f;
  }
  for (aiTextureType t : {aiTextureType_DIFFUSE, aiTextureType_BASE_COLOR, aiTextureType_NORMALS,
                          aiTextureType_EMISSIVE, aiTextureType_LIGHTMAP, aiTextureType_UNKNOWN,
                          aiTextureType_SPECULAR, aiTextureType_TRANSMISSION})
    if (am->GetTextureCount(t) > 0) textured = true;
  return m;
}

// Reads the JSON of a .gltf, or the JSON chunk of a .glb, before Assimp does:
// its nesting is bounded (kMaxJsonDepth: Assimp's parser recurses), and no
// node may have two parents. glTF requires disjoint trees, and Assimp copies a
// shared node once per path to it: 20 nested "diamonds" made 3.1 M nodes,
// 52 s and 3.7 GB before this check. A .glb's JSON chunk must lie within
// the file: Assimp allocates the length the header claims before reading
// (a 50-byte file asked for 4 GB). Anything else wrong is left to Assimp.
void check_gltf_json(const std::filesystem::path& file, const std::string& bytes) {
  std::string_view json = bytes;
  if (bytes.size() >= 20 && bytes.compare(0, 4, "glTF") == 0) {
    uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    if (uint64_t(length) > bytes.size() - 20)
      fail(file, fmt::format("the .glb's JSON chunk claims {} bytes but the file has {} after "
                             "its headers; the file is truncated or its header is wrong, "
                             "re-export it",
                             length, bytes.size() - 20));
    json = std::string_view(bytes).substr(20, length);
  }
  if (const std::optional<size_t> deep = json_too_deep(json))
    fail(file, fmt::format("byte {} of the JSON: arrays and objects nested more than {} deep",
                           *deep, kMaxJsonDepth));
  // glTF's JSON must parse: Assimp, given text that is not JSON, tries its
  // other importers on it, and one read past the end of its buffer (a
  // fuzzer find, tests/fuzz/regressions/gltf/not_json_strlen_overrun.gltf).
  Json doc;
  try {
    doc = Json::parse(json);
  } catch (const Json::exception& e) {
    fail(file, fmt::format("its glTF JSON{} does not parse: {}; fix or re-export the file",
                           json.size() < bytes.size() ? " (the .glb's JSON chunk)" : "", e.what()));
  }
  if (!doc.is_object())
    fail(file, fmt::format("its glTF JSON is {}, not an object; fix or re-export the file",
                           doc.type_name()));
  if (!doc.contains("nodes") || !doc["nodes"].is_array()) return;
  const Json& nodes = doc["nodes"];
  std::vector<int64_t> parent(nodes.size(), -1);
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (!nodes[i].is_object() || !nodes[i].contains("children")) continue;
    const Json& children = nodes[i]["children"];
    if (!children.is_array()) continue;
    for (const Json& c : children) {
      if (!c.is_number_unsigned() || c.get<uint64_t>() >= nodes.size()) continue;
      const size_t k = c.get<size_t>();
      if (parent[k] >= 0 && size_t(parent[k]) != i)
        fail(file, fmt::format("nodes[{}] is a child of both nodes[{}] and nodes[{}]; glTF "
                               "requires the node hierarchy to be disjoint trees (give each "
                               "parent its own node, which may share the mesh)",
                               k, parent[k], i));
      parent[k] = int64_t(i);
    }
  }
  // Assimp also recurses once per level of the hierarchy: a chain of 100,000
  // nodes overflowed its stack (a crash). Real scenes nest a few dozen deep.
  constexpr size_t kMaxNodeDepth = 1000;
  std::vector<int64_t> depth(nodes.size(), -1);  // levels above the node, once known
  std::vector<size_t> path;
  for (size_t k = 0; k < nodes.size(); ++k) {
    path.clear();
    size_t top = k;
    while (depth[top] < 0 && parent[top] >= 0 && path.size() <= nodes.size()) {
      path.push_back(top);
      top = size_t(parent[top]);
    }
    if (path.size() > nodes.size()) return;  // a cycle: Assimp names it ("recursive reference")
    int64_t d = depth[top] < 0 ? 0 : depth[top];
    if (depth[top] < 0) depth[top] = 0;
    for (size_t j = path.size(); j-- > 0;) depth[path[j]] = ++d;
    if (size_t(d) > kMaxNodeDepth)
      fail(file, fmt::format("nodes[{}] is nested {} levels deep; lmm reads node hierarchies up "
                             "to {} levels (real scenes use a few dozen): flatten the hierarchy "
                             "in the exporter",
                             path.front(), d, kMaxNodeDepth));
  }
}

class Flattener {
 public:
  Flattener(const std::filesystem::path& file, const aiScene* s, Model& out)
      : file_(file), s_(s), out_(out) {}

  void run() {
    check_size();
    // An explicit stack: a deep hierarchy must not overflow ours.
    std::vector<std::pair<const aiNode*, glm::dmat4>> stack{
        {s_->mRootNode, to_dmat4(s_->mRootNode->mTransformation)}};
    while (!stack.empty()) {
      auto [node, world] = stack.back();
      stack.pop_back();
      ++out_.nodes;
      world_[node->mName.C_Str()] = world;
      for (unsigned i = 0; i < node->mNumMeshes; ++i) add_instance(node, world, node->mMeshes[i]);
      for (unsigned i = node->mNumChildren; i-- > 0;) {
        const aiNode* c = node->mChildren[i];
        if (c) stack.emplace_back(c, world * to_dmat4(c->mTransformation));
      }
    }
  }

  // The world transform of the node named `name` (cameras and lights are
  // attached to nodes by name in Assimp).
  const glm::dmat4* world_of(const aiString& name) const {
    auto it = world_.find(name.C_Str());
    return it == world_.end() ? nullptr : &it->second;
  }

  size_t non_triangles = 0;

 private:
  // Flattening multiplies each mesh by the nodes that place it: a small file
  // can ask for more than memory holds. Counted first, refused before any
  // allocation (the bound of docs/input-limits.md: half the usable memory).
  void check_size() const {
    uint64_t vertices = 0, faces = 0, placed = 0;
    std::vector<const aiNode*> stack{s_->mRootNode};
    while (!stack.empty()) {
      const aiNode* node = stack.back();
      stack.pop_back();
      for (unsigned i = 0; i < node->mNumMeshes; ++i) {
        if (node->mMeshes[i] >= s_->mNumMeshes || !s_->mMeshes[node->mMeshes[i]]) continue;
        const aiMesh* m = s_->mMeshes[node->mMeshes[i]];
        vertices += m->mNumVertices;
        faces += m->mNumFaces;
        ++placed;
      }
      for (unsigned i = 0; i < node->mNumChildren; ++i)
        if (node->mChildren[i]) stack.push_back(node->mChildren[i]);
    }
    // Per vertex: double position here, float in the scene; per face: its
    // triangle and material here, the triangle in the scene (fans counted as
    // one triangle: a lower bound).
    const double bytes = double(vertices) * (24 + 12) + double(faces) * (12 + 4 + 12);
    const double limit = double(usable_memory_bytes()) / 2;
    if (vertices > UINT32_MAX || bytes > limit)
      fail(file_, fmt::format("the model places {} vertices and {} faces ({} placed meshes), "
                              "{:.3g} GB once flattened, more than lmm loads ({:.3g} GB, half "
                              "the usable memory; docs/scenes-gltf.md); use fewer instances",
                              vertices, faces, placed, bytes / 1e9, limit / 1e9));
  }

  void add_instance(const aiNode* node, const glm::dmat4& world, unsigned mesh_index) {
    if (mesh_index >= s_->mNumMeshes || !s_->mMeshes[mesh_index])
      fail(file_, fmt::format("node \"{}\" refers to mesh {}, but the file has {}", node_name(node),
                              mesh_index, s_->mNumMeshes));
    const aiMesh* m = s_->mMeshes[mesh_index];
    ++out_.instances;
    MeshData& mesh = out_.mesh;
    const size_t first = mesh.positions.size();
    if (first + m->mNumVertices > UINT32_MAX)
      fail(file_, "the flattened model has more than 2^32 - 1 vertices, more than lmm indexes");
    const std::string mesh_name = m->mName.length ? fmt::format("mesh \"{}\"", m->mName.C_Str())
                                                  : fmt::format("mesh {}", mesh_index);
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const glm::dvec3 p = point(world, m->mVertices[v]);
      // Checked per vertex with its names: a NaN would reach Embree as a box.
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
            std::fabs(p.x) <= kMaxCoordinate && std::fabs(p.y) <= kMaxCoordinate &&
            std::fabs(p.z) <= kMaxCoordinate))
        check_point(
            file_, p,
            fmt::format("vertex {} of {} (placed by node \"{}\")", v, mesh_name, node_name(node)));
      mesh.positions.push_back(p);
    }
    // A mirroring transform turns the winding; flipping it back keeps closed
    // meshes counter-clockwise from outside (what glass needs).
    const bool flip = glm::determinant(glm::dmat3(world)) < 0;
    const uint32_t material = m->mMaterialIndex;
    if (material >= out_.materials.size())
      fail(file_, fmt::format("{} uses material {}, but the file has {}", mesh_name, material,
                              out_.materials.size()));
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices < 3) {
        ++non_triangles;
        continue;
      }
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= m->mNumVertices)
          fail(file_, fmt::format("face {} of {} uses vertex {}, but the mesh has {}", f, mesh_name,
                                  face.mIndices[k], m->mNumVertices));
      const uint32_t v0 = uint32_t(first) + face.mIndices[0];
      for (unsigned k = 1; k + 1 < face.mNumIndices; ++k) {
        const uint32_t a = uint32_t(first) + face.mIndices[k];
        const uint32_t b = uint32_t(first) + face.mIndices[k + 1];
        mesh.triangles.emplace_back(v0, flip ? b : a, flip ? a : b);
        mesh.triangle_material.push_back(material);
      }
    }
  }

  const std::filesystem::path& file_;
  const aiScene* s_;
  Model& out_;
  std::map<std::string, glm::dmat4> world_;
};

void read_lights(const std::filesystem::path& file, const aiScene* s, const Flattener& flat,
                 Model& out) {
  for (unsigned i = 0; i < s->mNumLights; ++i) {
    const aiLight* l = s->mLights[i];
    if (!l) continue;
    const glm::dmat4* world = flat.world_of(l->mName);
    ModelLight ml;
    ml.node = l->mName.C_Str();
    if (!world) {
      out.mesh.notes.push_back(fmt::format(
          "light {} (\"{}\") is placed by no node of the scene; it is not used", i, ml.node));
      continue;
    }
    switch (l->mType) {
      case aiLightSource_POINT:
        ml.kind = ModelLight::Kind::point;
        break;
      case aiLightSource_SPOT:
        ml.kind = ModelLight::Kind::spot;
        break;
      case aiLightSource_DIRECTIONAL:
        ml.kind = ModelLight::Kind::directional;
        break;
      default:
        out.mesh.notes.push_back(fmt::format(
            "light \"{}\" is an ambient or area light, which lmm does not have; it is not used",
            ml.node));
        continue;
    }
    ml.position = point(*world, l->mPosition);
    const glm::dvec3 d = direction(*world, l->mDirection);
    ml.colour = glm::dvec3(l->mColorDiffuse.r, l->mColorDiffuse.g, l->mColorDiffuse.b);
    for (int c = 0; c < 3; ++c)
      if (!(ml.colour[c] >= 0 && std::isfinite(ml.colour[c])))
        fail(file, fmt::format("light \"{}\": colour × intensity component {} is {}; it must be "
                               "finite and >= 0",
                               ml.node, c, ml.colour[c]));
    if (ml.kind != ModelLight::Kind::directional)
      check_point(file, ml.position, fmt::format("light \"{}\"", ml.node));
    if (ml.kind != ModelLight::Kind::point) {
      const double len = glm::length(d);
      if (!(len > 0) || !std::isfinite(len))
        fail(file, fmt::format("light \"{}\": its node transform gives it no direction", ml.node));
      ml.direction = d / len;
    }
    out.lights.push_back(ml);
  }
}

void read_camera(const std::filesystem::path& file, const aiScene* s, const Flattener& flat,
                 Model& out) {
  for (unsigned i = 0; i < s->mNumCameras; ++i) {
    const aiCamera* c = s->mCameras[i];
    const glm::dmat4* world = c ? flat.world_of(c->mName) : nullptr;
    if (!world) continue;  // a camera no node places is not in the scene
    if (!out.is_gltf) {
      out.mesh.notes.push_back(
          "the file's cameras are not used (only glTF cameras are read; other formats' camera "
          "conventions differ between Assimp's importers); the default camera frames the model");
      return;
    }
    // Assimp gives an orthographic camera a width (glTF's xmag: non-zero,
    // negative allowed) and no field of view; a perspective one with
    // yfov <= 0 has neither, and is an error below.
    if (!(c->mHorizontalFOV > 0.0f) && c->mOrthographicWidth != 0.0f) {
      out.mesh.notes.push_back(fmt::format(
          "camera {} (node \"{}\") is orthographic; lmm has only pinhole cameras, so the "
          "default camera frames the model",
          i, c->mName.C_Str()));
      return;
    }
    ModelCamera mc;
    mc.node = c->mName.C_Str();
    // glTF cameras sit at their node's origin looking down its -z, up +y. Assimp
    // 5.2.5 also copies the node's translation into mPosition, so it is not
    // added again. It stores yfov × aspectRatio as mHorizontalFOV.
    mc.eye = point(*world, aiVector3D(0, 0, 0));
    mc.forward = direction(*world, aiVector3D(0, 0, -1));
    mc.up = direction(*world, aiVector3D(0, 1, 0));
    mc.aspect = c->mAspect > 0.0f ? double(c->mAspect) : 0.0;
    const double yfov = double(c->mHorizontalFOV) / (mc.aspect > 0 ? mc.aspect : 1.0);
    mc.fov_y_deg = yfov * 180.0 / std::numbers::pi;
    const std::string what = fmt::format("camera of node \"{}\"", mc.node);
    check_point(file, mc.eye, what);
    const double fl = glm::length(mc.forward), ul = glm::length(mc.up);
    if (!(fl > 0 && ul > 0 && std::isfinite(fl) && std::isfinite(ul)) ||
        glm::length(glm::cross(mc.forward / fl, mc.up / ul)) < 1e-9)
      fail(file,
           fmt::format("{}: its node transform leaves no view direction or up direction", what));
    if (!(mc.fov_y_deg > 0 && mc.fov_y_deg < 180))
      fail(file, fmt::format("{}: yfov is {} degrees; it must be in (0, 180)", what, mc.fov_y_deg));
    mc.forward /= fl;
    mc.up /= ul;
    out.camera = mc;
    return;
  }
}

}  // namespace

bool is_model_extension(const std::filesystem::path& file) {
  const std::string ext = lower_extension(file);
  if (ext.empty() || ext == ".obj" || ext == ".off" || ext == ".ply" || ext == ".json")
    return false;
  static const Assimp::Importer probe;
  return probe.IsExtensionSupported(ext.c_str());
}

Model load_model(const std::filesystem::path& file) {
  Model out;
  const std::string ext = lower_extension(file);
  out.is_gltf = ext == ".gltf" || ext == ".glb";

  // The model file itself is vetted and read here first (the IOSystem reads
  // it again from disk; small next to the import), so that a missing file or
  // a device gets read_input_file's message, and glTF's JSON is bounded.
  const uint64_t limit = std::min<uint64_t>(usable_memory_bytes() / 2, uint64_t(1) << 40);
  const std::string bytes = read_input_file(file, "model file", limit);
  if (out.is_gltf) check_gltf_json(file, bytes);

  std::vector<std::string> log;
  LoggerScope logger(&log);
  Assimp::Importer importer;
  auto* io = new VettingIOSystem(file);  // owned by the importer
  importer.SetIOHandler(io);
  // No post-processing: the glTF importer already gives triangles, and the
  // fan split of other formats' polygons is ours (the documented rule).
  const aiScene* s = importer.ReadFile(file.string(), 0);
  if (!s) {
    std::string why = importer.GetErrorString();
    if (!io->refusal.empty()) why = io->refusal + " (" + why + ")";
    fail(file, fmt::format("{} cannot read it: {}; fix or re-export the file",
                           out.is_gltf ? "the glTF importer" : "Assimp", why));
  }
  for (const std::string& m : log)
    if (m.find("out-of-range indices") != std::string::npos)
      fail(file, fmt::format("Assimp: {} (lmm refuses such a file rather than render it with "
                             "holes; fix the indices in the exporter)",
                             strip_log_prefix(m)));
  if (!s->mRootNode) fail(file, "the file has no scene (no root node); nothing to render");

  bool textured = false;
  for (unsigned i = 0; i < s->mNumMaterials; ++i)
    out.materials.push_back(s->mMaterials[i]
                                ? map_material(file, s->mMaterials[i], i, out.is_gltf, textured)
                                : Material{});
  if (textured)
    out.mesh.notes.push_back(
        "textures are ignored: materials use their colour factors (docs/scenes-gltf.md)");
  if (out.materials.empty()) out.materials.push_back(Material{});
  out.meshes = s->mNumMeshes;
  out.mesh.material_count = uint32_t(out.materials.size());

  Flattener flat(file, s, out);
  flat.run();
  if (flat.non_triangles)
    out.mesh.notes.push_back(
        fmt::format("{} point and line primitives are ignored", flat.non_triangles));
  if (out.mesh.triangles.empty())
    fail(file, fmt::format(
                   "the file has no triangles to render ({}, {}{}); points and lines "
                   "cannot be rendered, export the surfaces",
                   count_of(out.nodes, "node", "nodes"), count_of(out.meshes, "mesh", "meshes"),
                   flat.non_triangles ? ", " + count_of(flat.non_triangles, "point or line segment",
                                                        "points or line segments")
                                      : std::string()));
  read_lights(file, s, flat, out);
  read_camera(file, s, flat, out);
  for (const std::filesystem::path& p : io->opened)
    if (p != file) out.mesh.other_files.push_back(p);
  return out;
}

}  // namespace lmm
