// silhouette/: the counting contract against a brute-force reference.
//
// For many random sample points P, the number of input triangles the open
// segment P -> light crosses (double-precision segment/triangle test; a
// triangle whose plane holds the light is left out, the tie-break of
// silhouette.h) must equal the winding number of the returned Volume around P.
// The winding number is computed as a generalized winding number (sum of the
// signed solid angles of the volume's triangles / 4 pi) after replacing every
// vertex at infinity (x, y, z, 0) by light + D * (x, y, z) / |(x, y, z)| with D
// far beyond all sample points, which makes the volume a finite closed surface
// that is unchanged near the samples.
//
// Skipped samples (never counted as passes): points within 1e-6 of a volume
// face or of an input triangle, and segments passing within 1e-9 (barycentric)
// of a triangle's edge; each test requires that at least 90% of its samples
// were evaluated. The hard cases are named hard.silhouette.* (ctest -R '^hard\.').
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <array>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>

#include "core/scene.h"
#include "silhouette/silhouette.h"

using namespace lmm::silhouette;

namespace {

using V3 = std::array<double, 3>;

V3 sub(V3 a, V3 b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
V3 add(V3 a, V3 b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
V3 mul(V3 a, double s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
double dot(V3 a, V3 b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
V3 cross(V3 a, V3 b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double len(V3 a) {
  return std::sqrt(dot(a, a));
}
// Six times the signed volume of (a, b, c, d): > 0 when d is on the side the
// normal (b - a) x (c - a) points to.
double orient(V3 a, V3 b, V3 c, V3 d) {
  return dot(cross(sub(b, a), sub(c, a)), sub(d, a));
}

using Tri = std::array<V3, 3>;

// One mesh as the library takes it.
struct Mesh {
  std::vector<float> pos;
  std::vector<uint32_t> idx;
  uint32_t vert(V3 p) {
    for (double x : p) pos.push_back(static_cast<float>(x));
    return static_cast<uint32_t>(pos.size() / 3 - 1);
  }
  void tri(V3 a, V3 b, V3 c) {  // fresh vertices: welding must join them
    const uint32_t i = vert(a), j = vert(b), k = vert(c);
    idx.insert(idx.end(), {i, j, k});
  }
};

// An axis-aligned box, 12 triangles counter-clockwise seen from outside; the
// face whose outward normal is `skip` (e.g. {0, 0, 1}) is left out.
Mesh box(V3 lo, V3 hi, V3 skip = {0, 0, 0}) {
  Mesh m;
  uint32_t c[8];
  for (int i = 0; i < 8; ++i)
    c[i] = m.vert({i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]});
  // Faces as corner quads (counter-clockwise from outside) with their normals.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  const V3 normals[6] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0}};
  for (int f = 0; f < 6; ++f) {
    if (normals[f] == skip) continue;
    const int* q = faces[f];
    m.idx.insert(m.idx.end(), {c[q[0]], c[q[1]], c[q[2]], c[q[0]], c[q[2]], c[q[3]]});
  }
  return m;
}

std::vector<Tri> triangles_of(const std::vector<Mesh>& meshes) {
  std::vector<Tri> out;
  for (const Mesh& m : meshes)
    for (size_t t = 0; t + 2 < m.idx.size(); t += 3) {
      Tri tr;
      for (int k = 0; k < 3; ++k) {
        const float* p = &m.pos[3 * m.idx[t + k]];
        tr[k] = {p[0], p[1], p[2]};
      }
      out.push_back(tr);
    }
  return out;
}

// Distance from p to the segment ab.
double dist_segment(V3 p, V3 a, V3 b) {
  const V3 ab = sub(b, a);
  const double l2 = dot(ab, ab);
  const double t = l2 > 0 ? std::clamp(dot(sub(p, a), ab) / l2, 0.0, 1.0) : 0.0;
  return len(sub(p, add(a, mul(ab, t))));
}

// Distance from p to the (closed) triangle; degenerate triangles by edges.
double dist_triangle(V3 p, const Tri& t) {
  const V3 n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
  const double nl = len(n);
  double d = std::min(
      {dist_segment(p, t[0], t[1]), dist_segment(p, t[1], t[2]), dist_segment(p, t[2], t[0])});
  if (nl > 0) {
    const double h = dot(sub(p, t[0]), n) / nl;
    const V3 q = sub(p, mul(n, h / nl));  // projection onto the plane
    bool inside = true;
    for (int k = 0; k < 3; ++k)
      inside = inside && dot(cross(sub(t[(k + 1) % 3], t[k]), sub(q, t[k])), n) >= 0;
    if (inside) d = std::min(d, std::abs(h));
  }
  return d;
}

enum class Cross { No, Yes, Ambiguous };

// det[a - q, b - q, c - q]: the side of plane abc that q is on (up to a fixed
// sign). Taken relative to q, so q equal to a vertex gives exactly 0.
double side_of(const Tri& t, V3 q) {
  return dot(sub(t[0], q), cross(sub(t[1], q), sub(t[2], q)));
}

// Does the open segment p -> light cross triangle t? Triangles whose plane
// holds the light (exactly, in double: the test inputs are exact there, and a
// light on a vertex gives exactly 0) are left out, as the contract says.
Cross crosses(V3 p, V3 light, const Tri& t) {
  if (cross(sub(t[1], t[0]), sub(t[2], t[0])) == V3{0, 0, 0}) return Cross::No;  // zero area
  const double op = side_of(t, p), ol = side_of(t, light);
  if (ol == 0 || op == 0 || (op > 0) == (ol > 0)) return Cross::No;
  const double w0 = orient(p, light, t[1], t[2]), w1 = orient(p, light, t[2], t[0]),
               w2 = orient(p, light, t[0], t[1]);
  const double sum = w0 + w1 + w2;
  if (sum == 0) return Cross::Ambiguous;
  const double l0 = w0 / sum, l1 = w1 / sum, l2 = w2 / sum;
  if (std::min({std::abs(l0), std::abs(l1), std::abs(l2)}) < 1e-9) return Cross::Ambiguous;
  return l0 > 0 && l1 > 0 && l2 > 0 ? Cross::Yes : Cross::No;
}

// The volume's triangles with vertices at infinity pulled in to distance D.
std::vector<Tri> finite_volume(const Volume& vol, V3 light, double D) {
  std::vector<Tri> out;
  for (size_t i = 0; i + 2 < vol.indices.size(); i += 3) {
    Tri t;
    for (int k = 0; k < 3; ++k) {
      const float* v = &vol.vertices[4 * size_t{vol.indices[i + k]}];
      const V3 p{v[0], v[1], v[2]};
      if (v[3] == 1.0f) {
        t[k] = p;
      } else {
        REQUIRE(v[3] == 0.0f);
        REQUIRE(len(p) > 0);  // a used vertex at infinity needs a direction
        t[k] = add(light, mul(p, D / len(p)));
      }
    }
    out.push_back(t);
  }
  return out;
}

// Generalized winding number (Van Oosterom & Strackee solid angles).
double winding(V3 p, const std::vector<Tri>& tris) {
  double sum = 0;
  for (const Tri& t : tris) {
    const V3 a = sub(t[0], p), b = sub(t[1], p), c = sub(t[2], p);
    const double la = len(a), lb = len(b), lc = len(c);
    const double num = dot(a, cross(b, c));
    const double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    sum += 2.0 * std::atan2(num, den);
  }
  return sum / (4.0 * M_PI);
}

// Every directed edge of the volume is matched by the opposite one as often:
// the surface is closed (combinatorially), whatever the input was.
bool closed(const Volume& vol) {
  std::map<std::pair<uint32_t, uint32_t>, int> bal;
  for (size_t i = 0; i + 2 < vol.indices.size(); i += 3)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = vol.indices[i + k], b = vol.indices[i + (k + 1) % 3];
      if (a < b)
        ++bal[{a, b}];
      else
        --bal[{b, a}];
    }
  for (const auto& [e, n] : bal)
    if (n != 0) return false;
  return true;
}

struct Result {
  int samples = 0, evaluated = 0, mismatches = 0, shadowed = 0, max_count = 0;
};

// Samples points in the bounding box of the geometry and the light, grown by
// `grow` times its size on every side, and compares counts with windings.
Result check_contract(const std::vector<Mesh>& meshes, V3 light, int samples = 2000,
                      double grow = 0.5, bool box_holds_light = true) {
  std::vector<MeshView> views;
  for (const Mesh& m : meshes) views.push_back({m.pos, m.idx});
  const auto topo = Topology::build(views);
  const float lf[3] = {float(light[0]), float(light[1]), float(light[2])};
  const Volume vol = shadow_volume(*topo, lf);
  REQUIRE(vol.vertices.size() % 4 == 0);
  REQUIRE(vol.indices.size() % 3 == 0);
  CHECK(vol.indices.size() / 3 == vol.stats.side_triangles + vol.stats.cap_triangles);
  CHECK(closed(vol));

  const std::vector<Tri> input = triangles_of(meshes);
  // Sample boxes: the geometry and the light together, or each mesh's own
  // box (scattered objects), grown by `grow` times the box's diagonal.
  auto bounds = [](const std::vector<Tri>& tris, std::array<V3, 2> b) {
    for (const Tri& t : tris)
      for (const V3& p : t)
        for (int k = 0; k < 3; ++k)
          b[0][k] = std::min(b[0][k], p[k]), b[1][k] = std::max(b[1][k], p[k]);
    return b;
  };
  auto grown = [grow](std::array<V3, 2> b) {
    const double ext = len(sub(b[1], b[0]));
    for (int k = 0; k < 3; ++k) b[0][k] -= grow * ext, b[1][k] += grow * ext;
    return b;
  };
  std::vector<std::array<V3, 2>> boxes;
  const std::array<V3, 2> all = bounds(input, {light, light});
  if (box_holds_light) {
    boxes.push_back(grown(all));
  } else {
    for (const Mesh& m : meshes) {
      const std::vector<Tri> tris = triangles_of({m});
      if (!tris.empty()) boxes.push_back(grown(bounds(tris, {tris[0][0], tris[0][0]})));
    }
  }
  // Far beyond every sample: the grown box of everything, a million times over.
  const std::vector<Tri> vtris =
      finite_volume(vol, light, 1e6 * (1 + 2 * grow) * len(sub(all[1], all[0])));

  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Result r;
  for (r.samples = 0; r.samples < samples; ++r.samples) {
    const auto& [lo, hi] = boxes[r.samples % boxes.size()];
    V3 p;
    for (int k = 0; k < 3; ++k) p[k] = lo[k] + (hi[k] - lo[k]) * u(rng);
    bool skip = false;
    for (const Tri& t : input) skip = skip || dist_triangle(p, t) < 1e-6;
    for (const Tri& t : vtris) skip = skip || dist_triangle(p, t) < 1e-6;
    int count = 0;
    for (const Tri& t : input) {
      const Cross c = crosses(p, light, t);
      skip = skip || c == Cross::Ambiguous;
      count += c == Cross::Yes;
    }
    if (skip) continue;
    ++r.evaluated;
    const double w = winding(p, vtris);
    if (std::abs(w - count) > 1e-6) {
      if (r.mismatches < 5)
        UNSCOPED_INFO("P = (" << p[0] << ", " << p[1] << ", " << p[2] << "): " << count
                              << " crossings, winding " << w);
      ++r.mismatches;
    }
    r.shadowed += count > 0;
    r.max_count = std::max(r.max_count, count);
  }
  return r;
}

// The common acceptance: no mismatch, few skips, a non-trivial shadow.
void require_contract(const Result& r, int min_max_count) {
  INFO(r.evaluated << " of " << r.samples << " samples evaluated, " << r.shadowed
                   << " shadowed, max crossings " << r.max_count);
  CHECK(r.mismatches == 0);
  CHECK(r.evaluated >= 0.9 * r.samples);
  CHECK(r.shadowed >= r.evaluated / 50);
  CHECK(r.max_count >= min_max_count);
}

std::unique_ptr<Topology> topology_of(const std::vector<Mesh>& meshes) {
  std::vector<MeshView> views;
  for (const Mesh& m : meshes) views.push_back({m.pos, m.idx});
  return Topology::build(views);
}

}  // namespace

TEST_CASE("silhouette.closed_cube: counting contract", "[silhouette]") {
  const std::vector<Mesh> m{box({-1, -1, -1}, {1, 1, 1})};
  const auto topo = topology_of(m);
  CHECK(topo->stats().triangles == 12);
  CHECK(topo->stats().edges == 18);  // 12 cube edges + 6 face diagonals
  CHECK(topo->stats().boundary_edges == 0);
  CHECK(topo->stats().non_manifold_edges == 0);
  require_contract(check_contract(m, {3.1, 2.3, 1.7}), 2);
}

TEST_CASE("hard.silhouette.open_box: top face missing", "[silhouette]") {
  const std::vector<Mesh> m{box({-1, -1, -1}, {1, 1, 1}, {0, 0, 1})};
  CHECK(topology_of(m)->stats().boundary_edges == 4);
  // From above (looking into the box) and from the side.
  require_contract(check_contract(m, {0.3, 0.2, 4.1}), 1);
  require_contract(check_contract(m, {3.1, 0.4, 0.7}), 2);
}

TEST_CASE("silhouette.single_triangle: lit from either side", "[silhouette]") {
  Mesh m;
  m.tri({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  const auto topo = topology_of({m});
  CHECK(topo->stats().boundary_edges == 3);
  // Light on either side: the output must not depend on the winding.
  require_contract(check_contract({m}, {0.2, 0.3, 1.5}), 1);
  require_contract(check_contract({m}, {0.2, 0.3, -1.5}), 1);
  const float L[3] = {0.2f, 0.3f, 1.5f};
  const Volume vol = shadow_volume(*topo, L);
  CHECK(vol.stats.silhouette_edges == 3);
  CHECK(vol.stats.side_triangles == 6);
  CHECK(vol.stats.cap_triangles == 2);
}

TEST_CASE("hard.silhouette.non_manifold_edge", "[silhouette]") {
  SECTION("three triangles on one edge") {
    Mesh m;
    m.tri({0, 0, 0}, {0, 0, 1}, {1, 0, 0});
    m.tri({0, 0, 0}, {0, 0, 1}, {0, 1, 0});
    m.tri({0, 0, 1}, {-0.0, 0, -0.0}, {-0.7, -0.7, 0.2});  // -0 welds with +0
    CHECK(topology_of({m})->stats().non_manifold_edges == 1);
    require_contract(check_contract({m}, {2.3, 1.9, 0.45}), 2);
    require_contract(check_contract({m}, {-1.3, 2.9, 0.6}), 1);
  }
  SECTION("two cubes sharing an edge (four triangles on it), one mesh") {
    Mesh a = box({0, 0, 0}, {1, 1, 1});
    const Mesh b = box({1, 1, 0}, {2, 2, 1});
    const uint32_t base = static_cast<uint32_t>(a.pos.size() / 3);
    a.pos.insert(a.pos.end(), b.pos.begin(), b.pos.end());
    for (uint32_t i : b.idx) a.idx.push_back(base + i);
    const auto topo = topology_of({a});
    CHECK(topo->stats().non_manifold_edges == 1);
    require_contract(check_contract({a}, {3.3, -1.1, 0.5}), 2);
    require_contract(check_contract({a}, {1.7, 0.4, 0.45}), 2);  // between the cubes
  }
}

TEST_CASE("hard.silhouette.inconsistent_orientation", "[silhouette]") {
  SECTION("cube with every other triangle flipped") {
    Mesh m = box({-1, -1, -1}, {1, 1, 1});
    for (size_t t = 0; t < m.idx.size(); t += 6) std::swap(m.idx[t + 1], m.idx[t + 2]);
    require_contract(check_contract({m}, {3.1, 2.3, 1.7}), 2);
  }
  SECTION("random soup of intersecting triangles, random windings") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Mesh m;
    for (int t = 0; t < 40; ++t) {
      const V3 c{u(rng), u(rng), u(rng)};
      m.tri(add(c, {0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng)}),
            add(c, {0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng)}),
            add(c, {0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng)}));
    }
    // Also share some edges between random triangles (fans over a common edge).
    for (int t = 0; t < 10; ++t) m.tri({0, 0, 0}, {0.5, 0.5, 0.5}, {u(rng), u(rng), u(rng)});
    CHECK(topology_of({m})->stats().non_manifold_edges == 1);
    require_contract(check_contract({m}, {2.5, 0.3, -0.4}, 1500), 3);
    require_contract(check_contract({m}, {0.1, 0.2, 0.05}, 1500), 3);  // light inside the soup
    // The light exactly on a vertex of the soup and on a fan triangle's vertex.
    const float* v = &m.pos[3 * 7];
    require_contract(check_contract({m}, {v[0], v[1], v[2]}, 1500), 3);
    require_contract(check_contract({m}, {0.5, 0.5, 0.5}, 1500), 3);
  }
}

TEST_CASE("hard.silhouette.degenerate_triangles", "[silhouette]") {
  Mesh m = box({-1, -1, -1}, {1, 1, 1});
  const uint32_t a = m.vert({0, 0, 3}), b = m.vert({1, 1, 3}), c = m.vert({2, 2, 3});
  const uint32_t a2 = m.vert({0, 0, 3});  // same position as a, another index
  m.idx.insert(m.idx.end(), {a, a, b});   // repeated index
  m.idx.insert(m.idx.end(), {a, b, c});   // collinear
  m.idx.insert(m.idx.end(), {a, a2, c});  // repeated position
  const auto topo = topology_of({m});
  CHECK(topo->stats().degenerate_dropped == 3);
  CHECK(topo->stats().triangles == 12);
  require_contract(check_contract({m}, {3.1, 2.3, 1.7}), 2);
  require_contract(check_contract({m}, {3.0, 3.0, 3.0}), 2);  // light on the degenerate line
}

TEST_CASE("hard.silhouette.light_coplanar_with_face", "[silhouette]") {
  const std::vector<Mesh> m{box({-1, -1, -1}, {1, 1, 1})};
  const auto topo = topology_of(m);
  SECTION("light in the plane of the top face") {
    const float L[3] = {3.0f, 0.25f, 1.0f};
    CHECK(shadow_volume(*topo, L).stats.coplanar_skipped == 2);
    require_contract(check_contract(m, {3.0, 0.25, 1.0}), 2);
  }
  SECTION("light on the line of an edge: two face planes hold it") {
    const float L[3] = {3.0f, 1.0f, 1.0f};
    CHECK(shadow_volume(*topo, L).stats.coplanar_skipped == 4);
    require_contract(check_contract(m, {3.0, 1.0, 1.0}), 2);
  }
  SECTION("light in the plane of a face diagonal and of a face") {
    const float L[3] = {-3.0f, -3.0f, 1.0f};
    CHECK(shadow_volume(*topo, L).stats.coplanar_skipped == 2);
    require_contract(check_contract(m, {-3.0, -3.0, 1.0}), 2);
  }
}

TEST_CASE("hard.silhouette.light_on_vertex", "[silhouette]") {
  const std::vector<Mesh> m{box({-1, -1, -1}, {1, 1, 1})};
  const auto topo = topology_of(m);
  // The light on the (convex) cube's surface: a segment from it crosses at
  // most one face, the one where it leaves the cube.
  SECTION("on a cube corner") {
    const float L[3] = {1.0f, 1.0f, 1.0f};
    CHECK(shadow_volume(*topo, L).stats.coplanar_skipped == 6);
    require_contract(check_contract(m, {1.0, 1.0, 1.0}), 1);
  }
  SECTION("on an edge's midpoint") {
    const float L[3] = {1.0f, 0.0f, 1.0f};
    CHECK(shadow_volume(*topo, L).stats.coplanar_skipped == 4);
    require_contract(check_contract(m, {1.0, 0.0, 1.0}), 1);
  }
  SECTION("inside a face") {
    const float L[3] = {1.0f, 0.25f, -0.5f};
    CHECK(shadow_volume(*topo, L).stats.coplanar_skipped == 2);
    require_contract(check_contract(m, {1.0, 0.25, -0.5}), 1);
  }
}

TEST_CASE("hard.silhouette.light_inside_closed_mesh", "[silhouette]") {
  const std::vector<Mesh> m{box({-1, -1, -1}, {1, 1, 1})};
  const Result r = check_contract(m, {0.1, -0.2, 0.3});
  require_contract(r, 1);
  CHECK(r.max_count == 1);  // every outside point is behind exactly one face
}

TEST_CASE("hard.silhouette.overlapping_meshes", "[silhouette]") {
  const std::vector<Mesh> m{box({-1, -1, -1}, {1, 1, 1}), box({0, -0.5, -0.5}, {2, 0.5, 1.5})};
  require_contract(check_contract(m, {4.1, 0.3, 0.2}), 4);
  require_contract(check_contract(m, {0.5, 0.1, 0.2}), 2);  // light inside both
  SECTION("the same cube twice: faces counted with their multiplicity") {
    const std::vector<Mesh> twice{box({-1, -1, -1}, {1, 1, 1}), box({-1, -1, -1}, {1, 1, 1})};
    require_contract(check_contract(twice, {3.1, 2.3, 1.7}), 4);
  }
}

TEST_CASE("silhouette.cube_loop: silhouette_edges of a cube from a generic light", "[silhouette]") {
  const auto topo = topology_of({box({-1, -1, -1}, {1, 1, 1})});
  const float L[3] = {5.0f, 4.0f, 3.0f};  // sees the +x, +y and +z faces
  const std::vector<SilhouetteEdge> edges = silhouette_edges(*topo, L);
  // The silhouette is the hexagon of cube edges between a lit and an unlit
  // face: those not at corner (1, 1, 1) nor at corner (-1, -1, -1).
  using P3 = std::array<float, 3>;
  std::set<std::pair<P3, P3>> expected, got;
  auto key = [](P3 a, P3 b) { return a < b ? std::pair{a, b} : std::pair{b, a}; };
  for (int i = 0; i < 8; ++i)
    for (int k = 0; k < 3; ++k) {
      if (i & (1 << k)) continue;
      const int j = i | (1 << k);  // cube edge i - j along axis k
      if (i == 0 || j == 7) continue;
      auto corner = [](int c) {
        return P3{c & 1 ? 1.f : -1.f, c & 2 ? 1.f : -1.f, c & 4 ? 1.f : -1.f};
      };
      expected.insert(key(corner(i), corner(j)));
    }
  REQUIRE(expected.size() == 6);
  std::map<P3, int> out_deg, in_deg;
  for (const SilhouetteEdge& e : edges) {
    const P3 a{e.a[0], e.a[1], e.a[2]}, b{e.b[0], e.b[1], e.b[2]};
    got.insert(key(a, b));
    // A closed mesh: each silhouette edge bounds two faces' volumes.
    CHECK(std::abs(e.multiplicity) == 2);
    // Directed as the light-facing face runs it, the edges form one loop.
    ++out_deg[e.multiplicity > 0 ? a : b];
    ++in_deg[e.multiplicity > 0 ? b : a];
  }
  CHECK(edges.size() == 6);
  CHECK(got == expected);
  CHECK(out_deg.size() == 6);
  for (const auto& [p, n] : out_deg) CHECK((n == 1 && in_deg[p] == 1));
  // The Volume reports the same edges.
  CHECK(shadow_volume(*topo, L).stats.silhouette_edges == 6);
  CHECK(shadow_volume(*topo, L).stats.side_triangles == 6 * 2 * 2);
}

TEST_CASE("silhouette.bad_input: a clear error", "[silhouette]") {
  Mesh m;
  m.tri({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  m.idx.push_back(0);
  m.idx.push_back(1);
  m.idx.push_back(7);  // out of range
  const std::vector<MeshView> views{{m.pos, m.idx}};
  CHECK_THROWS_WITH(Topology::build(views),
                    Catch::Contains("mesh 0") && Catch::Contains("triangle 1 uses vertex 7"));
  Mesh nan = m;
  nan.idx.resize(3);
  nan.pos[4] = std::nanf("");
  const std::vector<MeshView> nviews{{nan.pos, nan.idx}};
  CHECK_THROWS_WITH(Topology::build(nviews), Catch::Contains("vertex 1 is not finite"));
  const auto topo = Topology::build(std::vector<MeshView>{{m.pos, std::span(m.idx).first(3)}});
  const float bad_light[3] = {0, std::numeric_limits<float>::infinity(), 0};
  CHECK_THROWS_WITH(shadow_volume(*topo, bad_light),
                    Catch::Contains("light position is not finite"));
  CHECK_THROWS_WITH(silhouette_edges(*topo, bad_light), Catch::Contains("not finite"));
  // No meshes at all: an empty volume, no crash.
  const auto empty = Topology::build({});
  const float L[3] = {0, 0, 0};
  CHECK(shadow_volume(*empty, L).indices.empty());
}

// Real meshes (seams, welded vertices, many shared edges): the garden
// benchmark scene's small objects (under 3000 triangles each, up to about 6000
// in all; not the ground, whose size would thin out the samples), lit by its
// first light, sampled in their bounding box.
TEST_CASE("silhouette.garden_meshes: counting contract on real meshes", "[silhouette]") {
  const lmm::Scene scene = lmm::load_scene(LMM_SCENES_DIR "/garden.json");
  REQUIRE(!scene.lights.empty());
  std::vector<Mesh> meshes;
  size_t tris = 0;
  for (const lmm::Object& o : scene.objects) {
    if (o.name == "ground" || o.triangles.size() > 3000 || tris > 6000) continue;
    Mesh m;
    for (const auto& p : o.positions) m.pos.insert(m.pos.end(), {p.x, p.y, p.z});
    for (const auto& t : o.triangles) m.idx.insert(m.idx.end(), {t.x, t.y, t.z});
    tris += o.triangles.size();
    meshes.push_back(std::move(m));
  }
  const auto& L = scene.lights[0].position;
  INFO(meshes.size() << " objects, " << tris << " triangles");
  REQUIRE(tris > 1000);
  require_contract(check_contract(meshes, {L.x, L.y, L.z}, 300, 0.1, false), 2);
}

// Timing on the whole garden scene (hidden: run with "[.silhouette-bench]").
TEST_CASE("silhouette.garden_timing", "[.silhouette-bench]") {
  const lmm::Scene scene = lmm::load_scene(LMM_SCENES_DIR "/garden.json");
  std::vector<MeshView> views;
  for (const lmm::Object& o : scene.objects)
    views.push_back({std::span<const float>(&o.positions[0].x, 3 * o.positions.size()),
                     std::span<const uint32_t>(&o.triangles[0].x, 3 * o.triangles.size())});
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  const auto topo = Topology::build(views);
  const double build_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const auto& s = topo->stats();
  WARN("garden: " << s.triangles << " triangles, " << s.edges << " edges, " << s.boundary_edges
                  << " boundary, " << s.non_manifold_edges << " non-manifold, "
                  << s.degenerate_dropped << " degenerate; build " << build_ms << " ms");
  // Side by side, interleaved: one thread vs all, a fresh Volume per call vs
  // one reused (no reallocation). Median and range over the repetitions.
  auto ms_of = [](auto&& f) {
    const auto start = Clock::now();
    f();
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  };
  for (const lmm::PointLight& light : scene.lights) {
    const float L[3] = {light.position.x, light.position.y, light.position.z};
    std::map<std::string, std::vector<double>> ms;
    Volume reused = shadow_volume(*topo, L), vol;
    for (int rep = 0; rep < 9; ++rep)
      for (int threads : {1, 0}) {
        std::optional<tbb::global_control> one;
        if (threads == 1) one.emplace(tbb::global_control::max_allowed_parallelism, 1);
        const std::string tag = threads == 1 ? "1 thread" : "all threads";
        ms[tag + ", fresh"].push_back(ms_of([&] { vol = shadow_volume(*topo, L); }));
        ms[tag + ", reused"].push_back(ms_of([&] { shadow_volume(*topo, L, reused); }));
      }
    for (auto& [tag, v] : ms) {
      std::sort(v.begin(), v.end());
      WARN("shadow_volume " << tag << ": median " << v[v.size() / 2] << " ms (min " << v.front()
                            << ", max " << v.back() << ")");
    }
    WARN(vol.stats.silhouette_edges << " silhouette edges, " << vol.stats.side_triangles
                                    << " side + " << vol.stats.cap_triangles << " cap triangles, "
                                    << vol.vertices.size() / 4 << " vertices, "
                                    << vol.stats.coplanar_skipped << " coplanar; "
                                    << tbb::this_task_arena::max_concurrency() << " threads");
    CHECK(vol.indices == reused.indices);
    CHECK(vol.indices.size() / 3 == vol.stats.side_triangles + vol.stats.cap_triangles);
  }
}
