// The light mesh (shared/paper.md §2): a uniform lattice of step h whose nodes
// store, per light, the visibility of that light from the node. Only what the
// scene needs is modelled: the lattice spans the bounds of the surfaces that
// are shaded with a light term (kd > 0), grown by r; node values live in 4x4x4
// bricks allocated on first touch, so memory follows the nodes used, not
// Nx*Ny*Nz. A brick slot is claimed with one compare-and-swap: no lock on the
// hot path.
//
// Origin: unless the scene fixes `lightmesh.origin`, the lattice passes through
// bounds_min - r + h*kPhase on every axis, with kPhase = 0.381966 (1 - 1/phi).
// Scenes are built on round coordinates (a ground at y = 0, boxes on integer
// or half-integer planes); an irrational phase keeps node layers off them, so
// no node lies on a surface by default (a node on a surface is ambiguous:
// is it in front of it or behind it?).
#pragma once
#include <atomic>
#include <cstdint>
#include <glm/vec3.hpp>
#include <memory>
#include <optional>

namespace lmm {

inline constexpr double kLatticePhase = 0.381966011250105;  // 1 - 1/golden ratio

struct LightMeshGrid {
  glm::dvec3 origin{0.0};  // position of node (0,0,0)
  double h = 1.0;
  glm::ivec3 dims{0};  // nodes per axis

  glm::dvec3 position(glm::ivec3 n) const { return origin + h * glm::dvec3(n); }
  uint64_t count() const { return uint64_t(dims.x) * uint64_t(dims.y) * uint64_t(dims.z); }

  // The lattice over [lo, hi] grown by r. `lattice_point`, if given, is a node
  // position (the lattice passes through it). Throws InputError (naming
  // `what`, e.g. "render.lightmesh.h") with the memory it would need when the
  // grid's index would not fit.
  static LightMeshGrid make(glm::dvec3 lo, glm::dvec3 hi, double h, double r,
                            std::optional<glm::dvec3> lattice_point, const char* what);
};

// Per-light node values, sparse. A value is a visibility in [0,1]; two NaN bit
// patterns mark "unknown" and "claimed" (being computed by some thread).
class NodeStore {
 public:
  static constexpr uint32_t kUnknown = 0xFFFFFFFFu;
  static constexpr uint32_t kClaimed = 0xFFFFFFFEu;

  explicit NodeStore(glm::ivec3 dims);
  ~NodeStore();
  NodeStore(const NodeStore&) = delete;
  NodeStore& operator=(const NodeStore&) = delete;

  // Raw state of node n: kUnknown, kClaimed, or the float bits of its value.
  uint32_t state(glm::ivec3 n) const;
  // Moves n from unknown to claimed; true if this call did it.
  bool claim(glm::ivec3 n);
  void set(glm::ivec3 n, float v);

  uint64_t touched() const { return touched_.load(); }
  uint64_t bytes() const;

 private:
  struct Brick;
  std::atomic<uint32_t>& slot(glm::ivec3 n);
  const std::atomic<uint32_t>* find(glm::ivec3 n) const;

  glm::ivec3 bdims_;
  std::unique_ptr<std::atomic<Brick*>[]> bricks_;
  std::atomic<uint64_t> brick_count_{0}, touched_{0};
};

}  // namespace lmm
