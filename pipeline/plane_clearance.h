// Segment tests V(P, x) answered without a ray, for points on planar objects.
//
// Most segment tests of a frame start on large planar surfaces (a ground, a
// floor, walls) and cross empty space. Take a group g of coplanar objects and
// a node x strictly in front of their plane; let rho_g(x) be the distance from
// x to the nearest triangle of any object not in g. A segment from a ray
// origin O in front of the plane with |O - x| < rho_g(x) lies in the open ball
// of that radius around x (a ball is convex) and on one side of the plane: it
// cuts no surface, which is what the ray would have found, for one comparison.
//
// rho_g is computed with Embree point queries (exact point-triangle distances
// in double), lazily, brick by brick of 4^3 nodes, the first time a block of
// points on g needs it, then kept; a brick is claimed with one compare-and-swap
// (a thread finding it claimed by another traces rays for that block instead
// of waiting). Stored as (rho - margin)^2, margin = kOnPlane * h plus 64 ulps of
// the lattice's largest coordinate: the float ray would need errors far larger
// than that to disagree.
//
// Limits: an object is planar when every vertex lies within one float ulp of
// its largest coordinate of the plane of its largest triangle (others get
// rays, as before). A group's values are a dense array over the nodes within
// r of its bounds (pages are touched only where bricks are computed); groups
// whose box exceeds kMaxNodes nodes are left out.
#pragma once
#include <atomic>
#include <cstdint>
#include <glm/vec3.hpp>
#include <memory>
#include <vector>

#include "core/lightmesh.h"
#include "core/scene.h"

namespace lmm {

class EmbreeKernel;

class PlaneClearance {
 public:
  static constexpr uint64_t kMaxNodes = uint64_t(64) << 20;

  // `on_plane`: nodes within on_plane of a group's plane are never answered
  // here (rule (2)'s own tolerance, kOnPlane * h).
  PlaneClearance(const Scene& scene, const EmbreeKernel& kernel, const LightMeshGrid& grid,
                 double r, double on_plane);
  ~PlaneClearance();

  // The group of an object, -1 when it is not planar or its group was left out.
  int group_of(uint32_t object) const { return object < group_.size() ? group_[object] : -1; }
  int groups() const { return int(groups_.size()); }

  // One group's values, dense over its node box.
  struct View {
    glm::ivec3 lo{0}, dims{0};    // the box: nodes lo .. lo + dims - 1
    const float* rho2 = nullptr;  // (rho - margin)^2 where computed and > 0, else -1
    glm::vec3 n{0.0f};            // unit plane normal: the plane is n . x = d
    float d = 0.0f;
    float front = 0.0f;  // n . x - d must exceed this (times P's side) for a shortcut
  };
  const View& view(int g) const { return views_[size_t(g)]; }

  // Makes rho_g known at every node of [lo, hi] inside the group's box
  // (computing the bricks no thread has claimed yet); false when another thread
  // is still computing one of them (the caller then traces rays).
  bool prepare(int g, glm::ivec3 lo, glm::ivec3 hi) const;

  uint64_t nodes_computed() const { return computed_.load(std::memory_order_relaxed); }
  uint64_t bytes() const;  // the bricks computed, at 4 bytes a node

 private:
  struct Group;
  void compute_brick(int g, glm::ivec3 brick) const;

  const Scene& scene_;
  const EmbreeKernel& kernel_;
  LightMeshGrid grid_;
  double r_, margin_;
  std::vector<int> group_;  // per object
  std::vector<std::unique_ptr<Group>> groups_;
  std::vector<View> views_;
  mutable std::atomic<uint64_t> computed_{0};
};

}  // namespace lmm
