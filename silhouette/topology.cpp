// Topology::build(): welds the meshes' vertices, drops degenerate triangles
// and builds the undirected edge table with every triangle that uses each
// edge and the direction it runs in (see topology_impl.h).
//
// Why not a CGAL::Surface_mesh: a halfedge structure cannot hold an edge with
// three or more triangles, nor two triangles running an edge the same way,
// without splitting vertices, and the counting contract needs exactly those
// edges. CGAL does the welding (Polygon_mesh_processing's soup repair step
// merge_duplicate_points_in_polygon_soup) and the exact degeneracy test; the
// edge table is a sorted CSR array, which keeps the per-light pass linear.
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "silhouette/topology_impl.h"

namespace lmm::silhouette {

namespace {

[[noreturn]] void bad_input(size_t mesh, const std::string& what) {
  throw std::invalid_argument("silhouette::Topology::build: mesh " + std::to_string(mesh) + ": " +
                              what);
}

// Collects every mesh's points and triangles into one soup with global ids,
// validating sizes, finiteness and index ranges on the way.
void gather(std::span<const MeshView> meshes, std::vector<Point>& points,
            std::vector<std::array<size_t, 3>>& polys) {
  for (size_t m = 0; m < meshes.size(); ++m) {
    const MeshView& mv = meshes[m];
    if (mv.positions.size() % 3 != 0) bad_input(m, "positions size is not a multiple of 3");
    if (mv.indices.size() % 3 != 0) bad_input(m, "indices size is not a multiple of 3");
    const size_t base = points.size(), nv = mv.positions.size() / 3;
    for (size_t v = 0; v < nv; ++v) {
      const float* p = &mv.positions[3 * v];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        bad_input(m, "vertex " + std::to_string(v) + " is not finite");
      points.emplace_back(p[0], p[1], p[2]);
    }
    for (size_t t = 0; t < mv.indices.size() / 3; ++t) {
      std::array<size_t, 3> tri;
      for (int k = 0; k < 3; ++k) {
        const uint32_t i = mv.indices[3 * t + k];
        if (i >= nv)
          bad_input(m, "triangle " + std::to_string(t) + " uses vertex " + std::to_string(i) +
                           " of " + std::to_string(nv));
        tri[k] = base + i;
      }
      polys.push_back(tri);
    }
  }
  if (points.size() >= (size_t{1} << 31) || polys.size() >= (size_t{1} << 31))
    throw std::invalid_argument("silhouette::Topology::build: more than 2^31 vertices or triangles");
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
  std::sort(half.begin(), half.end());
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
  std::vector<std::array<size_t, 3>> polys;
  gather(meshes, im->points, polys);
  // Exactly equal positions become one vertex (index buffers often repeat a
  // position for uv or normal seams; without welding those edges would look
  // like boundaries and cost extra side quads, though counting stays right).
  CGAL::Polygon_mesh_processing::merge_duplicate_points_in_polygon_soup(im->points, polys);

  im->tris.reserve(polys.size());
  for (const auto& p : polys) {
    const bool repeated = p[0] == p[1] || p[1] == p[2] || p[2] == p[0];
    // Zero area (exact test): such a triangle blocks no open segment except
    // ones in a set of measure zero, and it has no side to put the light on.
    if (repeated || CGAL::collinear(im->points[p[0]], im->points[p[1]], im->points[p[2]])) {
      ++im->stats.degenerate_dropped;
      continue;
    }
    im->tris.push_back({static_cast<uint32_t>(p[0]), static_cast<uint32_t>(p[1]),
                        static_cast<uint32_t>(p[2])});
  }
  im->stats.triangles = im->tris.size();
  im->points_f.reserve(3 * im->points.size());
  for (const Point& p : im->points)
    for (int k = 0; k < 3; ++k) im->points_f.push_back(static_cast<float>(p[k]));
  build_edges(*im);
  return std::unique_ptr<Topology>(new Topology(std::move(im)));
}

Topology::Topology(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Topology::~Topology() = default;
const TopologyStats& Topology::stats() const { return impl_->stats; }

}  // namespace lmm::silhouette
