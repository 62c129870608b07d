#include "backends/vk_shadowvolume/sv_geometry.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace lmm::sv {

namespace {

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

void push(VolumeMesh& m, const Vec3& p, double w) {
  m.vertices.insert(m.vertices.end(), {float(p[0]), float(p[1]), float(p[2]), float(w)});
}

// Ray from `o` along `d` against one triangle: +1 a clean crossing, 0 a clean
// miss, -1 too close to an edge or vertex to call (the caller tries another d).
int crossing(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e1 = sub(b, a), e2 = sub(c, a);
  const Vec3 p = cross(d, e2);
  const double det = dot(e1, p);
  const double scale = norm(e1) * norm(e2) * norm(d);
  if (std::abs(det) <= 1e-12 * scale) return 0;  // parallel to a plane not holding o
  const Vec3 s = sub(o, a);
  const double u = dot(s, p) / det;
  const Vec3 q = cross(s, e1);
  const double v = dot(d, q) / det;
  const double t = dot(e2, q) / det;
  const double w = 1.0 - u - v;
  const double m = std::min({u, v, w});
  const double margin = 1e-6;
  if (t <= 0.0) return 0;
  if (m > margin) return 1;
  if (m > -margin) return -1;
  return 0;
}

}  // namespace

bool plane_holds(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p) {
  const Vec3 n = cross(sub(b, a), sub(c, a));
  const double nn = norm(n);
  if (nn == 0.0) return true;
  const double d = dot(n, sub(p, a)) / nn;
  const double size = std::max({norm(sub(b, a)), norm(sub(c, a)), norm(sub(p, a))});
  return std::abs(d) <= 1e-9 * size;
}

VolumeMesh per_triangle_volume(const Triangles& tris, const Vec3& L) {
  VolumeMesh m;
  // Vertices by position, so that equal points (from any object) are one
  // vertex and their far copies one direction.
  std::map<Vec3, uint32_t> ids;
  auto vertex = [&](const Vec3& p) {
    auto [it, fresh] = ids.emplace(p, uint32_t(ids.size()));
    if (fresh) {
      push(m, p, 1.0);
      const Vec3 d = sub(p, L);
      const double n = norm(d);
      push(m, {d[0] / n, d[1] / n, d[2] / n}, 0.0);
    }
    return 2 * it->second;  // the finite vertex; +1 is its point at infinity
  };
  // Net multiplicity of each undirected edge over the caps' directed edges.
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (size_t i = 0; i < tris.a.size(); ++i) {
    Vec3 a = tris.a[i], b = tris.b[i], c = tris.c[i];
    if (plane_holds(a, b, c, L)) {
      ++m.coplanar_skipped;
      continue;
    }
    // Near cap wound counter-clockwise seen from the light (= from outside).
    if (dot(cross(sub(b, a), sub(c, a)), sub(L, a)) < 0.0) std::swap(b, c);
    const uint32_t v[3] = {vertex(a), vertex(b), vertex(c)};
    m.indices.insert(m.indices.end(), {v[0], v[1], v[2], v[2] + 1, v[1] + 1, v[0] + 1});
    for (int e = 0; e < 3; ++e) {
      const uint32_t p = v[e], q = v[(e + 1) % 3];
      if (p < q) ++edges[{p, q}];
      else --edges[{q, p}];
    }
  }
  // The side quads of the per-triangle volumes: those over an edge shared
  // with opposite directions cancel exactly (as chains), so only the net
  // edges are drawn: the silhouette, with multiplicity. (Drawing both copies
  // of a cancelling pair would make their rounding decide nodes on them.)
  for (const auto& [e, mult] : edges) {
    const uint32_t p = mult > 0 ? e.first : e.second, q = mult > 0 ? e.second : e.first;
    for (int k = 0; k < std::abs(mult); ++k)
      m.indices.insert(m.indices.end(), {p, p + 1, q + 1, p, q + 1, q});
  }
  return m;
}

ViewDir choose_view(const Triangles& tris, const Vec3& L, int axis, int sign, int prefer) {
  static const double shears[][2] = {{0, 0},           {0.0731, 0.0419},  {-0.0617, 0.0853},
                                     {0.1113, -0.0934}, {-0.1371, -0.1209}, {0.2017, 0.1553},
                                     {-0.2311, 0.1879}, {0.0291, -0.2473}};
  ViewDir best;
  best.axis = axis;
  for (bool strict : {true, false})
  for (const auto& sh : shears)
    for (int s : {prefer, -prefer}) {
      if (sign != 0 && s != sign) continue;
      ++best.tried;
      Vec3 d{0, 0, 0};
      d[axis] = s, d[axis_b(axis)] = sh[0], d[axis_c(axis)] = sh[1];
      const Vec3 nd{-d[0], -d[1], -d[2]};
      int count = 0;
      bool clear = true;
      for (size_t i = 0; i < tris.a.size() && clear; ++i) {
        const int f = crossing(L, d, tris.a[i], tris.b[i], tris.c[i]);
        const int r = crossing(L, nd, tris.a[i], tris.b[i], tris.c[i]);
        if (plane_holds(tris.a[i], tris.b[i], tris.c[i], L)) {
          // Left out by the contract only if exactly coplanar, which the
          // grid-unit doubles cannot tell: a direction that meets such a
          // triangle is refused, unless every direction does (pass 2).
          if (strict && (f != 0 || r != 0)) clear = false;
          continue;
        }
        if (f < 0 || r < 0) clear = false;
        count += f > 0;
      }
      if (!clear) continue;
      best.sign = s, best.shear[0] = sh[0], best.shear[1] = sh[1];
      best.far_count = count;
      best.ok = true;
      return best;
    }
  return best;
}

}  // namespace lmm::sv
