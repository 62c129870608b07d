// Primary rays of the pinhole camera exactly as scene-format.md defines them:
// one ray through each pixel centre, rows top to bottom. Directions are
// computed in double and rounded once; the per-column and per-row screen
// coordinates are tabulated (the same expressions, so the same bits), since
// three stages ask for every pixel's direction.
#pragma once
#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <vector>

#include "core/scene.h"

namespace lmm {

class CameraRays {
 public:
  explicit CameraRays(const Camera& c) : w_(c.width), h_(c.height), eye_(c.eye) {
    f_ = glm::normalize(c.look_at - c.eye);
    r_ = glm::normalize(glm::cross(f_, c.up));
    u_ = glm::cross(r_, f_);
    t_ = std::tan(c.fov_y_deg * M_PI / 360.0);
    xs_.resize(size_t(std::max(w_, 0))), ys_.resize(size_t(std::max(h_, 0)));
    for (int i = 0; i < w_; ++i)
      xs_[size_t(i)] = (2.0 * (i + 0.5) / w_ - 1.0) * t_ * double(w_) / double(h_);
    for (int j = 0; j < h_; ++j) ys_[size_t(j)] = (1.0 - 2.0 * (j + 0.5) / h_) * t_;
  }
  glm::vec3 origin() const { return glm::vec3(eye_); }
  glm::vec3 direction(int i, int j) const {
    return glm::vec3(glm::normalize(f_ + xs_[size_t(i)] * r_ + ys_[size_t(j)] * u_));
  }
  // Through the image point (x, y) in pixels from the top-left corner (a
  // pixel's centre is (i + 0.5, j + 0.5): the same bits as direction(i, j)).
  glm::vec3 direction_at(double x, double y) const {
    const double sx = (2.0 * x / w_ - 1.0) * t_ * double(w_) / double(h_);
    const double sy = (1.0 - 2.0 * y / h_) * t_;
    return glm::vec3(glm::normalize(f_ + sx * r_ + sy * u_));
  }

 private:
  int w_, h_;
  glm::dvec3 eye_, f_, r_, u_;
  double t_;
  std::vector<double> xs_, ys_;  // screen x of each column, y of each row
};

}  // namespace lmm
