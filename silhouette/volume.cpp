// Per-light pass: which side of each triangle the light is on (exact
// predicate), each edge's signed multiplicity, and the capped volume.
//
// Why it counts right: for a triangle T whose plane misses the light, the set
// of points P whose open segment P -> light crosses T is the semi-infinite
// frustum behind T; its boundary is T itself (near cap, turned to face the
// light), the three side quads over T's edges extruded away from the light,
// and T projected to infinity (far cap). The winding number of that closed
// surface is 1 inside the frustum and 0 outside, so the sum of all these
// surfaces has winding number = the number of triangles crossed. Two side
// quads over the same edge are the same quad; their orientations follow the
// direction in which each light-facing triangle runs the edge, so summing the
// signed uses gives the multiplicity to emit (0 for an ordinary interior edge
// of a smooth surface: the quads cancel, which is what keeps the output small).
//
// Speed: every pass is linear and split into fixed blocks run with TBB; the
// output is sized exactly (counts per block, then prefix sums), so each
// block writes its own slice and the result does not depend on the threads.
#include <CGAL/enum.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "silhouette/topology_impl.h"

namespace lmm::silhouette {

namespace {

constexpr size_t kBlock = 1 << 14;

size_t blocks(size_t n) {
  return (n + kBlock - 1) / kBlock;
}

// Runs f(begin, end, block) for every block of [0, n), in parallel.
template <class F>
void for_blocks(size_t n, F&& f) {
  tbb::parallel_for(size_t{0}, blocks(n),
                    [&](size_t b) { f(b * kBlock, std::min(n, (b + 1) * kBlock), b); });
}

// Turns per-block counts into start offsets; returns the total.
uint64_t exclusive_scan(std::vector<uint64_t>& v) {
  uint64_t sum = 0;
  for (uint64_t& x : v) sum += std::exchange(x, sum);
  return sum;
}

struct LightPass {
  std::vector<int8_t> side;   // per triangle: +1 / -1 / 0 (see light_sides)
  std::vector<int32_t> mult;  // per edge
  uint64_t coplanar = 0;
};

// side: +1 where the light sees the triangle's input winding
// counter-clockwise, -1 where it sees it clockwise, 0 where the light lies in
// the triangle's plane (exact). mult: the net number of times the
// light-facing (re-oriented) triangles run each edge from lo to hi.
LightPass light_pass(const Topology::Impl& im, const float light[3]) {
  // A NaN would reach CGAL's exact fallback, which cannot order it.
  if (!std::isfinite(light[0]) || !std::isfinite(light[1]) || !std::isfinite(light[2]))
    throw std::invalid_argument("silhouette: the light position is not finite");
  const Point L(light[0], light[1], light[2]);
  LightPass lp;
  lp.side.resize(im.tris.size());
  std::vector<uint64_t> copl(blocks(im.tris.size()), 0);
  for_blocks(im.tris.size(), [&](size_t begin, size_t end, size_t b) {
    for (size_t t = begin; t < end; ++t) {
      const auto& tri = im.tris[t];
      const CGAL::Orientation o =
          CGAL::orientation(im.points[tri[0]], im.points[tri[1]], im.points[tri[2]], L);
      lp.side[t] = o == CGAL::POSITIVE ? 1 : o == CGAL::NEGATIVE ? -1 : 0;
      copl[b] += o == CGAL::COPLANAR;
    }
  });
  for (uint64_t c : copl) lp.coplanar += c;
  lp.mult.resize(im.edges.size());
  for_blocks(im.edges.size(), [&](size_t begin, size_t end, size_t) {
    for (size_t e = begin; e < end; ++e) {
      int32_t m = 0;
      for (uint32_t u = im.edge_begin[e]; u < im.edge_begin[e + 1]; ++u) {
        const uint32_t use = im.uses[u];
        const int32_t s = lp.side[use >> 1];
        m += (use & 1u) ? -s : s;
      }
      lp.mult[e] = m;
    }
  });
  return lp;
}

}  // namespace

std::vector<SilhouetteEdge> silhouette_edges(const Topology& topo, const float light[3]) {
  const Topology::Impl& im = topo.impl();
  const LightPass lp = light_pass(im, light);
  std::vector<SilhouetteEdge> out;
  for (size_t e = 0; e < im.edges.size(); ++e) {
    if (lp.mult[e] == 0) continue;
    SilhouetteEdge se;
    for (int k = 0; k < 3; ++k) {
      se.a[k] = im.points_f[3 * im.edges[e][0] + k];
      se.b[k] = im.points_f[3 * im.edges[e][1] + k];
    }
    se.multiplicity = lp.mult[e];
    out.push_back(se);
  }
  return out;
}

Volume shadow_volume(const Topology& topo, const float light[3]) {
  Volume vol;
  shadow_volume(topo, light, vol);
  return vol;
}

void shadow_volume(const Topology& topo, const float light[3], Volume& vol) {
  const Topology::Impl& im = topo.impl();
  const LightPass lp = light_pass(im, light);
  vol.stats = VolumeStats{};
  vol.stats.coplanar_skipped = lp.coplanar;

  // Vertices: [0, n) the welded points (w = 1), [n, 2n) the same points seen
  // from the light at infinity (direction p - light, w = 0). A point equal to
  // the light gets direction 0, but only triangles whose plane holds the
  // light touch it, and those are skipped.
  const size_t n = im.points.size();
  const uint32_t n32 = static_cast<uint32_t>(n);
  vol.vertices.resize(8 * n);
  float* near_v = vol.vertices.data();
  float* far_v = near_v + 4 * n;
  const double L[3] = {light[0], light[1], light[2]};
  for_blocks(n, [&](size_t begin, size_t end, size_t) {
    for (size_t v = begin; v < end; ++v) {
      for (int k = 0; k < 3; ++k) {
        near_v[4 * v + k] = im.points_f[3 * v + k];
        far_v[4 * v + k] = static_cast<float>(im.points[v][k] - L[k]);
      }
      near_v[4 * v + 3] = 1.0f;
      far_v[4 * v + 3] = 0.0f;
    }
  });

  // Exact output size: 2 cap triangles per non-coplanar triangle, 2 side
  // triangles per unit of |multiplicity|, counted per block.
  const size_t T = im.tris.size(), E = im.edges.size();
  std::vector<uint64_t> side_at(blocks(E), 0);
  for_blocks(E, [&](size_t begin, size_t end, size_t b) {
    uint64_t s = 0;
    for (size_t e = begin; e < end; ++e) s += std::abs(lp.mult[e]);
    side_at[b] = s;
  });
  std::vector<uint64_t> cap_at(blocks(T), 0);
  for_blocks(T, [&](size_t begin, size_t end, size_t b) {
    uint64_t c = 0;
    for (size_t t = begin; t < end; ++t) c += lp.side[t] != 0;
    cap_at[b] = c;
  });
  const uint64_t caps = exclusive_scan(cap_at), quads = exclusive_scan(side_at);
  vol.stats.cap_triangles = 2 * caps;
  vol.stats.side_triangles = 2 * quads;
  vol.indices.resize(6 * (caps + quads));
  uint32_t* const cap_out = vol.indices.data();
  uint32_t* const side_out = cap_out + 6 * caps;

  // Caps: near cap = the triangle turned to face the light (its outside is
  // the light's side), far cap = its projection, turned the other way.
  for_blocks(T, [&](size_t begin, size_t end, size_t b) {
    uint32_t* o = cap_out + 6 * cap_at[b];
    for (size_t t = begin; t < end; ++t) {
      if (lp.side[t] == 0) continue;
      const auto& tri = im.tris[t];
      const uint32_t a = tri[0], b1 = lp.side[t] > 0 ? tri[1] : tri[2],
                     c = lp.side[t] > 0 ? tri[2] : tri[1];
      o[0] = a, o[1] = b1, o[2] = c;
      o[3] = n32 + a, o[4] = n32 + c, o[5] = n32 + b1;
      o += 6;
    }
  });
  // Side quads: a light-facing triangle running lo -> hi is bounded on that
  // edge by the quad (hi, lo, lo_inf, hi_inf); m < 0 flips it.
  std::vector<uint64_t> sil_at(blocks(E), 0);
  for_blocks(E, [&](size_t begin, size_t end, size_t b) {
    uint32_t* o = side_out + 6 * side_at[b];
    uint64_t sil = 0;
    for (size_t e = begin; e < end; ++e) {
      const int32_t m = lp.mult[e];
      if (m == 0) continue;
      ++sil;
      const uint32_t a = m > 0 ? im.edges[e][1] : im.edges[e][0];
      const uint32_t c = m > 0 ? im.edges[e][0] : im.edges[e][1];
      for (int32_t r = std::abs(m); r > 0; --r) {
        o[0] = a, o[1] = c, o[2] = n32 + c;
        o[3] = a, o[4] = n32 + c, o[5] = n32 + a;
        o += 6;
      }
    }
    sil_at[b] = sil;
  });
  for (uint64_t s : sil_at) vol.stats.silhouette_edges += s;
}

}  // namespace lmm::silhouette
