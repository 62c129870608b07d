// `--penumbra light` (scene key render.lightmesh.penumbra): the light mesh
// with an interpolation radius of its own at every shading point, sized by
// the light's radius and the distance to the light's blockers, so that a
// shadow is as soft as a spherical light of that radius makes it (method
// `area`, the reference): sharp where an occluder touches its receiver, wide
// far from it. The derivation is in docs/method.md, "Physically sized
// penumbrae".
//
// Per shading point P and light (centre c, radius R, distance d = |c - P|):
//   own ray         P's shadow ray to c (rt's, in 16-wide packets per pixel
//                   block): its transmittance, and where an opaque surface
//                   blocks it, that blocker's distance (a closest-hit ray).
//   blocker search  the nodes within s = 0.35 R of P in front of its tangent
//                   plane, on the level with 2 <= s / step < 4; a node in
//                   shadow whose blocker lies in P's cone towards the light's
//                   disk is a blocker of P at distance tau along the axis,
//                   weighted (1 - |x - P|^2 / s^2)^2; P's own blocker weighs 1.
//                   A pixel block on one smooth surface shares one search
//                   (one that is not: its clusters that are).
//                   No blocker, P's ray lit and every node searched lit:
//                   S = 1 (no segment test).
//   radius          w = R tau / (d - tau), tau the blockers' weighted mean:
//                   the penumbra's half-width at P; r = kKernel * w, at most
//                   kKernel * 8 R.
//   interpolation   rule (2) with radius r on the level of step h_L with
//                   1.6 <= r / h_L < 3.2 (the finest level below that; r < 0.75
//                   of the finest step: P's own ray, a penumbra narrower than
//                   the grid can show). Where every node of the ball holds one
//                   value, that value, with no segment test (the mean of any
//                   non-empty subset). A pixel block's points of one level
//                   are interpolated together (pipeline/penumbra_ball.cpp),
//                   each with its own set; points within kShareSegment steps
//                   of each other on one surface, in sight of each other,
//                   share their segment rays (the first one's segment to a
//                   node stands for theirs). The blocker search reads a
//                   brick's 64 nodes at once (pipeline/penumbra_lanes.h).
// S holds the cosine too (includes_cosine): the mean over the light's disk
// (32 fixed points, as method area's disk) of max(0, cos), unshadowed, times
// the interpolated visibility.
//
// Parameters: render.lightmesh.h (the finest level's step is h / kFinest;
// levels h 2^L / kFinest up to the one the widest radius needs); each light's
// radius (lights[].radius or --light-radius). r_over_h is not used.
//
// Levels: node (i, j, k) of level L is node 2^L (i, j, k) of the finest
// grid, so every query point is a node of the grid the module was given.
// Node values and blocker distances live in 4x4x4 bricks per level and
// light, computed whole on first use (a module call of up to 64 nodes): a
// node's value is a function of its brick alone, whichever thread or pixel
// asked, so the image does not depend on the thread count. Blocker distances
// come from the module (LMM_CAP_BLOCKER_DISTANCE) or, for modules without it,
// from the host's Embree rays (one closest-hit ray per shadowed node).
//
// Limits: one blocker depth per point and light (the weighted mean of those
// found): where blockers at very different depths overlap, the penumbra is
// sized by their mean. The search sees blockers off P's own ray up to about
// a third of the way to the light (nodes near P see nothing nearer the light
// than that in P's cone; farther ones only on P's own ray). Secondary hits
// (mirrors, glass) are traced breadth first and a level's hits estimated 16
// at a time (visibility_batch), sharing a search and segment rays as a pixel
// block does where they lie as close. Shared work is an approximation of
// rule (2) per point (set_shared_work(false): each point's own, for tests
// and comparisons). Radius 0: P's shadow ray, exactly `rt`'s term.
#pragma once
#include <tbb/combinable.h>

#include <array>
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
  // The finest level's step is h / kFinest (h: render.lightmesh.h), its grid
  // the one the module is given: penumbrae narrower than 2 h (contact
  // shadows) are interpolated on nodes finer than the fixed method's.
  static constexpr int kFinest = 4;
  // Points share a blocker search or segment rays only where their normals
  // lie within about 18 degrees (of their mean, or of each other).
  static constexpr float kShareCos = 0.95f;
  // Points of one level within this many of its steps of each other share
  // their segment rays (docs/benchmarks.md, "Shared work" and "The ball's
  // level": against each point's own rays the images move by 46-49 dB,
  // their PSNR against area by 0.03 dB).
  static constexpr float kShareSegment = 1.0f;

  // `base`: the finest level's grid (step h / kFinest); `module` answers node
  // visibility (and blocker distances when it can).
  PenumbraMesh(const Scene& scene, const EmbreeKernel& kernel, VisibilityModule& module,
               const LightMeshGrid& base);
  ~PenumbraMesh() override;

  void visibility(const Tracer& tracer, const SurfacePoint& sp, int depth, const uint8_t* need,
                  float* S, RayCounters& rc) const override;
  void visibility16(const Tracer& tracer, const SurfacePoint* sp, int n, const uint8_t* need,
                    float* S, RayCounters& rc) const override;
  // Reflection and refraction hits, each as visibility() gives it (its own
  // ray and search), their own rays, closest hits, interpolation and
  // cosines grouped.
  void visibility_batch(const Tracer& tracer, const SurfacePoint* sp, int n, int depth,
                        const uint8_t* need, float* S, RayCounters& rc) const override;
  bool batches_secondaries() const override { return true; }
  // Whether nearby points share blocker searches and segment rays (the
  // default); false: every point's own, the same S as visibility() gives.
  void set_shared_work(bool on) { shared_work_ = on; }
  bool includes_cosine() const override { return true; }
  float front_margin(int light) const override { return radius_[size_t(light)]; }

  // How S was found at one point for one light (tests).
  enum class Path { Point, Lit, Hard, Interpolated, Uniform, Empty };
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
  // The same with P's shadow ray to the light's centre already traced
  // (T_ray: its transmittance; NaN: trace it here).
  // `shared`: the blocker search of P's pixel block (null: P's own).
  struct Search;
  Estimate estimate(const SurfacePoint& sp, int light, float T_ray, RayCounters& rc,
                    const Search* shared = nullptr) const;
  // The blocker search around p (normal: its tangent plane's) for a light:
  // the nodes' blockers in the cone towards the light, weighted.
  struct Search {
    double tau_sum = 0, weight_sum = 0;  // the blockers' weighted distances from p
    int blockers = 0;
    bool all_lit = true;  // every node searched holds 1
  };
  Search search(glm::vec3 p, glm::vec3 normal, int light) const;

  int levels() const { return int(levels_.size()); }
  nlohmann::json stats() const;

 private:
  static constexpr int kBrickEdge = 4, kBrickNodes = 64;
  struct Brick {
    float v[kBrickNodes];  // visibility of the light (1 lit, 0 shadow, kt products)
    float t[kBrickNodes];  // distance to the first opaque blocker, INFINITY: none
    float same;            // the value every node of the brick holds, NaN if they differ
    uint64_t lit = 0;      // bit i: v[i] == 1
    uint64_t blocked = 0;  // bit i: t[i] < INFINITY
  };
  struct Level {
    LightMeshGrid grid;  // step h 2^L, origin the base grid's
    int scale = 1;       // 2^L
    glm::ivec3 bdims{0};
    std::vector<std::unique_ptr<std::atomic<Brick*>[]>> bricks;  // per light
    std::vector<float> x, y, z;  // node coordinates per axis (as the base grid places them)
  };
  // The brick holding node n of level L for light l, computed on first use.
  const Brick& brick(int L, int l, glm::ivec3 n) const {
    const Level& lv = levels_[size_t(L)];
    const glm::ivec3 b(n.x >> 2, n.y >> 2, n.z >> 2);
    const Brick* p = lv.bricks[size_t(l)][brick_slot(lv, b)].load(std::memory_order_acquire);
    return p ? *p : compute_brick(L, l, b);
  }
  static size_t brick_slot(const Level& lv, glm::ivec3 b) {
    return (size_t(b.z) * size_t(lv.bdims.y) + size_t(b.y)) * size_t(lv.bdims.x) + size_t(b.x);
  }
  const Brick& compute_brick(int L, int l, glm::ivec3 b) const;
  // The value v0 that every node of level L with lo <= n <= hi holds (all
  // bricks over that box uniform and equal), or NaN.
  float box_value(int L, int l, glm::ivec3 lo, glm::ivec3 hi) const;
  // The box of nodes of level L within r of p, clamped to the lattice.
  void ball_box(int L, glm::vec3 p, float r, glm::ivec3& lo, glm::ivec3& hi) const;
  static int local(glm::ivec3 n) { return (n.x & 3) | ((n.y & 3) << 2) | ((n.z & 3) << 4); }
  glm::vec3 position(const Level& lv, glm::ivec3 n) const {
    return {lv.x[size_t(n.x)], lv.y[size_t(n.y)], lv.z[size_t(n.z)]};
  }
  // estimate up to rule (2): true where P needs it (e.radius and e.level
  // set, T_own its own ray's value); else e is final.
  // `t_blocker`: the distance to P's own opaque blocker where T_ray is 0,
  // already traced (NaN: trace it here).
  bool prepare(const SurfacePoint& sp, int light, float T_ray, RayCounters& rc,
               const Search* shared, Estimate& e, float& T_own, float cosine = NAN,
               float t_blocker = NAN) const;
  // Rule (2) for n <= 16 points of one level (their e.level) and a light
  // (pipeline/penumbra_ball.cpp): the candidates of their balls found in one
  // pass, each tested for all n points at once; the segment rays node by
  // node, 16 to a packet. Each point's set and mean are those it has alone.
  // `share`: points close together on one surface may share their segment
  // rays (share_rays; pixel blocks and batches of secondary hits).
  void interpolate(int n, const SurfacePoint* const* sp, const float* T_own, Estimate* const* e,
                   int light, RayCounters& rc, bool share = false) const;
  // interpolate for one group whose balls lie close together, lo..hi the
  // union of their ball_box boxes. With `stream`, its segment rays are added
  // there (trace_stream traces them) instead of traced in packets.
  struct StreamRays;
  void interpolate_group(int n, const SurfacePoint* const* sp, const float* T_own,
                         Estimate* const* e, int light, RayCounters& rc, glm::ivec3 lo,
                         glm::ivec3 hi, StreamRays* stream = nullptr, bool share = false) const;
  // Clusters of the traced `lanes` (points sp, ray origins o) that share
  // segment rays: rep[k] the lane whose rays stand for lane k's (k itself
  // when alone), members[j] the lanes lane j's rays serve. near = 0: none.
  void share_rays(const SurfacePoint* const* sp, const glm::vec3* o, uint32_t lanes, float near,
                  float margin, int* rep, uint32_t* members) const;
  // The rays of `s` in one Embree stream call, then each point's mean.
  void trace_stream(StreamRays& s, RayCounters& rc) const;
  // The coarsest level whose step is at most r / ratio (0 if none).
  int level_for(float r, float ratio) const;
  float mean_cosine(const SurfacePoint& sp, int light) const;
  // S of n <= 16 points. `block`: a pixel block's primary hits, S holding
  // their own rays' values (shadow_rays16). `share`: one blocker search
  // where the points lie on one smooth surface, and segment rays shared by
  // nearby points; else every point as visibility().
  void estimate_block(const SurfacePoint* sp, int n, const uint8_t* need, float* S, RayCounters& rc,
                      bool block, bool share) const;
  // The blocker searches that the points of a block (or batch) share for
  // light l: found[of[k]] is point k's (of[k] = -1: its own). The whole
  // block shares one where it lies on one smooth surface, else clusters that
  // pass the same test.
  void share_searches(const SurfacePoint* sp, int n, int light, Search* found, int* of) const;
  // mean_cosine of n <= 16 points at once (the same bits).
  void mean_cosines(const SurfacePoint* sp, int n, int light, float* out) const;
  float point_term(const SurfacePoint& sp, int light, RayCounters& rc) const;

  const Scene& scene_;
  const EmbreeKernel& kernel_;
  VisibilityModule& module_;
  std::vector<float> radius_;
  std::vector<Level> levels_;
  std::vector<float> disk_x_, disk_y_;  // the mean cosine's points on the unit disk
  float tolerance_;
  bool host_transparency_;  // the module ignores kt: apply it here
  bool host_distances_;     // the module gives no blocker distances: trace them here
  bool shared_work_ = true;
  using PathCounts = std::array<uint64_t, 6>;  // per Path
  mutable tbb::combinable<PathCounts> paths_{[] { return PathCounts{}; }};
  mutable std::atomic<uint64_t> segment_tests_{0}, bricks_{0}, node_queries_{0},
      host_blocker_rays_{0}, search_reads_{0}, segment_tests_shared_{0}, segment_tests_streamed_{0},
      searches_{0}, share_refused_{0};
};

}  // namespace lmm
