// Private to silhouette/: the edge table Topology::build() fills and the
// per-light code reads. CGAL types may appear here (never in silhouette.h).
#pragma once
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <array>
#include <cstdint>
#include <vector>

#include "silhouette/silhouette.h"

namespace lmm::silhouette {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;

struct Topology::Impl {
  // Welded vertices: every distinct position of all meshes once (exactly
  // equal floats merge, across meshes too, so shared edges can cancel).
  std::vector<Point> points;
  std::vector<float> points_f;  // the same, 3 floats per vertex (output copy)
  // Kept (non-degenerate) triangles, in their input winding.
  std::vector<std::array<uint32_t, 3>> tris;
  // Unique undirected edges: endpoints lo < hi (welded ids), and in CSR form
  // the triangles using the edge: use = tri << 1 | (1 if the triangle's
  // winding runs hi -> lo). Any number of uses: boundary (1), manifold (2),
  // non-manifold (3+).
  std::vector<std::array<uint32_t, 2>> edges;
  std::vector<uint32_t> edge_begin;  // edges.size() + 1 offsets into uses
  std::vector<uint32_t> uses;
  TopologyStats stats;
};

}  // namespace lmm::silhouette
