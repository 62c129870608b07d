// Rule (2) of `--penumbra light` for the points of one pixel block (see
// penumbra.h, "interpolation"). Points of a block on one surface have balls
// that overlap almost wholly: their candidate nodes are found in one pass
// over the union of the balls, each node tested for all points at once (the
// points are the lanes of a vector loop), and the segment rays go node by
// node, the rays of nearby points to one node side by side in a packet.
// A lone point's candidates are found with its row's nodes as the lanes
// instead (row_node_mask: the same test, nodes and order). Each point's
// candidates and mean are those it has alone, in the same order; its
// segment rays too unless it shares them (share_rays: points within
// kShareSegment steps on one surface, in sight of each other, take the
// first one's segment to a node as theirs; off, grouping changes the cost,
// not the image).
//
// Limits: a block whose balls lie far apart (foliage, silhouettes: the
// union's box holds more than kGroupSpread times the nodes of its largest
// ball's box) has its candidates found point by point; its segment rays,
// and those of a group whose normals spread widely, go to Embree in one
// stream call (incoherent rays: Embree regroups them; the same rays, so the
// same answers).
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <glm/geometric.hpp>
#include <vector>

#include "core/ray_offset.h"
#include "pipeline/penumbra.h"
#include "pipeline/penumbra_lanes.h"

namespace lmm {

namespace {

constexpr double kGroupSpread = 2.0;
// A group whose normals spread more than about 45 degrees from their mean
// (foliage) traces its segment rays in one stream call, as the fixed mesh's
// scattered blocks do (pipeline/lightmesh_method.h).
constexpr float kStreamBelowCos = 0.7f;
// Rows are found from each ball's chord in float, its radius grown by this
// slack (in steps) plus kRowSlackRel of the point's coordinates (in steps:
// the float test's rounding grows with them), then every node tested by the
// float test: no node it keeps is left out of a row.
constexpr double kRowSlack = 0.05, kRowSlackRel = 1e-5;

}  // namespace

struct PenumbraMesh::StreamRays {
  struct Point {
    Estimate* e;
    float T_own;
    double sum = 0;
    int hits = 0;
  };
  std::vector<RTCRay> rays;
  std::vector<float> vals;
  // Ray i serves the lanes who[i] of group owner[i] (a point and those that
  // share its segments); groups[g][lane]: that lane's index in points.
  std::vector<int> owner;
  std::vector<uint32_t> who;
  std::vector<std::array<int, 16>> groups;
  std::vector<Point> points;
  void clear() {
    rays.clear(), vals.clear(), owner.clear(), who.clear(), groups.clear(), points.clear();
  }
};

void PenumbraMesh::trace_stream(StreamRays& s, RayCounters& rc) const {
  if (!s.rays.empty()) kernel_.occludedN(s.rays.data(), s.rays.size());
  for (size_t i = 0; i < s.rays.size(); ++i)
    if (s.rays[i].tfar >= 0.0f) {
      const std::array<int, 16>& g = s.groups[size_t(s.owner[i])];
      for (uint32_t m = s.who[i]; m; m &= m - 1) {
        StreamRays::Point& p = s.points[size_t(g[size_t(__builtin_ctz(m))])];
        p.sum += s.vals[i], ++p.hits;
      }
    }
  rc.segment += s.rays.size();
  segment_tests_ += s.rays.size();
  segment_tests_streamed_ += s.rays.size();
  for (StreamRays::Point& p : s.points) {
    p.e->nodes = p.hits;
    if (p.hits == 0) {
      p.e->path = Path::Empty;
      p.e->visibility = p.T_own;
    } else {
      p.e->visibility = float(p.sum / p.hits);
    }
  }
}

void PenumbraMesh::share_rays(const SurfacePoint* const* sp, const glm::vec3* o, uint32_t lanes,
                              float near, float margin, int* rep, uint32_t* members) const {
  // Greedy, in lane order: a lane joins the first earlier cluster whose
  // first lane lies within `near` on a surface facing the same way.
  const float near2 = near * near;
  uint32_t joined = 0;  // lanes that joined another's cluster
  for (uint32_t m = lanes; m; m &= m - 1) {
    const int k = __builtin_ctz(m);
    rep[k] = k;
    if (near2 > 0.0f)
      for (uint32_t r = lanes & ((1u << k) - 1u); r; r &= r - 1) {
        const int j = __builtin_ctz(r);
        const glm::vec3 dj = o[k] - o[j];
        if (rep[j] == j && glm::dot(dj, dj) <= near2 &&
            glm::dot(sp[k]->ngf, sp[j]->ngf) >= kShareCos) {
          rep[k] = j;
          if (glm::length(dj) > margin) joined |= 1u << k;
          break;
        }
      }
  }
  // A point joins only in sight of its cluster's first (no segment shared
  // across a thin wall between them): one packet of rays between them.
  if (joined) {
    alignas(64) RTCRay16 rays;
    alignas(64) int valid[16];
    for (int k = 0; k < 16; ++k) {
      valid[k] = (joined >> k) & 1u ? -1 : 0;
      // Unused lanes: lane 0's origin, a unit ray (Debian's Embree asserts on garbage).
      const glm::vec3 org = o[valid[k] ? rep[k] : 0];
      const glm::vec3 seg = valid[k] ? o[k] - org : glm::vec3(0, 0, 1);
      const float len = glm::length(seg);
      rays.org_x[k] = org.x, rays.org_y[k] = org.y, rays.org_z[k] = org.z;
      rays.dir_x[k] = seg.x / len, rays.dir_y[k] = seg.y / len, rays.dir_z[k] = seg.z / len;
      rays.tnear[k] = 0.0f, rays.tfar[k] = valid[k] ? len - margin : 1.0f;
      rays.time[k] = 0.0f, rays.mask[k] = 0xFFFFFFFFu, rays.flags[k] = 0;
    }
    kernel_.occluded16(valid, rays, /*see_transparent=*/true, /*coherent=*/false);
    uint64_t refused = 0;
    for (uint32_t m = joined; m; m &= m - 1) {
      const int k = __builtin_ctz(m);
      if (!(rays.tfar[k] >= 0.0f)) rep[k] = k, ++refused;
    }
    share_refused_ += refused;
  }
  for (uint32_t m = lanes; m; m &= m - 1) {
    const int k = __builtin_ctz(m);
    members[rep[k]] |= 1u << k;
  }
}

void PenumbraMesh::interpolate(int n, const SurfacePoint* const* sp, const float* T_own,
                               Estimate* const* e, int l, RayCounters& rc, bool share) const {
  // Each point's ball box, and their union.
  const int L = e[0]->level;
  glm::ivec3 lo[16], hi[16], ulo(INT_MAX), uhi(INT_MIN);
  double largest = 0;
  for (int k = 0; k < n; ++k) {
    ball_box(L, sp[k]->p, e[k]->radius, lo[k], hi[k]);
    ulo = glm::min(ulo, lo[k]), uhi = glm::max(uhi, hi[k]);
    const glm::dvec3 ext = glm::dvec3(hi[k] - lo[k] + 1);
    largest = std::max(largest, ext.x * ext.y * ext.z);
  }
  const glm::dvec3 ext = glm::dvec3(uhi - ulo + 1);
  const bool close = ext.x * ext.y * ext.z <= kGroupSpread * largest;
  float bend = 1.0f;
  if (close && n > 1) {
    glm::vec3 mean(0.0f);
    for (int k = 0; k < n; ++k) mean += sp[k]->n;
    mean = glm::normalize(mean);
    for (int k = 0; k < n; ++k) bend = std::min(bend, glm::dot(sp[k]->n, mean));
  }
  if (close && bend >= kStreamBelowCos) {
    interpolate_group(n, sp, T_own, e, l, rc, ulo, uhi, nullptr, share);
    return;
  }
  // Scattered: one stream call for the group's rays (its candidates found
  // together while the balls lie close, else point by point).
  thread_local StreamRays stream;
  stream.clear();
  if (close) {
    interpolate_group(n, sp, T_own, e, l, rc, ulo, uhi, &stream, share);
  } else {
    for (int k = 0; k < n; ++k)
      interpolate_group(1, &sp[k], &T_own[k], &e[k], l, rc, lo[k], hi[k], &stream);
  }
  trace_stream(stream, rc);
}

void PenumbraMesh::interpolate_group(int n, const SurfacePoint* const* sp, const float* T_own,
                                     Estimate* const* e, int l, RayCounters& rc, glm::ivec3 lo,
                                     glm::ivec3 hi, StreamRays* stream, bool share) const {
  const int L = e[0]->level;
  const Level& lv = levels_[size_t(L)];
  const double h = lv.grid.h;
  const float margin = 1e-4f * float(h);
  const double cap = double(lv.grid.dims.x + lv.grid.dims.y + lv.grid.dims.z);

  // The points as lanes; lanes past n hold no node (r2 < 0). `rows` finds
  // each row's x-range from the balls' chords, in steps, the radii grown by
  // the slack above (the float test below decides).
  BallLanes b;
  RowLanes rows;
  for (int k = 0; k < 16; ++k) {
    const SurfacePoint& p = *sp[k < n ? k : 0];
    b.px[k] = p.p.x, b.py[k] = p.p.y, b.pz[k] = p.p.z;
    b.nx[k] = p.n.x, b.ny[k] = p.n.y, b.nz[k] = p.n.z;
    b.r2[k] = -1.0f;
    rows.qx[k] = rows.qy[k] = rows.qz[k] = 0.0f, rows.rr[k] = -1.0f;
    if (k >= n) continue;
    const glm::dvec3 q = (glm::dvec3(p.p) - lv.grid.origin) / h;
    const float r = e[k]->radius;
    b.r2[k] = r * r;
    // Capped at the lattice's size, as ball_box (the bounds must stay ints).
    const double far = std::max({std::fabs(p.p.x), std::fabs(p.p.y), std::fabs(p.p.z)}) + r;
    const double rh = std::min(double(r) / h, cap) + kRowSlack + kRowSlackRel * far / h;
    rows.qx[k] = float(q.x), rows.qy[k] = float(q.y), rows.qz[k] = float(q.z);
    rows.rr[k] = float(rh * rh);
  }

  // The candidates: nodes within r of a point and in front of its tangent
  // plane, in z, y, x order, with the lanes that hold them.
  struct Candidate {
    glm::vec3 x;
    float v;
    uint32_t lanes;
  };
  thread_local std::vector<Candidate> cand;
  cand.clear();
  SetLanes set;
  if (n == 1) {
    // A lone point (half the groups: scattered blocks, secondary hits): its
    // row's nodes are the lanes, 16 at a time; the same nodes in the same
    // order as the loop below finds for it.
    const float qx = rows.qx[0], qy = rows.qy[0], qz = rows.qz[0], rr = rows.rr[0];
    const float px = b.px[0], py = b.py[0], pz = b.pz[0], nx = b.nx[0], ny = b.ny[0], nz = b.nz[0],
                r2 = b.r2[0];
    for (int z = lo.z; z <= hi.z; ++z) {
      const float dz = float(z) - qz, ry2 = rr - dz * dz;
      if (!(ry2 >= 0.0f)) continue;
      for (int y = lo.y; y <= hi.y; ++y) {
        const float dy = float(y) - qy, rx2 = ry2 - dy * dy;
        if (!(rx2 >= 0.0f)) continue;
        const float rx = __builtin_sqrtf(rx2);
        const int x0 = std::max(int(std::ceil(qx - rx)), lo.x),
                  x1 = std::min(int(std::floor(qx + rx)), hi.x);
        if (x0 > x1) continue;
        const float Y = lv.y[size_t(y)], Z = lv.z[size_t(z)];
        const float fy = Y - py, fz = Z - pz;
        const float yz2 = fy * fy + fz * fz, nyz = ny * fy + nz * fz;
        for (int xs = x0; xs <= x1; xs += 16) {
          const int count = std::min(16, x1 - xs + 1);
          for (uint32_t m = row_node_mask(&lv.x[size_t(xs)], count, px, nx, yz2, nyz, r2, margin);
               m; m &= m - 1) {
            const int x = xs + __builtin_ctz(m);
            const glm::ivec3 node(x, y, z);
            const float v = brick(L, l, node).v[local(node)];
            if (!(set.seen & 1u))
              set.first[0] = v, set.seen = 1u;
            else if (set.first[0] != v)
              set.mixed = 1u;
            ++set.count[0];
            cand.push_back({glm::vec3(lv.x[size_t(x)], Y, Z), v, 1u});
          }
        }
      }
    }
  }
  for (int z = lo.z; z <= hi.z && n > 1; ++z) {
    if (!rows.slab(float(z))) continue;
    for (int y = lo.y; y <= hi.y; ++y) {
      float s0, s1;
      if (!row_span(rows, float(y), s0, s1)) continue;
      const int x0 = std::max(int(std::ceil(s0)), lo.x), x1 = std::min(int(std::floor(s1)), hi.x);
      if (x0 > x1) continue;
      const float Y = lv.y[size_t(y)], Z = lv.z[size_t(z)];
      b.row(Y, Z);
      for (int x = x0; x <= x1; ++x) {
        const float X = lv.x[size_t(x)];
        const uint32_t m = ball_node_lanes(b, X, margin);
        if (!m) continue;
        const glm::ivec3 node(x, y, z);
        const float v = brick(L, l, node).v[local(node)];
        note_candidate(set, m, v);
        cand.push_back({glm::vec3(X, Y, Z), v, m});
      }
    }
  }

  // Where a point's candidates all hold one value, so does the mean of any
  // non-empty subset: no segment is traced. A point without candidates takes
  // the value every node of its ball's box holds where there is one (the
  // box's bricks all uniform and equal), else its own ray's. The box test
  // runs here, for the few empty sets, not before the candidates: where a
  // point needs rule (2) its box is almost never uniform (docs/benchmarks.md,
  // "A lone point's candidates; the box test moved").
  uint32_t trace = 0;
  for (int k = 0; k < n; ++k) {
    Estimate& ek = *e[k];
    if (set.count[k] > 0 && !((set.mixed >> k) & 1u)) {
      ek.path = Path::Uniform;
      ek.nodes = set.count[k];
      ek.visibility = set.first[k];
    } else if (set.count[k] == 0) {
      glm::ivec3 blo, bhi;
      ball_box(L, sp[k]->p, ek.radius, blo, bhi);
      const float v0 = box_value(L, l, blo, bhi);
      ek.path = v0 == v0 ? Path::Uniform : Path::Empty;
      ek.visibility = v0 == v0 ? v0 : T_own[k];
    } else {
      trace |= 1u << k;
    }
  }
  if (!trace) return;

  // The segment rays, node by node (hits within the node tolerance of the
  // node not counted); a packet's lanes are any points' rays.
  glm::vec3 o[16];
  for (int k = 0; k < n; ++k) o[k] = offset_origin(sp[k]->p, sp[k]->ngf, sp[k]->scale);
  // Who shares whose segments (in stream groups few: their normals scatter).
  int rep[16];
  uint32_t members[16] = {};
  share_rays(sp, o, trace, share ? float(kShareSegment * h) : 0.0f, margin, rep, members);
  // ray(k, who, dir, tfar, value) for each cluster's segment to each
  // candidate of its traced lanes `who`, from its first lane k (alone: who
  // is k's bit), in the candidates' order (hits within the node tolerance of
  // the node not counted; a segment shorter than that is no ray).
  auto for_each_segment = [&](auto&& ray) {
    for (const Candidate& c : cand)
      for (uint32_t m = c.lanes & trace; m;) {
        const int k = rep[__builtin_ctz(m)];
        const uint32_t who = m & members[k];
        m &= ~who;
        const glm::vec3 seg = c.x - o[k];
        const float len = glm::length(seg);
        if (!(len > margin)) continue;
        ray(k, who, seg * (1.0f / len), len - margin, c.v);
      }
  };
  if (stream) {
    std::array<int, 16> at{};
    for (uint32_t m = trace; m; m &= m - 1) {
      const int k = __builtin_ctz(m);
      at[size_t(k)] = int(stream->points.size());
      stream->points.push_back({e[k], T_own[k]});
    }
    const int gi = int(stream->groups.size());
    stream->groups.push_back(at);
    uint64_t shared = 0;
    for_each_segment([&](int k, uint32_t who, glm::vec3 dir, float tfar, float v) {
      RTCRay r;
      r.org_x = o[k].x, r.org_y = o[k].y, r.org_z = o[k].z, r.tnear = 0.0f;
      r.dir_x = dir.x, r.dir_y = dir.y, r.dir_z = dir.z, r.time = 0.0f;
      r.tfar = tfar, r.mask = 0xFFFFFFFFu, r.id = 0, r.flags = 0;
      stream->rays.push_back(r);
      stream->vals.push_back(v), stream->owner.push_back(gi), stream->who.push_back(who);
      shared += uint64_t(__builtin_popcount(who) - 1);
    });
    segment_tests_shared_ += shared;
    return;
  }
  alignas(64) RTCRay16 rays;
  alignas(64) int valid[16];
  float vals[16];
  uint32_t owner[16];
  int lanes = 0;
  double sum[16] = {};
  int hits[16] = {};
  uint64_t tests = 0, shared = 0;
  auto flush = [&] {
    if (!lanes) return;
    for (int k = lanes; k < 16; ++k) {
      // Unused lanes copy lane 0, masked off: Debian's Embree asserts on garbage.
      rays.org_x[k] = rays.org_x[0], rays.org_y[k] = rays.org_y[0], rays.org_z[k] = rays.org_z[0];
      rays.dir_x[k] = rays.dir_x[0], rays.dir_y[k] = rays.dir_y[0], rays.dir_z[k] = rays.dir_z[0];
      rays.tnear[k] = 0.0f, rays.tfar[k] = rays.tfar[0];
      rays.time[k] = 0.0f, rays.mask[k] = 0xFFFFFFFFu, rays.flags[k] = 0;
      valid[k] = 0;
    }
    kernel_.occluded16(valid, rays, /*see_transparent=*/true, /*coherent=*/false);
    for (int j = 0; j < lanes; ++j)
      if (rays.tfar[j] >= 0.0f)
        for (uint32_t m = owner[j]; m; m &= m - 1) {
          const int k = __builtin_ctz(m);
          sum[k] += vals[j], ++hits[k];
        }
    tests += uint64_t(lanes);
    lanes = 0;
  };
  for_each_segment([&](int k, uint32_t who, glm::vec3 dir, float tfar, float v) {
    const int j = lanes;
    rays.org_x[j] = o[k].x, rays.org_y[j] = o[k].y, rays.org_z[j] = o[k].z;
    rays.dir_x[j] = dir.x, rays.dir_y[j] = dir.y, rays.dir_z[j] = dir.z;
    rays.tnear[j] = 0.0f, rays.tfar[j] = tfar;
    rays.time[j] = 0.0f, rays.mask[j] = 0xFFFFFFFFu, rays.flags[j] = 0;
    valid[j] = -1;
    vals[j] = v, owner[j] = who;
    shared += uint64_t(__builtin_popcount(who) - 1);
    if (++lanes == 16) flush();
  });
  flush();
  rc.segment += tests;
  segment_tests_ += tests;
  segment_tests_shared_ += shared;
  for (int k = 0; k < n; ++k) {
    if (!((trace >> k) & 1u)) continue;
    Estimate& ek = *e[k];
    ek.nodes = hits[k];
    if (hits[k] == 0) {
      ek.path = Path::Empty;
      ek.visibility = T_own[k];
    } else {
      ek.visibility = float(sum[k] / hits[k]);
    }
  }
}

}  // namespace lmm
