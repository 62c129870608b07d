// silhouette/: silhouette edges and stencil shadow-volume geometry for a
// point light, built with CGAL from the scene's triangle soups.
//
// Public API: plain structs and std containers only; no CGAL type leaves this
// folder. Used by the vk-shadowvolume module (backends/vk_shadowvolume/).
//
// Counting contract (what the Vulkan module relies on): for any point P not
// on a volume face, the winding number of the returned closed volume surface
// around P (faces counter-clockwise seen from outside, i.e. front-facing
// seen from outside) equals the number of opaque triangles the open segment
// P -> light crosses, counted with the multiplicity of their occurrence. So
// "winding != 0" <=> "P is in shadow" — right for open meshes, boundary and
// non-manifold edges, and whatever orientation the input triangles have.
// Triangles whose plane contains the light (exact predicate) are left out:
// they block only segments lying in their own plane (the stated tie-break).
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace lmm::silhouette {

// One object's opaque triangles in world space.
struct MeshView {
  std::span<const float> positions;   // 3 floats per vertex
  std::span<const uint32_t> indices;  // 3 vertex indices per triangle
};

struct TopologyStats {
  uint64_t triangles = 0;           // kept
  uint64_t degenerate_dropped = 0;  // zero area or repeated vertex
  uint64_t edges = 0;               // unique undirected edges
  uint64_t boundary_edges = 0;      // edges with one triangle
  uint64_t non_manifold_edges = 0;  // edges with three or more triangles
};

// Edge adjacency of every mesh, built once per scene. Immutable after build;
// safe to read from several threads.
class Topology {
 public:
  static std::unique_ptr<Topology> build(std::span<const MeshView> meshes);
  ~Topology();
  const TopologyStats& stats() const;
  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  explicit Topology(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// A silhouette edge for one light: the side quad over a -> b (extruded away
// from the light) is counted `multiplicity` times (negative: flipped).
// a -> b is the direction in which the triangles turned to face the light run
// the edge, net (a, b are the endpoints in a fixed order; the sign says which
// way): the quad is (b, a, a_inf, b_inf), CCW seen from outside, for m > 0.
// A silhouette edge of a closed mesh has |m| = 2, a boundary edge |m| = 1.
struct SilhouetteEdge {
  float a[3], b[3];
  int32_t multiplicity;
};

struct VolumeStats {
  uint64_t silhouette_edges = 0;  // edges with multiplicity != 0
  uint64_t side_triangles = 0;
  uint64_t cap_triangles = 0;     // near + far caps
  uint64_t coplanar_skipped = 0;  // triangles whose plane holds the light
};

// Closed shadow-volume surface for one light, ready to draw as a triangle
// list with homogeneous positions: w = 1 for finite points, w = 0 for points
// at infinity in direction (x, y, z) (away from the light).
// Layout: the first half of `vertices` are the welded input points (w = 1),
// the second half the same points at infinity, in the same order.
struct Volume {
  std::vector<float> vertices;    // x, y, z, w per vertex
  std::vector<uint32_t> indices;  // 3 per triangle, CCW seen from outside
  VolumeStats stats;
};

std::vector<SilhouetteEdge> silhouette_edges(const Topology& topo, const float light[3]);
Volume shadow_volume(const Topology& topo, const float light[3]);
// The same into `out`, reusing its buffers: per frame, keeping one Volume per
// light avoids reallocating (and page-faulting) tens of MB on big scenes.
void shadow_volume(const Topology& topo, const float light[3], Volume& out);

}  // namespace lmm::silhouette
