// The vector loops of --penumbra light (pipeline/penumbra_lanes.h): the
// version the build uses must give the same bits as the portable one, also
// at ties, and both must match the definition evaluated node by node.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "pipeline/penumbra_lanes.h"

using namespace lmm;

TEST_CASE("penumbra lanes: a ball's node test, vector and portable, as defined",
          "[penumbra][candidates]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  long mismatches = 0, wrong = 0, members = 0, ties = 0;
  for (int round = 0; round < 2000; ++round) {
    // Every fourth round: points on the lattice and axis normals, where
    // squared distances equal r2 and products equal the margin (ties).
    const bool aligned = round % 4 == 3;
    const float margin = aligned ? 0.0f : 1e-4f;
    BallLanes b;
    for (int k = 0; k < 16; ++k) {
      b.px[k] = aligned ? float(k % 3) : 3.0f * u(rng);
      b.py[k] = aligned ? 0.0f : 3.0f * u(rng), b.pz[k] = aligned ? 0.0f : 3.0f * u(rng);
      float n[3] = {u(rng), u(rng), u(rng)};
      if (aligned) n[0] = float(k % 2), n[1] = float(1 - k % 2), n[2] = 0.0f;
      const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      b.nx[k] = n[0] / len, b.ny[k] = n[1] / len, b.nz[k] = n[2] / len;
      b.r2[k] = k % 5 == 4 ? -1.0f : (aligned ? 4.0f : 1.0f + 8.0f * (u(rng) + 1.0f));
    }
    for (int row = 0; row < 8; ++row) {
      const float Y = aligned ? float(row % 3) : 3.0f * u(rng), Z = aligned ? 0.0f : 3.0f * u(rng);
      b.row(Y, Z);
      for (int x = -4; x <= 4; ++x) {
        const float X = aligned ? float(x) : float(x) + 0.5f * u(rng);
        const uint32_t a = ball_node_lanes(b, X, margin),
                       p = ball_node_lanes_portable(b, X, margin);
        mismatches += a != p;
        for (int k = 0; k < 16; ++k) {
          const float fx = X - b.px[k], fy = Y - b.py[k], fz = Z - b.pz[k];
          const float d2 = fx * fx + (fy * fy + fz * fz);
          const float s = b.nx[k] * fx + (b.ny[k] * fy + b.nz[k] * fz);
          const bool want = d2 < b.r2[k] && s > margin;
          wrong += want != bool((p >> k) & 1u);
          members += want;
          ties += d2 == b.r2[k] || (s == margin && d2 < b.r2[k]);
        }
      }
    }
  }
  INFO("members " << members << ", ties " << ties);
  REQUIRE(members > 10000);
  REQUIRE(ties > 100);
  CHECK(mismatches == 0);
  CHECK(wrong == 0);
}

TEST_CASE("penumbra lanes: a lone point's row of nodes, vector and portable, as the ball's test",
          "[penumbra][candidates]") {
  // row_node_mask stands in for ball_node_lanes where a group holds one
  // point: each bit must be the bit the ball's test gives that point in a
  // lane, for every count 1..16, also at ties.
  std::mt19937 rng(12);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  long mismatches = 0, wrong = 0, members = 0, ties = 0;
  for (int round = 0; round < 4000; ++round) {
    const bool aligned = round % 4 == 3;
    const float margin = aligned ? 0.0f : 1e-4f;
    BallLanes b;
    for (int k = 0; k < 16; ++k)
      b.px[k] = b.py[k] = b.pz[k] = b.nx[k] = b.ny[k] = b.nz[k] = 0.0f, b.r2[k] = -1.0f;
    b.px[0] = aligned ? float(round % 3) : 3.0f * u(rng);
    b.py[0] = aligned ? 0.0f : 3.0f * u(rng), b.pz[0] = aligned ? 0.0f : 3.0f * u(rng);
    float n[3] = {u(rng), u(rng), u(rng)};
    if (aligned) n[0] = float(round % 2), n[1] = float(1 - round % 2), n[2] = 0.0f;
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    b.nx[0] = n[0] / len, b.ny[0] = n[1] / len, b.nz[0] = n[2] / len;
    b.r2[0] = aligned ? 4.0f : 1.0f + 20.0f * (u(rng) + 1.0f);
    const int count = 1 + round % 16;
    const float Y = aligned ? float(round % 3) : 3.0f * u(rng), Z = aligned ? 0.0f : 3.0f * u(rng);
    b.row(Y, Z);
    // The row's x coordinates in a buffer of exactly `count` floats: the
    // vector versions must not read past it (the asan build checks).
    std::vector<float> X(static_cast<size_t>(count));
    for (int i = 0; i < count; ++i)
      X[size_t(i)] = aligned ? float(i - 8) : float(i - 8) + 0.5f * u(rng);
    const uint32_t a =
        row_node_mask(X.data(), count, b.px[0], b.nx[0], b.yz2[0], b.nyz[0], b.r2[0], margin);
    const uint32_t p = row_node_mask_portable(X.data(), count, b.px[0], b.nx[0], b.yz2[0], b.nyz[0],
                                              b.r2[0], margin);
    mismatches += a != p;
    wrong += (a >> count) != 0u;
    for (int i = 0; i < count; ++i) {
      const bool want = ball_node_lanes_portable(b, X[size_t(i)], margin) & 1u;
      wrong += want != bool((a >> i) & 1u);
      members += want;
      const float fx = X[size_t(i)] - b.px[0];
      ties += fx * fx + b.yz2[0] == b.r2[0] || b.nx[0] * fx + b.nyz[0] == margin;
    }
  }
  INFO("members " << members << ", ties " << ties);
  REQUIRE(members > 3000);
  REQUIRE(ties > 100);
  CHECK(mismatches == 0);
  CHECK(wrong == 0);
}

TEST_CASE("penumbra lanes: a brick's search mask, vector and portable, as defined",
          "[penumbra][candidates]") {
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  long mismatches = 0, wrong = 0, members = 0, ties = 0;
  for (int round = 0; round < 5000; ++round) {
    const bool aligned = round % 4 == 3;
    BrickQuery q;
    const float o[3] = {4.0f * u(rng), 4.0f * u(rng), 4.0f * u(rng)};
    for (int i = 0; i < 4; ++i) {
      q.X[i] = aligned ? float(i) : o[0] + float(i);
      q.Y[i] = aligned ? float(i) : o[1] + float(i), q.Z[i] = aligned ? float(i) : o[2] + float(i);
    }
    for (int a = 0; a < 3; ++a) q.p[a] = aligned ? 1.0f : o[a] + 1.5f + 2.0f * u(rng);
    float n[3] = {u(rng), u(rng), u(rng)};
    if (aligned) n[0] = 0.0f, n[1] = 1.0f, n[2] = 0.0f;
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int a = 0; a < 3; ++a) q.n[a] = n[a] / len;
    q.s2 = aligned ? 2.0f : 2.0f + 4.0f * (u(rng) + 1.0f);
    q.eps = aligned ? 0.0f : 1e-4f;
    std::uniform_int_distribution<int> lo(0, 1), ext(1, 3);
    int l[3], h[3];
    for (int a = 0; a < 3; ++a) l[a] = lo(rng), h[a] = std::min(3, l[a] + ext(rng));
    q.box = brick_box_mask(l[0], l[1], l[2], h[0], h[1], h[2]);
    const uint64_t v = brick_node_mask(q), p = brick_node_mask_portable(q);
    mismatches += v != p;
    for (int i = 0; i < 64; ++i) {
      const int x = i & 3, y = (i >> 2) & 3, z = i >> 4;
      const bool inbox = x >= l[0] && x <= h[0] && y >= l[1] && y <= h[1] && z >= l[2] && z <= h[2];
      wrong += inbox != bool((q.box >> i) & 1u);
      const float dx = q.X[x] - q.p[0], dy = q.Y[y] - q.p[1], dz = q.Z[z] - q.p[2];
      const float d2 = (dx * dx + dy * dy) + dz * dz;
      const float s = (q.n[0] * dx + q.n[1] * dy) + q.n[2] * dz;
      const bool want = inbox && d2 < q.s2 && s > q.eps;
      wrong += want != bool((p >> i) & 1u);
      members += want;
      ties += inbox && (d2 == q.s2 || (s == q.eps && d2 < q.s2));
    }
  }
  INFO("members " << members << ", ties " << ties);
  REQUIRE(members > 10000);
  REQUIRE(ties > 100);
  CHECK(mismatches == 0);
  CHECK(wrong == 0);
}

TEST_CASE("penumbra lanes: the candidates' values per lane, vector and portable, as defined",
          "[penumbra][candidates]") {
  std::mt19937 rng(17);
  std::uniform_int_distribution<uint32_t> bits(0, 0xFFFF);
  long mismatches = 0, wrong = 0, mixed_lanes = 0, uniform_lanes = 0;
  for (int round = 0; round < 2000; ++round) {
    SetLanes a, p;
    float first[16] = {};
    int count[16] = {};
    bool mixed[16] = {};
    const int nodes = 1 + round % 40;
    // Values 0, 1 and a transmittance; rounds alternate mostly-one-value runs.
    const float values[3] = {0.0f, 1.0f, 0.25f};
    for (int i = 0; i < nodes; ++i) {
      const uint32_t m = round % 3 == 0 ? bits(rng) & bits(rng) : bits(rng);
      const float v = values[(round % 2 && i % 7) ? 1 : bits(rng) % 3];
      note_candidate(a, m, v);
      note_candidate_portable(p, m, v);
      for (int k = 0; k < 16; ++k) {
        if (!((m >> k) & 1u)) continue;
        if (count[k] == 0) first[k] = v;
        mixed[k] = mixed[k] || v != first[k];
        ++count[k];
      }
    }
    for (int k = 0; k < 16; ++k) {
      mismatches += a.count[k] != p.count[k] || ((a.mixed ^ p.mixed) >> k & 1u) ||
                    (count[k] && a.first[k] != p.first[k]);
      wrong += p.count[k] != count[k] || bool((p.mixed >> k) & 1u) != mixed[k] ||
               (count[k] && p.first[k] != first[k]) || bool((p.seen >> k) & 1u) != (count[k] > 0);
      mixed_lanes += mixed[k], uniform_lanes += count[k] > 0 && !mixed[k];
    }
  }
  INFO("lanes: mixed " << mixed_lanes << ", one value " << uniform_lanes);
  REQUIRE(mixed_lanes > 1000);
  REQUIRE(uniform_lanes > 1000);
  CHECK(mismatches == 0);
  CHECK(wrong == 0);
}

TEST_CASE("penumbra lanes: a row's span over 16 balls, vector and portable, as defined",
          "[penumbra][candidates]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  long mismatches = 0, outside = 0, loose = 0, rows = 0, members = 0;
  for (int round = 0; round < 500; ++round) {
    RowLanes r;
    for (int k = 0; k < 16; ++k) {
      r.qx[k] = 40.0f + 8.0f * u(rng), r.qy[k] = 40.0f + 8.0f * u(rng);
      r.qz[k] = 40.0f + 8.0f * u(rng);
      const float rad = 0.5f + 4.5f * u(rng);
      r.rr[k] = k % 7 == 6 ? -1.0f : rad * rad;
    }
    for (int z = 34; z <= 54; ++z) {
      const bool slab = r.slab(float(z));
      for (int y = 34; y <= 54; ++y) {
        float a0 = 0, a1 = 0, p0 = 0, p1 = 0;
        const bool a = row_span(r, float(y), a0, a1), p = row_span_portable(r, float(y), p0, p1);
        mismatches += a != p || (a && (a0 != p0 || a1 != p1));
        // The balls' chords on this row, in double.
        double lo = INFINITY, hi = -INFINITY;
        for (int k = 0; k < 16; ++k) {
          const double dy = y - double(r.qy[k]), dz = z - double(r.qz[k]);
          const double c2 = double(r.rr[k]) - dy * dy - dz * dz;
          if (r.rr[k] < 0 || c2 < 0) continue;
          lo = std::min(lo, r.qx[k] - std::sqrt(c2)), hi = std::max(hi, r.qx[k] + std::sqrt(c2));
          for (int x = 30; x <= 60; ++x)
            if ((x - double(r.qx[k])) * (x - double(r.qx[k])) < c2) {
              ++members;
              outside += !p || x < std::ceil(p0) || x > std::floor(p1);
            }
        }
        rows += p;
        // No chord: no span (and no slab without one); else the span is the chords'.
        if (!(lo <= hi)) {
          loose += p;
          continue;
        }
        loose += !slab || !p || std::fabs(p0 - lo) > 1e-3 || std::fabs(p1 - hi) > 1e-3;
      }
    }
  }
  INFO("rows " << rows << ", members " << members);
  REQUIRE(rows > 10000);
  REQUIRE(members > 50000);
  CHECK(mismatches == 0);
  CHECK(outside == 0);
  CHECK(loose == 0);
}
