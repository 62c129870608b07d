// The most rays one pixel's Whitted tree can have: every hit may be on any of
// the scene's materials, a branch ends at max_depth or where its weight (the
// product of ks, largest channel, and kt along it) falls below
// kMinRayWeight (core/input_limits.h, pipeline/ray_weight.h).
#pragma once
#include <vector>

#include "core/scene.h"

namespace lmm {

// An upper bound (weights are rounded up to 1/16 of an octave), as a double:
// it can exceed any integer type.
double worst_ray_tree(const std::vector<Material>& materials, int max_depth);

// The bound a scene may reach: beyond it the loader refuses max_depth.
inline constexpr double kMaxRayTree = double(1 << 24);

}  // namespace lmm
