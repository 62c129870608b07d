// Topology::build(): welds the meshes' vertices, drops degenerate triangles
// and builds the undirected edge table with every triangle that uses each
// edge and the direction it runs in (see topology_impl.h).
//
// Why not a CGAL::Surface_mesh: a halfedge structure cannot hold an edge with
// three or more triangles, nor two triangles running an edge the same way,
// without splitting vertices, and the counting contract needs exactly those
// edges. CGAL gives the kernel and the exact degeneracy test (and the exact
// light-side test in volume.cpp); the edge table is a sorted CSR array, which
// keeps the per-light pass linear.
//
// Why welding is not CGAL's Polygon_mesh_processing::
// merge_duplicate_points_in_polygon_soup: it inserts every point in a
// std::map; on the garden scene (459,510 points) it took 0.9-1.9 s against
// 0.23 s for the sort below (same result; one run each, 3 repetitions, shared
// 2-vCPU AMD EPYC VM), and Topology::build runs at every scene load.
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "silhouette/topology_impl.h"

namespace lmm::silhouette {

namespace {

[[noreturn]] void bad_input(size_t mesh, const std::string& what) {
  throw std::invalid_argument("silhouette::Topology::build: mesh " + std::to_string(mesh) + ": " +
                              what);
}

// Collects every mesh's points (3 floats each) and triangles into one soup
// with global ids, validating sizes, finiteness and index ranges on the way.
void gather(std::span<const MeshView> meshes, std::vector<float>& pos,
            std::vector<std::array<uint32_t, 3>>& polys) {
  size_t points = 0, tris = 0;
  for (const MeshView& mv : meshes)
    points += mv.positions.size() / 3, tris += mv.indices.size() / 3;
  if (points >= (size_t{1} << 31) || tris >= (size_t{1} << 31))
    throw std::invalid_argument(
        "silhouette::Topology::build: more than 2^31 vertices or triangles");
  pos.reserve(3 * points);
  polys.reserve(tris);
  for (size_t m = 0; m < meshes.size(); ++m) {
    const MeshView& mv = meshes[m];
    if (mv.positions.size() % 3 != 0) bad_input(m, "positions size is not a multiple of 3");
    if (mv.indices.size() % 3 != 0) bad_input(m, "indices size is not a multiple of 3");
    const size_t base = pos.size() / 3, nv = mv.positions.size() / 3;
    for (size_t v = 0; v < nv; ++v) {
      const float* p = &mv.positions[3 * v];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        bad_input(m, "vertex " + std::to_string(v) + " is not finite");
      pos.insert(pos.end(), p, p + 3);
    }
    for (size_t t = 0; t < mv.indices.size() / 3; ++t) {
      std::array<uint32_t, 3> tri;
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = mv.indices[3 * t + k];
        if (i >= nv)
          bad_input(m, "triangle " + std::to_string(t) + " uses vertex " + std::to_string(i) +
                           " of " + std::to_string(nv));
        tri[k] = static_cast<uint32_t>(base + i);
      }
      polys.push_back(tri);
    }
  }
}

// Exactly equal positions become one vertex (index buffers often repeat a
// position for uv or normal seams, and meshes may touch; without welding those
// edges would look like boundaries and cost extra side quads, though counting
// would stay right). Float comparison, so -0 and +0 weld. Rewrites polys.
void weld(const std::vector<float>& pos, std::vector<std::array<uint32_t, 3>>& polys,
          Topology::Impl& im) {
  const size_t n = pos.size() / 3;
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  auto less = [&](uint32_t a, uint32_t b) {
    const float *p = &pos[3 * size_t{a}], *q = &pos[3 * size_t{b}];
    if (p[0] != q[0]) return p[0] < q[0];
    if (p[1] != q[1]) return p[1] < q[1];
    if (p[2] != q[2]) return p[2] < q[2];
    return a < b;  // deterministic: the first occurrence gives the position
  };
  tbb::parallel_sort(order.begin(), order.end(), less);
  std::vector<uint32_t> id(n);
  for (size_t i = 0; i < n; ++i) {
    const float* p = &pos[3 * size_t{order[i]}];
    const float* prev = i ? &pos[3 * size_t{order[i - 1]}] : nullptr;
    if (!prev || p[0] != prev[0] || p[1] != prev[1] || p[2] != prev[2]) {
      im.points_f.insert(im.points_f.end(), p, p + 3);
      im.points.emplace_back(p[0], p[1], p[2]);
    }
    id[order[i]] = static_cast<uint32_t>(im.points.size() - 1);
  }
  for (auto& tri : polys)
    for (uint32_t& v : tri) v = id[v];
}

void build_edges(Topology::Impl& im) {
  // (edge key, use) pairs, sorted by key: one run per undirected edge.
  std::vector<std::pair<uint64_t, uint32_t>> half;
  half.reserve(3 * im.tris.size());
  for (uint32_t t = 0; t < im.tris.size(); ++t) {
    const auto& tri = im.tris[t];
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = tri[k], v = tri[(k + 1) % 3];
      const uint64_t lo = std::min(u, v), hi = std::max(u, v);
      half.emplace_back(lo << 32 | hi, t << 1 | (u > v ? 1u : 0u));
    }
  }
  tbb::parallel_sort(half.begin(), half.end());
  im.uses.resize(half.size());
  for (size_t i = 0; i < half.size(); ++i) {
    if (i == 0 || half[i].first != half[i - 1].first) {
      im.edge_begin.push_back(static_cast<uint32_t>(i));
      im.edges.push_back({static_cast<uint32_t>(half[i].first >> 32),
                          static_cast<uint32_t>(half[i].first & 0xffffffffu)});
    }
    im.uses[i] = half[i].second;
  }
  im.edge_begin.push_back(static_cast<uint32_t>(half.size()));
  TopologyStats& s = im.stats;
  s.edges = im.edges.size();
  for (size_t e = 0; e < im.edges.size(); ++e) {
    const uint32_t n = im.edge_begin[e + 1] - im.edge_begin[e];
    s.boundary_edges += n == 1;
    s.non_manifold_edges += n >= 3;
  }
}

}  // namespace

std::unique_ptr<Topology> Topology::build(std::span<const MeshView> meshes) {
  auto im = std::make_unique<Impl>();
  std::vector<float> pos;
  std::vector<std::array<uint32_t, 3>> polys;
  gather(meshes, pos, polys);
  weld(pos, polys, *im);
  im->tris.reserve(polys.size());
  for (const auto& p : polys) {
    const bool repeated = p[0] == p[1] || p[1] == p[2] || p[2] == p[0];
    // Zero area (exact test): such a triangle blocks no open segment except
    // ones in a set of measure zero, and it has no side to put the light on.
    if (repeated || CGAL::collinear(im->points[p[0]], im->points[p[1]], im->points[p[2]])) {
      ++im->stats.degenerate_dropped;
      continue;
    }
    im->tris.push_back(p);
  }
  im->stats.triangles = im->tris.size();
  build_edges(*im);
  return std::unique_ptr<Topology>(new Topology(std::move(im)));
}

Topology::Topology(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Topology::~Topology() = default;
const TopologyStats& Topology::stats() const {
  return impl_->stats;
}

}  // namespace lmm::silhouette
