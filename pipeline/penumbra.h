// `--penumbra light` (scene key render.lightmesh.penumbra): the light mesh
// with an interpolation radius of its own at every shading point, sized by
// the light's radius and the distance to the light's blockers, so that a
// shadow is as soft as a spherical light of that radius makes it (method
// `area`, the reference): sharp where an occluder touches its receiver, wide
// far from it. The derivation is in docs/method.md, "Physically sized
// penumbrae".
//
// Per shading point P and light (centre c, radius R, distance d = |c - P|):
//   blocker search  the nodes within s = R/2 of P (in front of P's tangent
//                   plane) on the level whose step suits s; a node in shadow
//                   whose blocker lies in P's cone towards the light's disk
//                   is a blocker of P, at distance tau along the axis; P's own
//                   ray to c is one more. No blocker: P is lit (S = 1, no
//                   segment test); P's ray and every searched node in
//                   shadow: S = 0 (umbra, no segment test).
//   radius          w = R tau / (d - tau) (the penumbra's half-width at P,
//                   tau the blockers' mean distance), r = kKernel * w.
//   interpolation   rule (2) with radius r on the level of step h 2^L with
//                   2 <= r / (h 2^L) < 4 (level 0 below that; r < 0.75 h:
//                   P's own shadow ray, the penumbra being narrower than the
//                   grid can show).
// S holds the cosine too (includes_cosine): the mean over the light's disk
// of max(0, cos), unshadowed, times the interpolated visibility.
//
// Levels: node (i, j, k) of level L is node 2^L (i, j, k) of the base grid
// (step h, the scene's render.lightmesh.h), so every query point is a node
// of the grid the module was given. Node values and blocker distances live
// in 4x4x4 bricks per level and light, computed whole on first use: a node's
// value is a function of its brick alone, whichever thread or pixel asked,
// so the image does not depend on the thread count. Blocker distances come
// from the module (LMM_CAP_BLOCKER_DISTANCE) or, for modules without it,
// from the host's Embree rays (one closest-hit ray per shadowed node).
//
// Limits: one blocker depth per point and light (the mean of those found):
// where blockers at very different depths overlap, the penumbra is sized by
// their mean. The search sees blockers up to the middle of the way to the
// light off P's own ray (farther ones only on it). Radius 0: P's shadow ray,
// exactly `rt`'s term.
#pragma once
#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/lightmesh.h"
#include "core/scene.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"

namespace lmm {

class PenumbraMesh final : public LightVisibility {
 public:
  // The ratio of the interpolation radius to the penumbra's half-width
  // (docs/method.md: a ball's kernel against a disk's, equal second moments).
  static constexpr float kKernel = 1.12f;

  // `base`: the scene's light-mesh grid (step h); `module` answers node
  // visibility (and blocker distances when it can).
  PenumbraMesh(const Scene& scene, const EmbreeKernel& kernel, VisibilityModule& module,
               const LightMeshGrid& base);
  ~PenumbraMesh() override;

  void visibility(const Tracer& tracer, const SurfacePoint& sp, int depth, const uint8_t* need,
                  float* S, RayCounters& rc) const override;
  bool includes_cosine() const override { return true; }
  float front_margin(int light) const override { return radius_[size_t(light)]; }

  // How S was found at one point for one light (tests).
  enum class Path { Point, Lit, Umbra, Hard, Interpolated, Empty };
  struct Estimate {
    Path path = Path::Point;
    float radius = 0;      // the interpolation radius r (0 unless interpolated)
    float tau = 0;         // the blockers' mean distance from P (0: none)
    int blockers = 0;      // blockers found by the search (P's own ray included)
    int level = -1;        // the level interpolated on
    int nodes = 0;         // the interpolation set's size m
    float visibility = 0;  // S before the cosine
    float cosine = 0;      // the disk's mean cosine
  };
  Estimate estimate(const SurfacePoint& sp, int light, RayCounters& rc) const;

  int levels() const { return int(levels_.size()); }
  double level_step(int L) const { return levels_[size_t(L)].grid.h; }
  nlohmann::json stats() const;

 private:
  static constexpr int kBrickEdge = 4, kBrickNodes = 64;
  struct Brick {
    float v[kBrickNodes];  // visibility of the light (1 lit, 0 shadow, kt products)
    float t[kBrickNodes];  // distance to the first opaque blocker, INFINITY: none
  };
  struct Level {
    LightMeshGrid grid;  // step h 2^L, origin the base grid's
    int scale = 1;       // 2^L
    glm::ivec3 bdims{0};
    std::vector<std::unique_ptr<std::atomic<Brick*>[]>> bricks;  // per light
  };
  // The brick holding node n of level L for light l, computed on first use.
  const Brick& brick(int L, int l, glm::ivec3 n) const;
  static int local(glm::ivec3 n) { return (n.x & 3) | ((n.y & 3) << 2) | ((n.z & 3) << 4); }
  glm::vec3 position(const Level& lv, glm::ivec3 n) const;
  // The coarsest level whose step is at most r / ratio (0 if none).
  int level_for(float r, float ratio) const;
  float mean_cosine(const SurfacePoint& sp, int light) const;
  float point_term(const SurfacePoint& sp, int light, RayCounters& rc) const;

  const Scene& scene_;
  const EmbreeKernel& kernel_;
  VisibilityModule& module_;
  std::vector<float> radius_;
  std::vector<Level> levels_;
  float tolerance_;
  bool host_transparency_;  // the module ignores kt: apply it here
  bool host_distances_;     // the module gives no blocker distances: trace them here
  mutable std::atomic<uint64_t> lit_{0}, umbra_{0}, hard_{0}, interpolated_{0}, empty_{0};
  mutable std::atomic<uint64_t> segment_tests_{0}, bricks_{0}, node_queries_{0},
      host_blocker_rays_{0}, search_reads_{0};
};

}  // namespace lmm
