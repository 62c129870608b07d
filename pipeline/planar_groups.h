// Which objects are planar, grouped by plane. The light mesh's segment
// packets of a 4x4 pixel block whose points all lie on one plane (a ground, a
// floor, a wall) go from nearly one point in nearly parallel directions; only
// those are traced in Embree's coherent mode (lightmesh_method.cpp has the
// measurements).
//
// An object is planar when every vertex lies within one float ulp of its
// largest coordinate of the plane of its largest triangle; planar objects
// whose vertices all lie on one group's plane (to the larger of the two
// tolerances) join that group. Only objects shaded with a light term (kd != 0)
// are grouped. Cost: one pass over the scene's triangles and vertices.
#pragma once
#include <cstdint>
#include <vector>

#include "core/scene.h"

namespace lmm {

class PlanarGroups {
 public:
  explicit PlanarGroups(const Scene& scene);
  // The object's group, -1 when it is not planar (or has kd = 0).
  int group_of(uint32_t object) const { return object < group_.size() ? group_[object] : -1; }
  int groups() const { return groups_; }

 private:
  std::vector<int> group_;  // per object
  int groups_ = 0;
};

}  // namespace lmm
