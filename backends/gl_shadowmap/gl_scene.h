// The scene on the GL side: every object's triangles merged into one vertex
// and one index buffer (opaque objects first, so a shadow pass draws a prefix
// and skips kt > 0 objects), uploaded relative to a chosen origin.
//
// Positions are kept in double on the CPU. A pass that looks from a point O
// (a light, the camera eye) uploads float(p - O) computed in double, so what
// the GPU sees is small numbers near its eye whatever the scene's distance
// from the world origin (1e5 away costs nothing): float rounding is relative
// to |p - O|, not to |p|.
#pragma once
#include <epoxy/gl.h>

#include <cstdint>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

#include "backends/lmm_module.h"

namespace lmm::gl {

struct SceneGeometry {
  std::vector<glm::dvec3> positions;  // merged vertices
  std::vector<uint32_t> indices;      // 3 per triangle: opaque objects first
  uint32_t opaque_triangles = 0;
  std::vector<uint32_t> tri_object, tri_prim;  // merged triangle -> (object, triangle)
  std::vector<glm::dvec3> lights;
  double tolerance = 0.0;
  double radius = 1.0;  // half the diagonal of the scene's bounding box (for the near plane)
  glm::dvec3 centre{0.0};
  uint32_t triangle_count() const { return uint32_t(indices.size() / 3); }

  // From the contract's description; returns "" or what is wrong.
  static std::string build(const lmm_scene_desc& s, SceneGeometry* out);
};

// GL buffers of one SceneGeometry in one context (the context must be current).
class GlGeometry {
 public:
  explicit GlGeometry(const SceneGeometry& g);
  ~GlGeometry();
  GlGeometry(const GlGeometry&) = delete;
  GlGeometry& operator=(const GlGeometry&) = delete;
  // Makes float(p - origin) the vertex buffer of vao() (and returns it),
  // uploading it unless it is one of the last kKeep origins used (each
  // light's and the camera's buffers stay on the GPU); *upload_s gets the
  // seconds spent (0 when kept).
  GLuint use_origin(glm::dvec3 origin, double* upload_s);
  GLuint vao() const { return vao_; }

 private:
  static constexpr size_t kKeep = 8;
  struct Kept {
    glm::dvec3 origin;
    GLuint vbo;
    uint64_t used;
  };
  const SceneGeometry& g_;
  GLuint vao_ = 0, ebo_ = 0;
  std::vector<Kept> kept_;
  uint64_t clock_ = 0;
  std::vector<float> scratch_;
};

}  // namespace lmm::gl
