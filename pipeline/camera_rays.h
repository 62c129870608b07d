// Primary rays of the pinhole camera exactly as scene-format.md defines them:
// one ray through each pixel centre, rows top to bottom. Directions are
// computed in double and rounded once.
#pragma once
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "core/scene.h"

namespace lmm {

class CameraRays {
 public:
  explicit CameraRays(const Camera& c) : w_(c.width), h_(c.height), eye_(c.eye) {
    f_ = glm::normalize(c.look_at - c.eye);
    r_ = glm::normalize(glm::cross(f_, c.up));
    u_ = glm::cross(r_, f_);
    t_ = std::tan(c.fov_y_deg * M_PI / 360.0);
  }
  glm::vec3 origin() const { return glm::vec3(eye_); }
  glm::vec3 direction(int i, int j) const {
    double x = (2.0 * (i + 0.5) / w_ - 1.0) * t_ * double(w_) / double(h_);
    double y = (1.0 - 2.0 * (j + 0.5) / h_) * t_;
    return glm::vec3(glm::normalize(f_ + x * r_ + y * u_));
  }

 private:
  int w_, h_;
  glm::dvec3 eye_, f_, r_, u_;
  double t_;
};

}  // namespace lmm
