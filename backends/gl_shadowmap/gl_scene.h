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
#include <string>
#include <glm/vec3.hpp>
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
  // Uploads float(p - origin) unless that origin is already there; returns
  // the seconds spent (0 when cached).
  double use_origin(glm::dvec3 origin);
  GLuint vao() const { return vao_; }

 private:
  const SceneGeometry& g_;
  GLuint vao_ = 0, vbo_ = 0, ebo_ = 0;
  bool have_origin_ = false;
  glm::dvec3 origin_{0.0};
  std::vector<float> scratch_;
};

}  // namespace lmm::gl
