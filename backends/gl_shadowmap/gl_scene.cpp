// Merged scene buffers (see gl_scene.h).
#include "backends/gl_shadowmap/gl_scene.h"

#include <chrono>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <string>

#include "backends/gl_shadowmap/gl_program.h"

namespace lmm::gl {

std::string SceneGeometry::build(const lmm_scene_desc& s, SceneGeometry* out) {
  SceneGeometry& g = *out;
  g = SceneGeometry{};
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
  std::vector<uint32_t> base(s.object_count);
  for (uint32_t i = 0; i < s.object_count; ++i) {
    const lmm_object_desc& o = s.objects[i];
    if ((o.vertex_count && !o.positions) || (o.triangle_count && !o.indices))
      return "object " + std::to_string(i) + " has a null array";
    base[i] = uint32_t(g.positions.size());
    for (uint32_t v = 0; v < o.vertex_count; ++v) {
      glm::dvec3 p(o.positions[3 * v], o.positions[3 * v + 1], o.positions[3 * v + 2]);
      g.positions.push_back(p);
      lo = glm::min(lo, p), hi = glm::max(hi, p);
    }
    for (uint32_t k = 0; k < 3 * o.triangle_count; ++k)
      if (o.indices[k] >= o.vertex_count)
        return "object " + std::to_string(i) + " triangle " + std::to_string(k / 3) +
               " has a vertex index out of range";
  }
  // Opaque objects first, then the transparent ones (camera passes only).
  for (int pass = 0; pass < 2; ++pass)
    for (uint32_t i = 0; i < s.object_count; ++i) {
      const lmm_object_desc& o = s.objects[i];
      if ((o.kt > 0.0f) != (pass == 1)) continue;
      for (uint32_t t = 0; t < o.triangle_count; ++t) {
        for (int j = 0; j < 3; ++j) g.indices.push_back(base[i] + o.indices[3 * t + j]);
        g.tri_object.push_back(i), g.tri_prim.push_back(t);
      }
      if (pass == 0) g.opaque_triangles += o.triangle_count;
    }
  for (uint32_t l = 0; l < s.light_count; ++l)
    g.lights.push_back(
        {s.light_positions[3 * l], s.light_positions[3 * l + 1], s.light_positions[3 * l + 2]});
  g.tolerance = std::max(0.0, double(s.tolerance));
  if (lo.x <= hi.x) {
    g.centre = 0.5 * (lo + hi);
    g.radius = std::max(0.5 * glm::length(hi - lo), 1e-30);
  }
  return "";
}

GlGeometry::GlGeometry(const SceneGeometry& g) : g_(g) {
  glCreateVertexArrays(1, &vao_);
  glCreateBuffers(1, &ebo_);
  glNamedBufferData(ebo_, GLsizeiptr(std::max<size_t>(g.indices.size(), 1) * sizeof(uint32_t)),
                    g.indices.empty() ? nullptr : g.indices.data(), GL_STATIC_DRAW);
  glVertexArrayAttribFormat(vao_, 0, 3, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(vao_, 0, 0);
  glEnableVertexArrayAttrib(vao_, 0);
  glVertexArrayElementBuffer(vao_, ebo_);
  check_gl("gl-shadowmap: scene buffers");
}

GlGeometry::~GlGeometry() {
  for (const Kept& k : kept_) glDeleteBuffers(1, &k.vbo);
  glDeleteVertexArrays(1, &vao_);
  glDeleteBuffers(1, &ebo_);
}

GLuint GlGeometry::use_origin(glm::dvec3 origin, double* upload_s) {
  *upload_s = 0.0;
  ++clock_;
  for (Kept& k : kept_)
    if (k.origin == origin) {
      k.used = clock_;
      glVertexArrayVertexBuffer(vao_, 0, k.vbo, 0, 3 * sizeof(float));
      return k.vbo;
    }
  auto t0 = std::chrono::steady_clock::now();
  GLuint vbo = 0;
  if (kept_.size() < kKeep) {
    glCreateBuffers(1, &vbo);
    glNamedBufferData(vbo, GLsizeiptr(std::max<size_t>(g_.positions.size(), 1) * 3 * sizeof(float)),
                      nullptr, GL_STATIC_DRAW);
    kept_.push_back({origin, vbo, clock_});
  } else {  // reuse the least recently used buffer
    Kept* old = &kept_[0];
    for (Kept& k : kept_)
      if (k.used < old->used) old = &k;
    *old = {origin, old->vbo, clock_};
    vbo = old->vbo;
  }
  scratch_.resize(g_.positions.size() * 3);
  for (size_t i = 0; i < g_.positions.size(); ++i) {
    const glm::dvec3 d = g_.positions[i] - origin;  // in double, rounded once
    scratch_[3 * i] = float(d.x), scratch_[3 * i + 1] = float(d.y),
                 scratch_[3 * i + 2] = float(d.z);
  }
  if (!scratch_.empty())
    glNamedBufferSubData(vbo, 0, GLsizeiptr(scratch_.size() * sizeof(float)), scratch_.data());
  glVertexArrayVertexBuffer(vao_, 0, vbo, 0, 3 * sizeof(float));
  *upload_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return vbo;
}

}  // namespace lmm::gl
