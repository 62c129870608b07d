// The light mesh (shared/paper.md §2): a uniform lattice of step h whose nodes
// store, per light, the visibility of that light from the node. Only what the
// scene needs is modelled: the lattice spans the bounds of the surfaces that
// are shaded with a light term (kd > 0), grown by r; node values live in 4x2x4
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
#include <mutex>
#include <optional>
#include <unordered_map>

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
  // grid's index would not fit, or when its nodes would lie beyond what the
  // kernels trace, and (naming `origin_what`) when the lattice point is too far
  // out for h. The user's h is h * shown (--penumbra light's finest level is
  // h / 4): messages give and suggest values of it.
  static LightMeshGrid make(glm::dvec3 lo, glm::dvec3 hi, double h, double r,
                            std::optional<glm::dvec3> lattice_point, const char* what,
                            double shown = 1.0,
                            const char* origin_what = "render.lightmesh.origin");
};

// Per-light node values, sparse, 2 bytes a node. A cell holds a code: 0 =
// unknown, 1 = claimed (being computed by some thread), 2..32767 = an entry
// of the store's palette of distinct values (exact: a scene has few distinct
// visibilities, 0, 1 and products of its kt), 32768..65535 = a 15-bit fixed
// point value, used only once the palette is full (then counted in
// quantized(); error <= 1.6e-5). Reads never lock; adding a new palette
// value takes a mutex (once per distinct value, off the hot path).
class NodeStore {
 public:
  static constexpr uint16_t kUnknown = 0, kClaimed = 1;
  // The first two palette entries, made by the constructor: the values of
  // opaque scenes, tested for without a palette read.
  static constexpr uint16_t kZero = 2, kOne = 3;

  explicit NodeStore(glm::ivec3 dims);
  ~NodeStore();
  NodeStore(const NodeStore&) = delete;
  NodeStore& operator=(const NodeStore&) = delete;

  // Code of node n: kUnknown, kClaimed, or a value code (known()).
  uint16_t state(glm::ivec3 n) const;
  static bool known(uint16_t code) { return code > kClaimed; }
  float value(uint16_t code) const;
  // Moves n from unknown to claimed; true if this call did it.
  bool claim(glm::ivec3 n);
  void set(glm::ivec3 n, float v);

  uint64_t touched() const { return touched_.load(); }
  uint64_t quantized() const { return quantized_.load(); }
  uint64_t bytes() const;

 private:
  struct Brick;
  // Palette codes are 2..32767: 32766 entries, in chunks allocated as needed.
  static constexpr uint32_t kPaletteSize = 32766;
  static constexpr int kChunk = 64, kChunks = (kPaletteSize + kChunk - 1) / kChunk;
  // Bricks are 4 x 2 x 4 nodes: flat along y (up), like the shells of nodes
  // over the ground and other horizontal surfaces that most scenes are made
  // of (measured: 7-9 B per touched node with 4x4x4 bricks, 5-7 B with these).
  static size_t brick_index(glm::ivec3 n, glm::ivec3 bd) {
    return (size_t(n.z >> 2) * bd.y + size_t(n.y >> 1)) * bd.x + size_t(n.x >> 2);
  }
  static int local_index(glm::ivec3 n) { return (n.x & 3) | ((n.y & 1) << 2) | ((n.z & 3) << 3); }
  std::atomic<uint16_t>& slot(glm::ivec3 n);
  const std::atomic<uint16_t>* find(glm::ivec3 n) const;
  uint16_t encode(float v);

  glm::ivec3 bdims_;
  std::unique_ptr<std::atomic<Brick*>[]> bricks_;
  std::atomic<uint64_t> brick_count_{0}, touched_{0}, quantized_{0};
  std::atomic<float*> palette_[kChunks];
  std::atomic<uint32_t> palette_size_{0};
  std::mutex palette_mutex_;
  std::unordered_map<uint32_t, uint16_t> palette_index_;  // float bits -> code
};

// Read per node on the hot paths of fill and shade: inline.
struct NodeStore::Brick {
  std::atomic<uint16_t> v[32];
  Brick() {
    for (auto& x : v) x.store(kUnknown, std::memory_order_relaxed);
  }
};

inline const std::atomic<uint16_t>* NodeStore::find(glm::ivec3 n) const {
  const Brick* p = bricks_[brick_index(n, bdims_)].load(std::memory_order_acquire);
  return p ? &p->v[local_index(n)] : nullptr;
}

inline uint16_t NodeStore::state(glm::ivec3 n) const {
  const std::atomic<uint16_t>* s = find(n);
  return s ? s->load(std::memory_order_acquire) : kUnknown;
}

inline float NodeStore::value(uint16_t code) const {
  if (code >= 32768) return float(code - 32768) / 32767.0f;
  const uint32_t i = uint32_t(code) - 2;
  return palette_[i / kChunk].load(std::memory_order_acquire)[i % kChunk];
}

}  // namespace lmm
