// The vector loops of `--penumbra light` (pipeline/penumbra.h): which nodes
// of a ball or a brick a point needs, for many nodes or points at once. Each
// has an AVX-512 version (used where the build has it) beside the portable
// one, with the same products and sums in the same order (the build has
// -ffp-contract=off): both give the same bits (tests/test_penumbra_lanes.cpp).
#pragma once
#include <cstdint>

namespace lmm {

// Up to 16 points as the lanes of a vector: positions, shading normals and
// squared radii (< 0: no point there); row() sets, for one row of nodes
// (y, z fixed), the squared distance and the normal's product over y and z.
struct BallLanes {
  alignas(64) float px[16], py[16], pz[16], nx[16], ny[16], nz[16], r2[16];
  alignas(64) float yz2[16], nyz[16];
  void row(float Y, float Z) {
    for (int k = 0; k < 16; ++k) {
      const float fy = Y - py[k], fz = Z - pz[k];
      yz2[k] = fy * fy + fz * fz, nyz[k] = ny[k] * fy + nz[k] * fz;
    }
  }
};

// Bit k: lane k's ball holds the node at X on the current row (squared
// distance < r2) and the node lies in front of the lane's tangent plane by
// more than `margin`.
uint32_t ball_node_lanes(const BallLanes& b, float X, float margin);
uint32_t ball_node_lanes_portable(const BallLanes& b, float X, float margin);

// One 4x4x4 brick of nodes for one point p with normal n: X, Y, Z the nodes'
// coordinates along each axis (4 each; node i = x + 4 y + 16 z), `box` the
// nodes to consider. Bit i: node i is in box, |x_i - p|^2 < s2 and
// n . (x_i - p) > eps, with x_i - p's products summed as (x + y) + z.
struct BrickQuery {
  float X[4], Y[4], Z[4];
  float p[3], n[3], s2, eps;
  uint64_t box;
};
uint64_t brick_node_mask(const BrickQuery& q);
uint64_t brick_node_mask_portable(const BrickQuery& q);

// The nodes i of a 4x4x4 brick with lo <= (x, y, z) <= hi (brick-local).
uint64_t brick_box_mask(int lox, int loy, int loz, int hix, int hiy, int hiz);

}  // namespace lmm
