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
#include <CGAL/enum.h>

#include <cstdlib>

#include "silhouette/topology_impl.h"

namespace lmm::silhouette {

namespace {

// +1: the light sees the triangle's input winding counter-clockwise; -1: it
// sees it clockwise; 0: the light lies in the triangle's plane (exact).
std::vector<int8_t> light_sides(const Topology::Impl& im, const Point& light, uint64_t& coplanar) {
  std::vector<int8_t> side(im.tris.size());
  coplanar = 0;
  for (size_t t = 0; t < im.tris.size(); ++t) {
    const auto& tri = im.tris[t];
    const CGAL::Orientation o =
        CGAL::orientation(im.points[tri[0]], im.points[tri[1]], im.points[tri[2]], light);
    side[t] = o == CGAL::POSITIVE ? 1 : o == CGAL::NEGATIVE ? -1 : 0;
    coplanar += o == CGAL::COPLANAR;
  }
  return side;
}

// Net number of times the light-facing (re-oriented) triangles run edge e
// from lo to hi.
int32_t multiplicity(const Topology::Impl& im, const std::vector<int8_t>& side, size_t e) {
  int32_t m = 0;
  for (uint32_t u = im.edge_begin[e]; u < im.edge_begin[e + 1]; ++u) {
    const uint32_t use = im.uses[u];
    const int32_t s = side[use >> 1];
    m += (use & 1u) ? -s : s;
  }
  return m;
}

Point to_point(const float light[3]) { return Point(light[0], light[1], light[2]); }

}  // namespace

std::vector<SilhouetteEdge> silhouette_edges(const Topology& topo, const float light[3]) {
  const Topology::Impl& im = topo.impl();
  uint64_t coplanar = 0;
  const std::vector<int8_t> side = light_sides(im, to_point(light), coplanar);
  std::vector<SilhouetteEdge> out;
  for (size_t e = 0; e < im.edges.size(); ++e) {
    const int32_t m = multiplicity(im, side, e);
    if (m == 0) continue;
    SilhouetteEdge se;
    for (int k = 0; k < 3; ++k) {
      se.a[k] = im.points_f[3 * im.edges[e][0] + k];
      se.b[k] = im.points_f[3 * im.edges[e][1] + k];
    }
    se.multiplicity = m;
    out.push_back(se);
  }
  return out;
}

Volume shadow_volume(const Topology& topo, const float light[3]) {
  const Topology::Impl& im = topo.impl();
  const Point L = to_point(light);
  Volume vol;
  const std::vector<int8_t> side = light_sides(im, L, vol.stats.coplanar_skipped);

  // Vertices: [0, n) the welded points (w = 1), [n, 2n) the same points seen
  // from the light at infinity (direction p - light, w = 0). A point equal to
  // the light gets direction 0, but only triangles whose plane holds the
  // light touch it, and those are skipped.
  const uint32_t n = static_cast<uint32_t>(im.points.size());
  vol.vertices.resize(8 * size_t{n});
  float* near_v = vol.vertices.data();
  float* far_v = near_v + 4 * size_t{n};
  for (uint32_t v = 0; v < n; ++v) {
    for (int k = 0; k < 3; ++k) {
      near_v[4 * v + k] = im.points_f[3 * v + k];
      far_v[4 * v + k] = static_cast<float>(im.points[v][k] - L[k]);
    }
    near_v[4 * v + 3] = 1.0f;
    far_v[4 * v + 3] = 0.0f;
  }

  std::vector<uint32_t>& idx = vol.indices;
  idx.reserve(6 * (im.tris.size() - vol.stats.coplanar_skipped) + 6 * im.edges.size() / 8);
  // Caps: near cap = the triangle turned to face the light (its outside is
  // the light's side), far cap = its projection, turned the other way.
  for (size_t t = 0; t < im.tris.size(); ++t) {
    if (side[t] == 0) continue;
    const auto& tri = im.tris[t];
    const uint32_t a = tri[0], b = side[t] > 0 ? tri[1] : tri[2], c = side[t] > 0 ? tri[2] : tri[1];
    idx.insert(idx.end(), {a, b, c, n + a, n + c, n + b});
    vol.stats.cap_triangles += 2;
  }
  // Side quads: a light-facing triangle running lo -> hi is bounded on that
  // edge by the quad (hi, lo, lo_inf, hi_inf); m < 0 flips it.
  for (size_t e = 0; e < im.edges.size(); ++e) {
    const int32_t m = multiplicity(im, side, e);
    if (m == 0) continue;
    ++vol.stats.silhouette_edges;
    const uint32_t a = m > 0 ? im.edges[e][1] : im.edges[e][0];
    const uint32_t b = m > 0 ? im.edges[e][0] : im.edges[e][1];
    for (int32_t r = std::abs(m); r > 0; --r) {
      idx.insert(idx.end(), {a, b, n + b, a, n + b, n + a});
      vol.stats.side_triangles += 2;
    }
  }
  return vol;
}

}  // namespace lmm::silhouette
