// CPU geometry for the stencil pass: the opaque triangles in light-mesh grid
// units, a per-triangle shadow volume (the fallback and cross-check for the
// silhouette volume), and the view direction with its far-end count c(v).
//
// Why c(v): the layer camera is orthographic, looking along v. A point at
// infinity (w = 0) maps to clip w = 0, i.e. to the line at infinity of the
// screen: the side faces, clipped by the x/y planes, reach the tile edges as
// they should, but the far cap (all three vertices at w = 0) has no finite
// image at all. z-fail counts the faces behind the node up to infinity along
// v, so without the far cap it finds winding(node) - winding(far end of v),
// and winding(far end of v) = the number of opaque triangles the ray from the
// light in direction v crosses (the counting contract of silhouette.h, with
// the point taken to infinity). The module computes that number c(v) here,
// for a v whose ray is well clear of every edge, and clears the stencil to
// c(v) instead of drawing the far cap: the final stencil is winding(node).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace lmm::sv {

using Vec3 = std::array<double, 3>;

// Opaque triangles, vertices in grid units (world - origin) / h.
struct Triangles {
  std::vector<Vec3> a, b, c;
  uint64_t degenerate = 0;
};

// Closed volume as in silhouette.h (x, y, z, w per vertex, CCW from outside).
struct VolumeMesh {
  std::vector<float> vertices;
  std::vector<uint32_t> indices;
  uint64_t coplanar_skipped = 0;
};

// The sum of one capped volume per triangle that does not hold the light in
// its plane (near cap, three side quads to infinity, far cap at infinity),
// with the side quads that cancel left out: the fallback when silhouette/ is
// not built (volume=triangles), and its cross-check. Meets the counting
// contract of silhouette.h by construction.
VolumeMesh per_triangle_volume(const Triangles& tris, const Vec3& light);

// True if the plane of (a, b, c) holds p (relative test, the same rule the
// silhouette library states: such triangles are left out).
bool plane_holds(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p);

struct ViewDir {
  int axis = 2;        // layer normal (0 x, 1 y, 2 z)
  int sign = 1;        // looking along +axis (1) or -axis (-1)
  double shear[2] = {0, 0};  // v = sign*e_axis + shear[0]*e_B + shear[1]*e_C
  int far_count = 0;   // c(v)
  bool ok = false;     // found a direction clear of every edge
  int tried = 0;
};

// In-plane axes (B, C) for a layer axis A, chosen so (B, C, A) is a cyclic
// permutation of (x, y, z): the screen keeps one handedness for every axis.
inline int axis_b(int a) { return (a + 1) % 3; }
inline int axis_c(int a) { return (a + 2) % 3; }

// The first candidate direction (pure axis first, then small shears; both
// signs unless `sign` is forced) whose rays from the light along +v and -v
// pass no closer than a margin to any edge or vertex; c(v) for it. With
// sign == 0 the sign `prefer` is tried first.
ViewDir choose_view(const Triangles& tris, const Vec3& light, int axis, int sign, int prefer = 1);

}  // namespace lmm::sv
