// The weight of a ray-tree branch: the product of the coefficients along its
// path (ks by its largest channel, kt), which bounds its share of the pixel.
// Renderers stop a branch below kMinRayWeight (core/input_limits.h) as well as
// at max_depth, so that max_depth 64 through glass does not grow 2^64 rays.
#pragma once
#include <algorithm>

#include "core/input_limits.h"
#include "core/scene.h"

namespace lmm {

inline float reflect_weight(float parent, const Material& m) {
  return parent * std::max({m.ks.x, m.ks.y, m.ks.z});
}
inline float refract_weight(float parent, const Material& m) {
  return parent * m.kt;
}

}  // namespace lmm
