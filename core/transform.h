// Object transforms of the scene format: scale, rotate_deg (x then y then z,
// counter-clockwise, right-handed), translate and fit, applied in order, in
// double precision, to an object's vertex positions.
#pragma once
#include <glm/vec3.hpp>
#include <optional>
#include <vector>

#include "core/json_reader.h"

namespace lmm {

struct TransformOp {
  enum Kind { Scale, Rotate, Translate, Fit } kind = Scale;
  glm::dvec3 v{0.0};                 // scale factors, angles (deg) or offset
  std::optional<double> fit_height;  // fit: exactly one of height / size
  std::optional<double> fit_size;
  glm::dvec3 base_center{0.0};
};

std::vector<TransformOp> read_transform(const Json& v, const JsonAt& at);

// `at` names the transform list in errors (e.g. fitting a flat object to a height).
void apply_transform(const std::vector<TransformOp>& ops, std::vector<glm::dvec3>& pos,
                     const JsonAt& at);

// Rotation by angles in degrees about x, then y, then z. Multiples of 90
// degrees are exact, so axis-aligned scenes stay axis-aligned.
glm::dvec3 rotate_xyz_deg(glm::dvec3 p, glm::dvec3 deg);

}  // namespace lmm
