// Light-mesh lattice and sparse node storage (see lightmesh.h).
#include "core/lightmesh.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/input_limits.h"

namespace lmm {

namespace {
// The brick index alone may not exceed this (per light); beyond it the grid is
// refused with a message instead of running out of memory.
constexpr uint64_t kMaxIndexBytes = uint64_t(1) << 30;

// Bytes of the brick index (4 x 2 x 4 nodes a brick, 8 bytes a brick) of the
// grid over [lo, hi] (already grown by r), as NodeStore lays it out.
double index_bytes_for(glm::dvec3 lo, glm::dvec3 hi, double h) {
  double bricks = 1.0;
  const double per[3] = {4.0, 2.0, 4.0};
  for (int a = 0; a < 3; ++a) bricks *= std::ceil((std::floor((hi[a] - lo[a]) / h) + 3.0) / per[a]);
  return bricks * 8.0;
}
}  // namespace

LightMeshGrid LightMeshGrid::make(glm::dvec3 lo, glm::dvec3 hi, double h, double r,
                                  std::optional<glm::dvec3> lattice_point, const char* what,
                                  double shown, const char* origin_what) {
  LightMeshGrid g;
  g.h = h;
  lo -= glm::dvec3(r), hi += glm::dvec3(r);
  const glm::dvec3 phase = lattice_point ? *lattice_point : lo + h * glm::dvec3(kLatticePhase);
  if (lattice_point) {
    // The lattice is moved from the given node to the scene in double; far
    // away, double's spacing there decides where the nodes land, not h.
    const double far = std::max({std::fabs(phase.x), std::fabs(phase.y), std::fabs(phase.z)});
    const double spacing = std::nextafter(far, INFINITY) - far;
    if (spacing > h * 1e-6)
      throw InputError(fmt::format(
          "{} [{:g}, {:g}, {:g}]: too far from the origin for h = {:g}{} (double's spacing "
          "there, {:.2g}, exceeds {:g}/1e6, so the lattice through it is undefined); give a node "
          "within {:.3g} units of the origin (the lattice repeats every h), or leave it out",
          origin_what, phase.x, phase.y, phase.z, h * shown,
          shown == 1.0 ? "" : fmt::format(" (--penumbra light: its finest step is {:g})", h),
          spacing, h, h * 1e-6 * std::ldexp(1.0, 52)));
  }
  double nodes = 1.0;
  for (int a = 0; a < 3; ++a) {
    double first = std::floor((lo[a] - phase[a]) / h);
    g.origin[a] = phase[a] + first * h;
    double n = std::floor((hi[a] - g.origin[a]) / h) + 2.0;  // +1 inclusive, +1 for rounding
    if (!(n >= 1.0) || n > 2e9) n = 2e9;
    g.dims[a] = int(std::min(n, 2e9));
    nodes *= n;
  }
  // Node rays start at nodes: a huge h puts them where float rays are not
  // finite any more (Embree asserts). The scene lies within kMaxCoordinate;
  // its nodes, r and a step or two beyond it, may reach twice as far.
  double reach = 0.0;
  for (int a = 0; a < 3; ++a)
    reach = std::max(
        {reach, std::fabs(g.origin[a]), std::fabs(g.origin[a] + double(g.dims[a] - 1) * h)});
  if (!(reach <= 2.0 * kMaxCoordinate))
    throw InputError(fmt::format(
        "{} = {:g}: the light mesh's nodes would lie up to {:.3g} units from the origin, beyond "
        "what lmm traces (2e12: the scene's coordinates, at most 1e12, plus the mesh's reach; "
        "docs/input-limits.md); use a smaller h (at most {:.3g})",
        what, h * shown, reach, kMaxCoordinate / (r / h + 2.0) * shown));
  // Bricks as NodeStore lays them out (4 x 2 x 4 nodes), cells of 2 bytes.
  const double bricks =
      std::ceil(g.dims.x / 4.0) * std::ceil(g.dims.y / 2.0) * std::ceil(g.dims.z / 4.0);
  const double index_bytes = bricks * 8.0;
  if (!(index_bytes <= double(kMaxIndexBytes)) || !std::isfinite(nodes)) {
    // The smallest h (to 1%) whose grid fits, r growing with it at the same
    // r/h: doubled until it fits, then bisected; rounded up to 3 digits, as
    // printed, so that the suggestion itself is accepted.
    const glm::dvec3 lo0 = lo + glm::dvec3(r), hi0 = hi - glm::dvec3(r);
    const auto fits = [&](double hh) {
      const glm::dvec3 rr(r / h * hh);
      return index_bytes_for(lo0 - rr, hi0 + rr, hh) <= double(kMaxIndexBytes);
    };
    double h_hi = h;
    while (!fits(h_hi) && h_hi < 1e300) h_hi *= 2.0;
    double h_lo = h_hi / 2.0;
    for (int i = 0; i < 60; ++i) {
      const double mid = std::sqrt(h_lo * h_hi);
      (fits(mid) ? h_hi : h_lo) = mid;
    }
    const double unit = std::pow(10.0, std::floor(std::log10(h_hi * shown * 1.01)) - 2.0);
    const double h2 = std::ceil(h_hi * shown * 1.01 / unit) * unit;
    throw InputError(fmt::format(
        "{} = {}: the light mesh over the shaded surfaces ({:.4g} x {:.4g} x {:.4g} units) would "
        "have {:.3g} nodes; its brick index alone would need {:.3g} GiB per light (and {:.3g} GiB "
        "if every node were used). Use a larger h (e.g. {:.3g}).",
        what, h * shown, hi.x - lo.x, hi.y - lo.y, hi.z - lo.z, nodes, index_bytes / (1 << 30),
        nodes * 2.0 / (1 << 30), h2));
  }
  return g;
}

NodeStore::NodeStore(glm::ivec3 dims)
    : bdims_((dims.x + 3) / 4, (dims.y + 1) / 2, (dims.z + 3) / 4),
      bricks_(new std::atomic<Brick*>[size_t(bdims_.x) * bdims_.y * bdims_.z]) {
  const size_t n = size_t(bdims_.x) * bdims_.y * bdims_.z;
  for (size_t i = 0; i < n; ++i) bricks_[i].store(nullptr, std::memory_order_relaxed);
  for (auto& c : palette_) c.store(nullptr, std::memory_order_relaxed);
  encode(0.0f), encode(1.0f);  // kZero and kOne
}

NodeStore::~NodeStore() {
  const size_t n = size_t(bdims_.x) * bdims_.y * bdims_.z;
  for (size_t i = 0; i < n; ++i) delete bricks_[i].load();
  for (auto& c : palette_) delete[] c.load();
}

uint64_t NodeStore::bytes() const {
  const uint64_t chunks = (palette_size_.load() + kChunk - 1) / kChunk;
  return brick_count_.load() * sizeof(Brick) +
         uint64_t(bdims_.x) * bdims_.y * bdims_.z * sizeof(std::atomic<Brick*>) +
         chunks * kChunk * sizeof(float);
}

std::atomic<uint16_t>& NodeStore::slot(glm::ivec3 n) {
  std::atomic<Brick*>& b = bricks_[brick_index(n, bdims_)];
  Brick* p = b.load(std::memory_order_acquire);
  if (!p) {
    // First touch: whoever wins the CAS installs its brick; losers free theirs.
    auto* fresh = new Brick();
    if (b.compare_exchange_strong(p, fresh, std::memory_order_acq_rel)) {
      p = fresh;
      brick_count_.fetch_add(1, std::memory_order_relaxed);
    } else {
      delete fresh;
    }
  }
  return p->v[local_index(n)];
}

uint16_t NodeStore::encode(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  std::lock_guard<std::mutex> lock(palette_mutex_);
  auto it = palette_index_.find(bits);
  if (it != palette_index_.end()) return it->second;
  const uint32_t i = palette_size_.load(std::memory_order_relaxed);
  if (i >= kPaletteSize) {  // palette full: fixed point from now on
    quantized_.fetch_add(1, std::memory_order_relaxed);
    return uint16_t(32768 + std::lround(std::clamp(v, 0.0f, 1.0f) * 32767.0f));
  }
  float* chunk = palette_[i / kChunk].load(std::memory_order_relaxed);
  if (!chunk) {
    chunk = new float[kChunk];
    palette_[i / kChunk].store(chunk, std::memory_order_release);
  }
  chunk[i % kChunk] = v;
  palette_size_.store(i + 1, std::memory_order_release);
  const uint16_t code = uint16_t(i + 2);
  palette_index_.emplace(bits, code);
  return code;
}

bool NodeStore::claim(glm::ivec3 n) {
  std::atomic<uint16_t>& s = slot(n);
  // Most claims find the node already claimed or known: a plain load first
  // keeps the cache line shared instead of bouncing it between cores.
  uint16_t expected = s.load(std::memory_order_relaxed);
  if (expected != kUnknown) return false;
  return s.compare_exchange_strong(expected, kClaimed, std::memory_order_acq_rel);
}

void NodeStore::set(glm::ivec3 n, float v) {
  // The palette entry is written before the code that points at it is
  // published (release), so a reader that sees the code sees the value.
  const uint16_t code = encode(v);
  const uint16_t old = slot(n).exchange(code, std::memory_order_acq_rel);
  if (!known(old)) touched_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace lmm
