// Method `lmm` (shared/paper.md §2, rule (2) and formula (3)): S_l at a shaded
// point P is the mean of the stored visibilities of light l over the
// interpolation set D(P, r) = { nodes x : |P - x| < r, (n(P), x - P) > 0, the
// segment P -> x cuts no surface }. With an empty set (m = 0), S_l is the
// shadow ray of `rt`. Node visibilities come from a visibility module:
//   stage lightmesh.fill  D(P, r) of every primary hit, kept as a bit mask per
//                         pixel (a point whose candidate nodes all hold one
//                         value, 0 or 1, keeps one member: pipeline/one_value.cpp);
//                         every node any set needs, queried from the
//                         module in large batches, brick by brick, per light
//   stage shade           the masks give D again at no cost; reflection and
//                         refraction hits build D on the spot and fill the
//                         few nodes not known yet (lazily, in small batches)
// The segment test V(P, x) counts every surface, transparent ones included:
// a node behind glass is on the other side of a surface, like one behind a wall.
// A module without LMM_CAP_TRANSPARENT_OCCLUDERS ignores transparent objects;
// its lit nodes are then multiplied by the transparent objects' transmittance
// here (only in scenes that have any).
#pragma once
#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/lightmesh.h"
#include "pipeline/camera_depth.h"
#include "pipeline/candidates.h"
#include "pipeline/cube_cache.h"
#include "pipeline/local_terms.h"
#include "pipeline/peers.h"
#include "pipeline/planar_groups.h"
#include "pipeline/tiles.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"

namespace lmm {

class LightMeshMethod final : public LightVisibility {
 public:
  // `r_over_h` sets r = r_over_h * h; `secondary`: use the mesh at reflection
  // and refraction hits too (else those use shadow rays).
  LightMeshMethod(const Scene& scene, const Tracer& tracer, VisibilityModule& module,
                  const LightMeshGrid& grid, double r_over_h, bool secondary);

  // Stage lightmesh.fill for the camera's primary hits. With `share` (a
  // distributed render, pipeline/peers.h): the sets of this process's tiles,
  // and the nodes of every process's sets, batch by batch as one process
  // computes them.
  void fill(const HitBuffer& hits, const std::atomic<bool>* cancel, std::atomic<int>* tiles_done,
            FillShare* share = nullptr);

  void visibility(const Tracer& tracer, const SurfacePoint& sp, int depth, const uint8_t* need,
                  float* S, RayCounters& rc) const override;

  // S for up to 16 primary hits of a 4x4 pixel block at once: need and S are
  // [point][light]. Node values are fetched once per block, not per point.
  void visibility_block(const SurfacePoint* sp, int count, const uint8_t* need, float* S,
                        RayCounters& rc) const;

  // Formula (3) at the primary hits of one whole 4x4 pixel block, from the
  // sets the fill stage stored: the block's 16 slots (HitBuffer::index)
  // start at slot0; need[l] has bit k set where point k needs light l, and
  // S[l * 16 + k] is then written. The common case, without the copies of
  // visibility_block. false (for visibility_block to do it all) where a
  // point needing light has no stored set or an empty one (a shadow ray),
  // or a set holds a node not computed yet.
  bool primary_block(const BlockPoints& pts, size_t slot0, const uint16_t* need, float* S) const;

  // S for up to 16 points hit at recursion depth `depth`: shadow rays when
  // depth > 0 and lightmesh.secondary is off, else the light mesh.
  void visibility_at_depth(const SurfacePoint* sp, int count, int depth, const uint8_t* need,
                           float* S, RayCounters& rc) const;

  nlohmann::json stats() const;

  // Embree's stream calls for the segment rays of blocks of scattered
  // normals (Candidates::scattered), on by default; off, the same image with
  // every segment traced in 16-wide packets (for tests and benchmarks).
  void set_streams(bool on) { streams_ = on; }
  // Tests: the portable segment-packet code even where the AVX-512 one is
  // built (the same sets, bit for bit).
  void set_portable_segments(bool on) { portable_segments_ = on; }
  // The one-value rule (pipeline/one_value.cpp) for the primary hits: in the
  // fill stage (with a thread-safe module, rendering alone) and for the sets
  // built on the spot (anti-aliasing sub-samples). On by default; off, the
  // same image with every set built in full.
  void set_one_value(bool on) { one_value_ = on; }

  // Benchmarks: the segment rays of the fill stage, logged tile by tile
  // (sets built again, untimed) and replayed alone (timed): the floor of the
  // stage's ray tracing. embree_s is the replay time summed over tiles and
  // divided by `threads` (the tiles run in parallel, as in the stage).
  struct Replay {
    double embree_s = 0;
    uint64_t rays = 0;
  };
  Replay replay_fill(const HitBuffer& hits, int threads) const;
  const LightMeshGrid& grid() const { return grid_; }

  // The nodes the camera's primary hits use, per light: the union of the
  // interpolation sets of the pixels that need light l, sorted by (z, y, x).
  // Computes the sets afresh (no node values): for tests and benchmarks that
  // ask back ends about exactly the nodes a frame needs.
  std::vector<std::vector<glm::ivec3>> frame_nodes(const HitBuffer& hits) const;

  // Rule (2) at sp: writes the set as bits over the K^3 candidate cube whose
  // corner is *base; returns m. Exposed for tests.
  int interpolation_set(const SurfacePoint& sp, glm::ivec3* base, uint64_t* bits,
                        RayCounters& rc) const;
  // The same for up to 16 points at once (a 4x4 pixel block): bits and m
  // hold count sets. Packets shared across points hold nearly parallel rays.
  void interpolation_sets(const SurfacePoint* sp, int count, glm::ivec3* base, uint64_t* bits,
                          int* m, RayCounters& rc) const;
  int cube() const { return K_; }
  int words() const { return words_; }

 private:
  // Nodes within kOnPlane * h of a surface (the tolerance render() gives the
  // module too) are treated alike whichever side of it they lie on, so a node
  // layer exactly in a surface's plane gives the image of the lattice shifted
  // by a hair either way (tests/test_hard_lattice.cpp): rule (2)'s half-space
  // test drops nodes within it of P's tangent plane, and the segment P -> x
  // ignores surfaces within it of x.
  static constexpr double kOnPlane = 1e-4;

  // Rule (2) before its segment tests, for up to 16 points (a pixel block):
  // their bases and ray origins, padded to 16 lanes, and per offset bit of
  // the candidate cube the lanes whose set may hold that node (pass, the
  // calling thread's: valid until its next call of candidates()).
  static constexpr float kScatteredCos = 0.7f;
  struct Candidates {
    int count = 0;
    bool coherent = false;   // all points on one planar group
    bool scattered = false;  // normals more than kScatteredCos apart: streams
    glm::ivec3 base[16];
    alignas(64) float ox[16], oy[16], oz[16];
    CandidateLanes c;
    const uint16_t* pass = nullptr;
  };
  void candidates(const SurfacePoint* sp, int count, Candidates& cd) const;
  // The segment tests of the (lane, offset) pairs in trace[bit], 16 to an
  // Embree packet: a member's bit is set in bits (words_ per lane) and
  // counted in m. Returns the rays traced.
  uint64_t trace_segments(const Candidates& cd, const uint16_t* trace, uint64_t* bits,
                          int* m) const;
  // Its packets with the queue helpers Lanes (portable or AVX-512:
  // segment_tests.cpp).
  template <class Lanes>
  uint64_t trace_segments_with(const Candidates& cd, const uint16_t* trace, uint64_t* bits,
                               int* m) const;
  // The same rays in one call of Embree's stream API: for scattered blocks,
  // whose rays start on scattered surfaces in scattered directions.
  uint64_t trace_segments_stream(const Candidates& cd, const uint16_t* trace, uint64_t* bits,
                                 int* m) const;
  // Rule (2) for up to 16 points, as interpolation_sets, counting in counts
  // the segment rays traced and those of them in stream calls (no set
  // statistics: note_sets adds those).
  // skipped: the segment tests the one-value rule answered without a ray.
  struct SetCounts {
    uint64_t traced = 0, streamed = 0, skipped = 0;
  };
  void build_sets(const SurfacePoint* sp, int count, glm::ivec3* base, uint64_t* bits, int* m,
                  SetCounts& counts) const;
  // Adds rays traced for the block cd to counts (in streams where
  // trace_segments used them).
  void count_rays(const Candidates& cd, uint64_t rays, SetCounts& counts) const;
  // visibility_block, the one-value rule used or not.
  void block_sets(const SurfacePoint* sp, int count, const uint8_t* need, float* S, RayCounters& rc,
                  bool one_value) const;
  // Counts count sets (m: their sizes) in the statistics sets, empty_sets.
  // Only the points i of lanes (bit i), when given.
  void note_sets(const int* m, int count, uint32_t lanes = 0xFFFF) const;

  template <int W>
  bool primary_block_w(const BlockPoints& pts, size_t slot0, const uint16_t* need, float* S) const;
  glm::ivec3 base_of(glm::vec3 p) const;
  // Nodes sorted brick by brick, so that a batch's rays start close together.
  static uint64_t brick_order(glm::ivec3 n) {
    const uint64_t b = (uint64_t(n.z >> 2) << 42) | (uint64_t(n.y >> 2) << 21) | uint64_t(n.x >> 2);
    return (b << 6) | uint64_t((n.x & 3) | ((n.y & 3) << 2) | ((n.z & 3) << 4));
  }
  // The one-value rule for count points (need and S [point][light]):
  // returns the points it settled. With S, S is written for their needed
  // lights and their m is 0; without (the fill stage), each keeps the set of
  // its probe alone (m = 1, whose mean is the same S). The others get their
  // full sets in base, bits and m, as build_sets gives them; the sets are
  // counted (note_sets), the rays in counts.
  uint32_t one_value_sets(const SurfacePoint* sp, int count, const uint8_t* need, float* S,
                          glm::ivec3* base, uint64_t* bits, int* m, SetCounts& counts) const;
  // The primary hits of pixel block b that need some light: their surface
  // points, needs ([point][light]) and pixel indices; returns how many.
  int block_points(const HitBuffer& hits, const Tile& b, SurfacePoint* sp, uint8_t* needs,
                   size_t* px) const;
  glm::ivec3 node_of(glm::ivec3 base, int bit) const;
  // The distinct bases of the points with a set (m[i] != 0): gbase[g], and
  // each such point's group[i]; returns how many. Points that share a base
  // share their candidate cube.
  static int base_groups(const glm::ivec3* base, const int* m, int count, glm::ivec3* gbase,
                         int* group);
  glm::vec3 node_position(glm::ivec3 n) const { return glm::vec3(grid_.position(n)); }
  // Calls fn(node) for each node in the union of the block's sets of the
  // points with need[i * need_stride] set: once per distinct base that has
  // it (fn must tolerate repeats; the claims in fill do).
  template <class Fn>
  void for_each_block_node(const glm::ivec3* base, const uint64_t* bits, const int* m,
                           const uint8_t* need, size_t need_stride, int count, Fn&& fn) const;
  // fill with a FillShare (pipeline/fill_share.cpp): every process's claimed
  // nodes of a light (to be sorted and made unique), and the values of the
  // batches other processes computed, stored.
  std::vector<glm::ivec3> share_claims(FillShare& share, const std::vector<glm::ivec3>& mine) const;
  void share_values(FillShare& share, int l, const std::vector<glm::ivec3>& nodes, size_t batch,
                    int64_t first_batch) const;
  // Computes and stores the listed nodes of light l (a batch to the module).
  void compute_nodes(int l, const std::vector<glm::ivec3>& nodes) const;
  // Means over the sets of count points (m[i] = 0: skipped) for the needed
  // lights, need and S being [point][light]; fills unknown nodes lazily.
  void average_block(const glm::ivec3* base, const uint64_t* const* bits, const int* m, int count,
                     const uint8_t* need, float* S) const;
  // For light l and ng bases (gbase), the values of the cube nodes in want
  // ([group][word] masks): what the cube cache does not know is looked up in
  // the node store, and the nodes not computed yet are computed here, in one
  // batch. known (may be null), ones and other get each group's masks
  // ([group][word], copies: another group's base may share a cache slot).
  void cube_values(int l, const glm::ivec3* gbase, int ng, const uint64_t* want, CubeCache& cache,
                   uint64_t* known, uint64_t* ones, uint64_t* other) const;
  // The same for light l alone, the points grouped by base (base_groups):
  // nodes of the sets not computed yet are computed here, in one batch.
  void average_light(int l, const int* group, const glm::ivec3* gbase, int ng,
                     const uint64_t* const* bits, const int* m, int count, const uint8_t* need,
                     float* S, CubeCache& cache) const;

  const Scene& scene_;
  const Tracer& tracer_;
  VisibilityModule& module_;
  LightMeshGrid grid_;
  double r_;
  bool secondary_;
  int K_;                                           // candidate cube edge: floor(2r/h) + 1
  std::vector<glm::ivec3> offsets_;                 // bit -> offset in the candidate cube
  std::vector<float> node_x_, node_y_, node_z_;     // node coordinates per axis
  int words_;                                       // 64-bit words of one set's bit mask
  bool host_transparency_;                          // the module ignores kt: apply it here
  std::vector<std::unique_ptr<NodeStore>> stores_;  // one per light
  PlanarGroups planar_;                             // blocks on one plane get coherent packets
  bool streams_ = true;                             // see set_streams
  bool portable_segments_ = false;                  // see set_portable_segments
  bool one_value_ = true;                           // see set_one_value
  bool fill_one_value_ = false;                     // the last fill used it
  // Per pixel, words_ each; read only where mask_valid_ is set.
  std::vector<uint64_t, UninitHugePageAllocator<uint64_t>> masks_;
  std::vector<uint8_t, HugePageAllocator<uint8_t>> mask_valid_;
  mutable std::atomic<uint64_t> node_queries_{0}, segment_tests_{0}, empty_sets_{0}, sets_{0};
  mutable std::atomic<uint64_t> lazy_nodes_{0}, one_value_sets_{0};
  // The fill stage's segment rays, and those of them in stream calls.
  mutable std::atomic<uint64_t> fill_traced_{0}, fill_streamed_{0};
  // The segment tests the one-value rule answered without a ray, in the fill
  // stage and in all.
  mutable std::atomic<uint64_t> fill_skipped_{0}, skipped_{0};
  // Process-unique, never 0: keys this mesh's per-thread CubeCache.
  static inline std::atomic<uint64_t> next_id_{0};
  uint64_t id_;
};

// The lattice for a scene: over the bounds of the objects with kd != 0.
// `what` and `origin_what` name h and the origin in errors (the option or the
// scene's key); the user's h is h * shown (LightMeshGrid::make).
LightMeshGrid lightmesh_grid_for(const Scene& scene, double h, double r,
                                 const std::string& what = "render.lightmesh.h", double shown = 1.0,
                                 const std::string& origin_what = "render.lightmesh.origin");

}  // namespace lmm
