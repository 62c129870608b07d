// gen_scenes — deterministic generator of the benchmark scenes of paper.md §5.
//
//   gen_scenes OUTDIR            writes OUTDIR/{gazebo,park,garden}.json and their
//                                meshes under OUTDIR/generated/<scene>/
//   gen_scenes --default OUTDIR  writes OUTDIR/default.json and OUTDIR/default/*.obj
//                                (the small scene committed to the repository)
//
// Scenes follow shared/scene-format.md ("whitted-scene-1"); the triangle counts
// approximate the paper's: gazebo 300, park ~27,000, garden ~234,000.
//
// Why the code looks the way it does:
// * Output must be byte-identical on every machine and standard library, so
//   there is no <random> and no libm transcendental: randomness is splitmix64
//   with our own [0,1) mapping, and sin/cos are our own Taylor series (only
//   +, *, /, sqrt and floor are used, which IEEE 754 fixes exactly). Numbers
//   are printed with printf, which glibc rounds correctly.
// * Triangle counts never depend on floating-point results: every loop runs a
//   fixed number of times (rejection sampling only picks positions).
// * Every file is written to "<name>.tmp" and renamed, so a reader never sees a
//   half-written file; the JSON of a scene is written after its meshes.
// * Random numbers are drawn one per statement or inside braced lists (which
//   are evaluated left to right), never as two arguments of one call.
// * Closed meshes (boxes, prisms, cones, spheres) are wound counter-clockwise
//   seen from outside; open ones (ground, sand, leaves) face up or randomly.
//
// Exact IEEE results on every target: no fused multiply-add contraction (GNU
// language modes contract by default, and FMA hardware would round differently).
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------- math
struct V3 {
  double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator*(V3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double len(V3 a) { return std::sqrt(dot(a, a)); }
V3 norm(V3 a) { return a * (1.0 / len(a)); }

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const V3 kX{1, 0, 0}, kY{0, 1, 0}, kZ{0, 0, 1};

// sin and cos by Taylor series after reduction to [-pi, pi]: portable bits.
void sincos_det(double a, double& s, double& c) {
  const double two_pi = 2.0 * kPi;
  a -= two_pi * std::floor(a / two_pi + 0.5);
  const double a2 = a * a;
  double ts = a, tc = 1.0;
  s = a;
  c = 1.0;
  for (int k = 1; k <= 14; ++k) {
    ts *= -a2 / double((2 * k) * (2 * k + 1));
    tc *= -a2 / double((2 * k - 1) * (2 * k));
    s += ts;
    c += tc;
  }
}
double dsin(double a) { double s, c; sincos_det(a, s, c); return s; }

// Rotation about y by `deg`, counter-clockwise (right-handed), as in the format.
V3 rot_y(V3 p, double deg) {
  double s, c;
  sincos_det(deg * kDeg, s, c);
  return {c * p.x + s * p.z, p.y, -s * p.x + c * p.z};
}

struct Rng {
  uint64_t state;
  explicit Rng(uint64_t seed) : state(seed) {}
  uint64_t next() {  // splitmix64
    uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uni() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0,1)
  double range(double a, double b) { return a + (b - a) * uni(); }
  V3 in_ball() {
    for (;;) {
      V3 p{range(-1, 1), range(-1, 1), range(-1, 1)};
      if (dot(p, p) <= 1.0) return p;
    }
  }
  V3 on_sphere() {
    for (;;) {
      V3 p{range(-1, 1), range(-1, 1), range(-1, 1)};
      double l2 = dot(p, p);
      if (l2 > 1e-3 && l2 <= 1.0) return p * (1.0 / std::sqrt(l2));
    }
  }
  // A point of the unit ball, denser towards the surface (density ~ radius).
  V3 in_shell() {
    for (;;) {
      V3 p = in_ball();
      if (uni() < len(p)) return p;
    }
  }
};

// ---------------------------------------------------------------- meshes
struct Mesh {
  std::vector<V3> v;
  std::vector<std::array<int, 3>> f;
  int vert(V3 p) {
    v.push_back(p);
    return int(v.size()) - 1;
  }
  void tri(int a, int b, int c) { f.push_back({a, b, c}); }
  void quad(int a, int b, int c, int d) {  // planar convex quad a-b-c-d, CCW
    tri(a, b, c);
    tri(a, c, d);
  }
};

// Box with centre c, right-handed unit axes (ex, ey, ez) and half sizes h.
void add_box(Mesh& m, V3 c, V3 ex, V3 ey, V3 ez, V3 h) {
  int b = int(m.v.size());
  for (int i = 0; i < 8; ++i) {
    double sx = (i & 1) ? 1 : -1, sy = (i & 2) ? 1 : -1, sz = (i & 4) ? 1 : -1;
    m.vert(c + ex * (sx * h.x) + ey * (sy * h.y) + ez * (sz * h.z));
  }
  auto id = [b](int i, int j, int k) { return b + i + 2 * j + 4 * k; };
  m.quad(id(0, 0, 0), id(0, 0, 1), id(0, 1, 1), id(0, 1, 0));  // -x
  m.quad(id(1, 0, 0), id(1, 1, 0), id(1, 1, 1), id(1, 0, 1));  // +x
  m.quad(id(0, 0, 0), id(1, 0, 0), id(1, 0, 1), id(0, 0, 1));  // -y
  m.quad(id(0, 1, 0), id(0, 1, 1), id(1, 1, 1), id(1, 1, 0));  // +y
  m.quad(id(0, 0, 0), id(0, 1, 0), id(1, 1, 0), id(1, 0, 0));  // -z
  m.quad(id(0, 0, 1), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1));  // +z
}
void add_aabox(Mesh& m, V3 lo, V3 hi) { add_box(m, (lo + hi) * 0.5, kX, kY, kZ, (hi - lo) * 0.5); }
// Box about the y axis, rotated by `deg` (bottom centre `base`, sizes sx, sy, sz).
void add_ybox(Mesh& m, V3 base, double sx, double sy, double sz, double deg) {
  add_box(m, base + V3{0, sy * 0.5, 0}, rot_y(kX, deg), kY, rot_y(kZ, deg), {sx * 0.5, sy * 0.5, sz * 0.5});
}
// Beam of cross-section w x d from p0 to p1; `hint` fixes the roll.
void add_beam(Mesh& m, V3 p0, V3 p1, double w, double d, V3 hint = kY) {
  V3 ex = norm(p1 - p0);
  V3 ez = cross(ex, hint);
  if (len(ez) < 1e-3) ez = cross(ex, kX);
  ez = norm(ez);
  V3 ey = cross(ez, ex);
  add_box(m, (p0 + p1) * 0.5, ex, ey, ez, {len(p1 - p0) * 0.5, w * 0.5, d * 0.5});
}

// Two unit vectors u, w perpendicular to the unit axis a with u x w = -a, so that a
// ring cos(t) u + sin(t) w runs clockwise seen from the tip of a (as x -> z about y).
void ring_frame(V3 a, V3& u, V3& w) {
  V3 helper = (a.y < 0.9 && a.y > -0.9) ? kY : kX;
  u = norm(cross(helper, a));
  w = cross(u, a);
}
// Closed frustum (prism when r0 == r1) from p0 to p1 with n sides.
void add_frustum(Mesh& m, V3 p0, V3 p1, double r0, double r1, int n, double phase_deg = 0) {
  V3 a = norm(p1 - p0), u, w;
  ring_frame(a, u, w);
  int b = int(m.v.size());
  for (int k = 0; k < n; ++k) {
    double s, c;
    sincos_det(phase_deg * kDeg + 2.0 * kPi * k / n, s, c);
    V3 d = u * c + w * s;
    m.vert(p0 + d * r0);
    m.vert(p1 + d * r1);
  }
  auto bot = [b, n](int k) { return b + 2 * (k % n); };
  auto top = [b, n](int k) { return b + 2 * (k % n) + 1; };
  for (int k = 0; k < n; ++k) m.quad(bot(k), top(k), top(k + 1), bot(k + 1));
  for (int k = 1; k + 1 < n; ++k) {
    m.tri(bot(0), bot(k), bot(k + 1));
    m.tri(top(0), top(k + 1), top(k));
  }
}
// Closed cone with base centre p0, apex, base radius r, n sides.
void add_cone(Mesh& m, V3 p0, V3 apex, double r, int n, double phase_deg = 0) {
  V3 a = norm(apex - p0), u, w;
  ring_frame(a, u, w);
  int b = int(m.v.size());
  for (int k = 0; k < n; ++k) {
    double s, c;
    sincos_det(phase_deg * kDeg + 2.0 * kPi * k / n, s, c);
    m.vert(p0 + (u * c + w * s) * r);
  }
  int t = m.vert(apex);
  for (int k = 0; k < n; ++k) m.tri(b + k, t, b + (k + 1) % n);
  for (int k = 1; k + 1 < n; ++k) m.tri(b, b + k, b + k + 1);
}
// Closed UV ellipsoid: seg around y, rings from pole to pole; 2*seg*(rings-1)
// triangles. `jitter` scales each vertex radially by 1 +- jitter (poles too).
void add_sphere(Mesh& m, V3 c, V3 r, int seg, int rings, Rng* rng = nullptr, double jitter = 0) {
  auto j = [&]() { return rng ? 1.0 + rng->range(-jitter, jitter) : 1.0; };
  int north = m.vert(c + V3{0, r.y * j(), 0});
  int first = int(m.v.size());
  for (int i = 1; i < rings; ++i) {
    double sp, cp;
    sincos_det(kPi * i / rings, sp, cp);
    for (int k = 0; k < seg; ++k) {
      double st, ct;
      sincos_det(2.0 * kPi * k / seg, st, ct);
      double q = j();
      m.vert(c + V3{r.x * sp * ct * q, r.y * cp * q, r.z * sp * st * q});
    }
  }
  int south = m.vert(c - V3{0, r.y * j(), 0});
  auto at = [first, seg](int ring, int k) { return first + (ring - 1) * seg + k % seg; };
  for (int k = 0; k < seg; ++k) m.tri(north, at(1, k + 1), at(1, k));
  for (int i = 1; i + 1 < rings; ++i)
    for (int k = 0; k < seg; ++k) m.quad(at(i + 1, k), at(i, k), at(i, k + 1), at(i + 1, k + 1));
  for (int k = 0; k < seg; ++k) m.tri(south, at(rings - 1, k), at(rings - 1, k + 1));
}
// Open height field over [x0,x1]x[z0,z1], facing up; 2*nx*nz triangles.
template <class F>
void add_grid(Mesh& m, double x0, double z0, double x1, double z1, int nx, int nz, F height) {
  int b = int(m.v.size());
  for (int i = 0; i <= nx; ++i)
    for (int k = 0; k <= nz; ++k) {
      double x = x0 + (x1 - x0) * i / nx, z = z0 + (z1 - z0) * k / nz;
      m.vert({x, height(x, z), z});
    }
  auto id = [b, nz](int i, int k) { return b + i * (nz + 1) + k; };
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < nz; ++k) m.quad(id(i, k), id(i, k + 1), id(i + 1, k + 1), id(i + 1, k));
}
// A leaf: a slightly folded diamond of two triangles, length L, randomly oriented.
void add_leaf(Mesh& m, Rng& rng, V3 c, double L) {
  V3 n = rng.on_sphere(), u;
  for (;;) {
    u = cross(n, rng.on_sphere());
    if (len(u) > 0.3) break;
  }
  u = norm(u);
  V3 w = cross(n, u);
  double W = L * rng.range(0.4, 0.65), fold = W * rng.range(-0.2, 0.2);
  int b = m.vert(c - u * (L * 0.5));
  int s1 = m.vert(c + w * (W * 0.5) + n * fold);
  int t = m.vert(c + u * (L * 0.5));
  int s2 = m.vert(c - w * (W * 0.5) + n * fold);
  m.tri(b, s1, t);
  m.tri(b, t, s2);
}
// `count` leaves in an ellipsoid crown (centre c, radii r), denser near its surface.
void add_crown(Mesh& m, Rng& rng, V3 c, V3 r, int count, double lmin, double lmax) {
  for (int i = 0; i < count; ++i) {
    V3 p = rng.in_shell();
    add_leaf(m, rng, c + V3{p.x * r.x, p.y * r.y, p.z * r.z}, rng.range(lmin, lmax));
  }
}

// ---------------------------------------------------------------- scene model
struct Mat {
  V3 kd{0.8, 0.8, 0.8};
  double ks = 0, kt = 0, ior = 1.0;
};
struct Op {
  enum class K { Scale, ScaleV, Rot, Trans, FitH } k;
  V3 v{};
  double s = 1;
};
Op scale(double s) { return {Op::K::Scale, {}, s}; }
Op scale(V3 v) { return {Op::K::ScaleV, v, 1}; }
Op rotate(V3 deg) { return {Op::K::Rot, deg, 1}; }
Op rotate_y(double deg) { return {Op::K::Rot, {0, deg, 0}, 1}; }
Op translate(V3 t) { return {Op::K::Trans, t, 1}; }
Op fit_height(double h, V3 base_center) { return {Op::K::FitH, base_center, h}; }

struct Obj {
  std::string name, mesh, mat;  // mat: a name in `materials`, or "" for `inl`
  Mat inl{};
  bool smooth = false;
  std::vector<Op> ops;
};
struct Light {
  V3 pos, intensity;
  double radius;
};
struct MeshFile {
  std::string rel;  // relative to the scene file
  Mesh mesh;
};
struct Scene {
  std::string name;
  V3 eye, look_at;
  double fov = 50;
  int width = 1024, height = 1024;
  V3 background{0.55, 0.7, 0.9};
  double ambient = 0.1;
  double h = 2.0;
  std::vector<Light> lights;
  std::vector<std::pair<std::string, Mat>> mats;
  std::vector<MeshFile> meshes;
  std::vector<Obj> objs;
  std::string dir;  // mesh folder relative to the scene file, e.g. "generated/park"

  std::string mesh(const std::string& file, Mesh m) {
    meshes.push_back({dir + "/" + file, std::move(m)});
    return meshes.back().rel;
  }
  void mat(const std::string& n, Mat m) { mats.emplace_back(n, m); }
  Obj& obj(const std::string& n, const std::string& mesh_rel, const std::string& material,
           std::vector<Op> ops = {}) {
    objs.push_back({n, mesh_rel, material, {}, false, std::move(ops)});
    return objs.back();
  }
  const Mesh& find(const std::string& rel) const {
    for (const auto& mf : meshes)
      if (mf.rel == rel) return mf.mesh;
    throw std::runtime_error("internal: no mesh " + rel);
  }
  size_t triangles() const {
    size_t n = 0;
    for (const auto& o : objs) n += find(o.mesh).f.size();
    return n;
  }
};

// World-space positions of an object, applying the format's transform ops.
std::vector<V3> world_positions(const Scene& s, const Obj& o) {
  std::vector<V3> p = s.find(o.mesh).v;
  for (const Op& op : o.ops) {
    switch (op.k) {
      case Op::K::Scale:
        for (V3& q : p) q = q * op.s;
        break;
      case Op::K::ScaleV:
        for (V3& q : p) q = {q.x * op.v.x, q.y * op.v.y, q.z * op.v.z};
        break;
      case Op::K::Trans:
        for (V3& q : p) q = q + op.v;
        break;
      case Op::K::Rot: {
        double sx, cx, sy, cy, sz, cz;
        sincos_det(op.v.x * kDeg, sx, cx);
        sincos_det(op.v.y * kDeg, sy, cy);
        sincos_det(op.v.z * kDeg, sz, cz);
        for (V3& q : p) {
          q = {q.x, cx * q.y - sx * q.z, sx * q.y + cx * q.z};
          q = {cy * q.x + sy * q.z, q.y, -sy * q.x + cy * q.z};
          q = {cz * q.x - sz * q.y, sz * q.x + cz * q.y, q.z};
        }
        break;
      }
      case Op::K::FitH: {
        V3 lo = p[0], hi = p[0];
        for (const V3& q : p) {
          lo = {std::min(lo.x, q.x), std::min(lo.y, q.y), std::min(lo.z, q.z)};
          hi = {std::max(hi.x, q.x), std::max(hi.y, q.y), std::max(hi.z, q.z)};
        }
        double k = op.s / (hi.y - lo.y);
        V3 bc{(lo.x + hi.x) * 0.5 * k, lo.y * k, (lo.z + hi.z) * 0.5 * k};
        for (V3& q : p) q = q * k + (op.v - bc);
        break;
      }
    }
  }
  return p;
}

// ---------------------------------------------------------------- output
std::string num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4f", x);
  std::string t = buf;
  while (t.size() > 1 && t.back() == '0' && t[t.size() - 2] != '.') t.pop_back();
  if (t == "-0.0") t = "0.0";
  return t;
}
std::string vec(V3 v) { return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]"; }
std::string quoted(const std::string& s) { return "\"" + s + "\""; }  // our names need no escapes

std::string mat_json(const Mat& m) {
  std::string j = "{\"kd\": " + vec(m.kd);
  if (m.ks != 0) j += ", \"ks\": " + num(m.ks);
  if (m.kt != 0) j += ", \"kt\": " + num(m.kt);
  if (m.ior != 1.0) j += ", \"ior\": " + num(m.ior);
  return j + "}";
}
std::string op_json(const Op& op) {
  switch (op.k) {
    case Op::K::Scale: return "{\"scale\": " + num(op.s) + "}";
    case Op::K::ScaleV: return "{\"scale\": " + vec(op.v) + "}";
    case Op::K::Rot: return "{\"rotate_deg\": " + vec(op.v) + "}";
    case Op::K::Trans: return "{\"translate\": " + vec(op.v) + "}";
    case Op::K::FitH:
      return "{\"fit\": {\"height\": " + num(op.s) + ", \"base_center\": " + vec(op.v) + "}}";
  }
  return "{}";
}

std::string scene_json(const Scene& s) {
  std::string j = "{\n  \"format\": \"whitted-scene-1\",\n";
  j += "  \"camera\": {\"eye\": " + vec(s.eye) + ", \"look_at\": " + vec(s.look_at) +
       ", \"up\": [0.0, 1.0, 0.0], \"fov_y_deg\": " + num(s.fov) + ", \"width\": " +
       std::to_string(s.width) + ", \"height\": " + std::to_string(s.height) + "},\n";
  j += "  \"background\": " + vec(s.background) + ",\n";
  j += "  \"ambient\": " + vec({s.ambient, s.ambient, s.ambient}) + ",\n";
  j += "  \"max_depth\": 5,\n";
  j += "  \"output\": {\"encoding\": \"srgb\"},\n";
  j += "  \"render\": {\"method\": \"lmm\", \"lightmesh\": {\"h\": " + num(s.h) + ", \"r_over_h\": 2.1}},\n";
  j += "  \"lights\": [\n";
  for (size_t i = 0; i < s.lights.size(); ++i) {
    const Light& l = s.lights[i];
    j += "    {\"type\": \"point\", \"position\": " + vec(l.pos) + ", \"intensity\": " + vec(l.intensity) +
         ", \"radius\": " + num(l.radius) + "}" + (i + 1 < s.lights.size() ? ",\n" : "\n");
  }
  j += "  ],\n  \"materials\": {\n";
  for (size_t i = 0; i < s.mats.size(); ++i)
    j += "    " + quoted(s.mats[i].first) + ": " + mat_json(s.mats[i].second) +
         (i + 1 < s.mats.size() ? ",\n" : "\n");
  j += "  },\n  \"objects\": [\n";
  for (size_t i = 0; i < s.objs.size(); ++i) {
    const Obj& o = s.objs[i];
    j += "    {\"name\": " + quoted(o.name) + ", \"mesh\": " + quoted(o.mesh) +
         ", \"material\": " + (o.mat.empty() ? mat_json(o.inl) : quoted(o.mat));
    if (o.smooth) j += ", \"smooth\": true";
    if (!o.ops.empty()) {
      j += ", \"transform\": [";
      for (size_t k = 0; k < o.ops.size(); ++k) j += (k ? ", " : "") + op_json(o.ops[k]);
      j += "]";
    }
    j += std::string("}") + (i + 1 < s.objs.size() ? ",\n" : "\n");
  }
  j += "  ]\n}\n";
  return j;
}

std::string obj_text(const Mesh& m) {
  std::string t = "# generated by tools/gen_scenes (deterministic)\n";
  char buf[160];
  for (const V3& p : m.v) {
    // Through float, as a binary file would store it; %.9g round-trips a float.
    std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", double(float(p.x)), double(float(p.y)),
                  double(float(p.z)));
    t += buf;
  }
  for (const auto& f : m.f) t += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " +
                                 std::to_string(f[2] + 1) + "\n";
  return t;
}

std::string ply_bytes(const Mesh& m) {
  std::string t = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(m.v.size()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                  std::to_string(m.f.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  t.reserve(t.size() + m.v.size() * 12 + m.f.size() * 13);
  auto put32 = [&t](uint32_t u) {
    for (int i = 0; i < 4; ++i) t.push_back(char((u >> (8 * i)) & 0xffu));
  };
  for (const V3& p : m.v)
    for (double c : {p.x, p.y, p.z}) {
      float fl = float(c);
      uint32_t u;
      std::memcpy(&u, &fl, 4);
      put32(u);
    }
  for (const auto& f : m.f) {
    t.push_back(char(3));
    for (int i : f) put32(uint32_t(i));
  }
  return t;
}

void write_atomic(const fs::path& path, const std::string& bytes) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (ec) throw std::runtime_error("cannot create directory " + path.parent_path().string() + ": " + ec.message());
  fs::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) throw std::runtime_error("error while writing " + tmp.string());
  }
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
}

// Meshes above this size go to binary PLY, the rest to ASCII OBJ.
constexpr size_t kPlyThreshold = 2000;

void write_scene(const fs::path& outdir, const Scene& s) {
  std::string files;
  for (const MeshFile& mf : s.meshes) {
    bool ply = mf.mesh.f.size() > kPlyThreshold;
    std::string ext = mf.rel.substr(mf.rel.size() - 4);
    if ((ply && ext != ".ply") || (!ply && ext != ".obj"))
      throw std::runtime_error("internal: wrong extension for " + mf.rel);
    write_atomic(outdir / mf.rel, ply ? ply_bytes(mf.mesh) : obj_text(mf.mesh));
    files += " " + mf.rel;
  }
  write_atomic(outdir / (s.name + ".json"), scene_json(s));
  V3 lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
  for (const Obj& o : s.objs)
    for (const V3& q : world_positions(s, o)) {
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y), std::min(lo.z, q.z)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y), std::max(hi.z, q.z)};
    }
  auto e = [](double x) { return std::fabs(x) < 0.05 ? 0.0 : x; };  // print no "-0.0"
  std::printf("%s: %zu triangles, %zu objects, extent x [%.1f, %.1f] y [%.1f, %.1f] z [%.1f, %.1f]; %s.json +%s\n",
              s.name.c_str(), s.triangles(), s.objs.size(), e(lo.x), e(hi.x), e(lo.y), e(hi.y), e(lo.z), e(hi.z),
              s.name.c_str(), files.c_str());
}

// ---------------------------------------------------------------- shared parts
Mat diffuse(double r, double g, double b) { return {{r, g, b}, 0, 0, 1}; }
Mat mirror_mat() { return {{0.04, 0.04, 0.05}, 0.9, 0, 1}; }
Mat glass_mat() { return {{0.03, 0.03, 0.03}, 0.08, 0.88, 1.5}; }

Mesh ground_quad(double half) {
  Mesh m;
  // One statement per vertex: the order of evaluation of call arguments is unspecified.
  int a = m.vert({-half, 0, -half}), b = m.vert({-half, 0, half});
  int c = m.vert({half, 0, half}), d = m.vert({half, 0, -half});
  m.quad(a, b, c, d);
  return m;
}

// Park bench along x, 2 long, seat at 0.45, back on -z; 11 boxes = 132 triangles.
Mesh bench_mesh() {
  Mesh m;
  for (double x : {-0.85, 0.85}) {
    add_aabox(m, {x - 0.05, 0, 0.1}, {x + 0.05, 0.42, 0.2});
    add_aabox(m, {x - 0.05, 0, -0.2}, {x + 0.05, 0.42, -0.1});
    add_aabox(m, {x - 0.04, 0.42, -0.26}, {x + 0.04, 0.95, -0.2});
  }
  for (int i = 0; i < 3; ++i) {
    double z = -0.18 + 0.14 * i;
    add_aabox(m, {-1, 0.42, z - 0.06}, {1, 0.46, z + 0.06});
  }
  for (double y : {0.62, 0.84}) add_aabox(m, {-1, y - 0.06, -0.2}, {1, y + 0.06, -0.16});
  return m;
}

// ---------------------------------------------------------------- gazebo (300)
Scene make_gazebo() {
  Scene s;
  s.name = "gazebo";
  s.dir = "generated/gazebo";
  s.eye = {19, 11.5, 22};
  s.look_at = {0, 2.6, -1};
  s.fov = 50;
  s.h = 2.0;
  // Radius 8: the roof (its underside 4.6 above the ground, the lights 21-24
  // up) casts a penumbra about r = 2.1 wide (h 1, r/h 2.1); see scenes/README.md.
  s.lights = {{{-18, 24, 16}, {0.8, 0.77, 0.7}, 8.0}, {{20, 21, -8}, {0.55, 0.6, 0.7}, 8.0}};
  s.mat("grass", diffuse(0.42, 0.58, 0.32));
  s.mat("stone", diffuse(0.72, 0.7, 0.64));
  s.mat("marble", diffuse(0.86, 0.85, 0.8));
  s.mat("roof", diffuse(0.62, 0.24, 0.18));
  s.mat("mirror", mirror_mat());
  s.mat("glass", glass_mat());

  s.obj("ground", s.mesh("ground.obj", ground_quad(15)), "grass");  // 2

  Mesh floor;
  add_frustum(floor, {0, 0, 0}, {0, 0.4, 0}, 7.0, 7.0, 8, 22.5);  // 28
  s.obj("floor", s.mesh("floor.obj", floor), "stone");

  Mesh column;  // unit-high hexagonal prism, scaled per instance; 20
  add_frustum(column, {0, 0, 0}, {0, 1, 0}, 0.32, 0.32, 6);
  std::string col = s.mesh("column.obj", column);
  for (int k = 0; k < 8; ++k) {  // 8 x 20 = 160
    double a = 22.5 + 45.0 * k;  // the floor's corners
    V3 p = rot_y({6.2, 0, 0}, -a);  // at the floor's corners (ring angles run x -> z)
    s.obj("column" + std::to_string(k), col, "marble",
          {rotate_y(-a), scale(V3{1, 4.2, 1}), translate({p.x, 0.4, p.z})});
  }

  Mesh roof;  // octagonal pyramid with overhang; 14
  add_cone(roof, {0, 4.6, 0}, {0, 8.4, 0}, 8.2, 8, 22.5);
  s.obj("roof", s.mesh("roof.obj", roof), "roof");
  Mesh finial;  // small three-sided spire on the apex; 4
  add_cone(finial, {0, 8.2, 0}, {0, 9.3, 0}, 0.3, 3);
  s.obj("finial", s.mesh("finial.obj", finial), "").inl = {{0.8, 0.62, 0.2}, 0.2, 0, 1};

  Mesh panel;  // 5 x 3.5 mirror, facing +z before its transform; 12
  add_aabox(panel, {-2.5, 0, -0.06}, {2.5, 3.5, 0.06});
  // Behind the gazebo, leaning back so that the camera sees the gazebo's back in it.
  s.obj("mirror", s.mesh("mirror.obj", panel), "mirror", {rotate({-12, -2, 0}), translate({5.5, 0.05, -11.5})});

  Mesh sphere;  // low-poly glass ball, smooth-shaded; 80
  add_sphere(sphere, {0, 0, 0}, {1, 1, 1}, 8, 6);
  s.obj("glass_ball", s.mesh("glass_ball.obj", sphere), "glass", {scale(1.6), translate({-5, 1.6, 8.5})})
      .smooth = true;
  return s;
}

// ---------------------------------------------------------------- park (~27k)
Scene make_park() {
  Scene s;
  s.name = "park";
  s.dir = "generated/park";
  s.eye = {28, 21, 33};
  s.look_at = {-1, 0.5, -1};
  s.fov = 50;
  s.h = 2.0;
  // Radius 15: crowns about 4 up, lights 30-36 up: penumbrae about r = 2.1 wide.
  s.lights = {{{-18, 36, 14}, {0.8, 0.77, 0.7}, 15.0}, {{20, 30, -16}, {0.55, 0.6, 0.7}, 15.0}};
  s.mat("grass", diffuse(0.45, 0.62, 0.33));
  s.mat("wood", diffuse(0.55, 0.38, 0.22));
  s.mat("bark", diffuse(0.4, 0.28, 0.18));
  s.mat("leaves", diffuse(0.25, 0.52, 0.2));
  s.mat("pine", diffuse(0.16, 0.4, 0.22));
  s.mat("red", diffuse(0.8, 0.2, 0.15));
  s.mat("blue", diffuse(0.2, 0.35, 0.75));
  s.mat("yellow", diffuse(0.9, 0.75, 0.15));
  s.mat("metal", diffuse(0.5, 0.52, 0.55));
  s.mat("rubber", diffuse(0.15, 0.15, 0.17));
  s.mat("sand", diffuse(0.86, 0.77, 0.55));
  s.mat("stone", diffuse(0.7, 0.68, 0.64));
  s.mat("mirror", mirror_mat());
  s.mat("glass", glass_mat());
  Rng rng(0x7061726b);  // "park"

  s.obj("ground", s.mesh("ground.obj", ground_quad(29)), "grass");

  {  // fence: posts every 2 units on a 48 x 48 square, two rails per side
    Mesh m;
    for (int side = 0; side < 4; ++side)
      for (int i = 0; i < 24; ++i) {
        double t = -24 + 2.0 * i;
        V3 p = side == 0 ? V3{t, 0, -24} : side == 1 ? V3{24, 0, t} : side == 2 ? V3{-t, 0, 24} : V3{-24, 0, -t};
        add_aabox(m, p - V3{0.08, 0, 0.08}, p + V3{0.08, 1.1, 0.08});
      }
    for (double y : {0.5, 0.95}) {
      add_aabox(m, {-24, y - 0.05, -24.04}, {24, y + 0.05, -23.96});
      add_aabox(m, {-24, y - 0.05, 23.96}, {24, y + 0.05, 24.04});
      add_aabox(m, {-24.04, y - 0.05, -24}, {-23.96, y + 0.05, 24});
      add_aabox(m, {23.96, y - 0.05, -24}, {24.04, y + 0.05, 24});
    }
    s.obj("fence", s.mesh("fence.obj", m), "wood");
  }

  {  // trees: two instanced meshes, trunk and crown separate for two materials
    Mesh trunk, crown, ptrunk, pcrown;
    add_frustum(trunk, {0, 0, 0}, {0, 2.4, 0}, 0.28, 0.2, 10);
    add_sphere(crown, {0, 3.7, 0}, {1.8, 1.6, 1.8}, 22, 13, &rng, 0.08);
    add_frustum(ptrunk, {0, 0, 0}, {0, 1.4, 0}, 0.22, 0.18, 8);
    add_cone(pcrown, {0, 1.1, 0}, {0, 3.3, 0}, 1.6, 14);
    add_cone(pcrown, {0, 2.3, 0}, {0, 4.3, 0}, 1.25, 14, 12);
    add_cone(pcrown, {0, 3.4, 0}, {0, 5.3, 0}, 0.9, 14, 24);
    std::string mt = s.mesh("tree_trunk.obj", trunk), mc = s.mesh("tree_crown.obj", crown);
    std::string pt = s.mesh("pine_trunk.obj", ptrunk), pc = s.mesh("pine_crown.obj", pcrown);
    // Positions along the back and the sides, away from the camera's corner (+x, +z).
    const double round_xz[][2] = {{-20, -20}, {-14, -21}, {-7, -20.5}, {1, -21}, {8, -20}, {15, -21},
                                  {21, -19}, {-21, -13}, {-20.5, -5}, {-21, 3},  {-20, 11}, {-21, 19},
                                  {21, -12}, {20.5, -5}, {-15, 20.5}, {-7, 21}, {6, -15}, {-16, -15}};
    int k = 0;
    for (const auto& xz : round_xz) {
      double sc = rng.range(0.85, 1.2), yaw = rng.range(0, 360);
      V3 base{xz[0] + rng.range(-0.8, 0.8), 0, xz[1] + rng.range(-0.8, 0.8)};
      std::vector<Op> ops{rotate_y(yaw), scale(sc), translate(base)};
      std::string n = "tree" + std::to_string(k++);
      s.obj(n + "_trunk", mt, "bark", ops);
      s.obj(n + "_crown", mc, "leaves", ops);
    }
    const double pine_xz[][2] = {{-11, -17}, {-3, -17}, {4, -18}, {11, -17.5}, {18, -16}, {-17, -9},
                                 {-17.5, 0}, {-17, 7},   {-18, 15}, {17, -9},   {-11, 18}, {-3, 19},
                                 {12, -22},  {-22, 8},   {22, -3},  {-2, -22.5}};
    k = 0;
    for (const auto& xz : pine_xz) {
      double sc = rng.range(0.95, 1.4), yaw = rng.range(0, 360);
      V3 base{xz[0] + rng.range(-0.6, 0.6), 0, xz[1] + rng.range(-0.6, 0.6)};
      std::vector<Op> ops{rotate_y(yaw), scale(sc), translate(base)};
      std::string n = "pine" + std::to_string(k++);
      s.obj(n + "_trunk", pt, "bark", ops);
      s.obj(n + "_crown", pc, "pine", ops);
    }
  }

  {  // slides: frame + ladder (metal) and chute (red); built along +x, platform at x=0
    Mesh frame, chute;
    add_aabox(frame, {-0.7, 2.1, -0.55}, {0.7, 2.22, 0.55});
    for (double x : {-0.62, 0.62})
      for (double z : {-0.48, 0.48}) add_aabox(frame, {x - 0.06, 0, z - 0.06}, {x + 0.06, 2.1, z + 0.06});
    for (double z : {-0.48, 0.48}) {  // guard rails and their posts
      add_beam(frame, {-0.62, 3.0, z}, {0.62, 3.0, z}, 0.06, 0.06);
      add_beam(frame, {-0.62, 2.22, z}, {-0.62, 3.0, z}, 0.06, 0.06, kX);
      add_beam(frame, {0.62, 2.22, z}, {0.62, 3.0, z}, 0.06, 0.06, kX);
    }
    for (double z : {-0.42, 0.42}) add_beam(frame, {-2.0, 0, z}, {-0.7, 2.2, z}, 0.1, 0.06, kZ);
    for (int i = 1; i <= 7; ++i) {
      double t = i / 8.0;
      V3 c{-2.0 + 1.3 * t, 2.2 * t, 0};
      add_aabox(frame, c + V3{-0.04, -0.03, -0.42}, c + V3{0.04, 0.03, 0.42});
    }
    for (double z : {-0.5, 0.5}) add_aabox(frame, {4.1, 0, z - 0.05}, {4.2, 0.45, z + 0.05});
    const int n = 28;
    auto path = [](double t) {  // chute centre line: smooth drop from the platform, flat run-out
      double e = t * t * (3 - 2 * t);
      return V3{0.7 + 4.6 * t, 2.15 - 1.7 * e, 0};
    };
    for (int i = 0; i < n; ++i) {
      V3 a = path(double(i) / n), b = path(double(i + 1) / n);
      V3 d = norm(b - a);
      V3 a0 = a - d * 0.03, b0 = b + d * 0.03;  // overlap the joints
      add_beam(chute, a0, b0, 0.05, 0.9, kY);
      for (double z : {-0.45, 0.45}) add_beam(chute, a0 + V3{0, 0.12, z}, b0 + V3{0, 0.12, z}, 0.26, 0.05, kY);
    }
    std::string fr = s.mesh("slide_frame.obj", frame), ch = s.mesh("slide_chute.obj", chute);
    std::vector<Op> o1{rotate_y(30), translate({10, 0, -10})}, o2{rotate_y(-100), translate({15, 0, 6})};
    s.obj("slide0_frame", fr, "metal", o1);
    s.obj("slide0_chute", ch, "red", o1);
    s.obj("slide1_frame", fr, "metal", o2);
    s.obj("slide1_chute", ch, "yellow", o2);
  }

  {  // swing sets: A-frames and top bar (blue), seats with link chains (rubber)
    Mesh frame, seats;
    for (double x : {-3.0, 3.0})
      for (double z : {-1.3, 1.3}) add_beam(frame, {x, 3.25, 0}, {x, 0, z}, 0.12, 0.12, kX);
    add_frustum(frame, {-3.15, 3.25, 0}, {3.15, 3.25, 0}, 0.09, 0.09, 12);
    for (double x : {-1.9, 0.0, 1.9}) {
      add_aabox(seats, {x - 0.38, 0.55, -0.16}, {x + 0.38, 0.61, 0.16});
      for (double dx : {-0.32, 0.32}) {
        const int links = 12;
        double y0 = 3.17, y1 = 0.61, step = (y0 - y1) / links;
        for (int i = 0; i < links; ++i) {
          double yc = y0 - step * (i + 0.5);
          V3 c{x + dx, yc, 0};
          bool turn = i % 2;
          add_aabox(seats, c - V3{turn ? 0.015 : 0.035, step * 0.6, turn ? 0.035 : 0.015},
                    c + V3{turn ? 0.015 : 0.035, step * 0.6, turn ? 0.035 : 0.015});
        }
      }
    }
    std::string fr = s.mesh("swing_frame.obj", frame), se = s.mesh("swing_seats.obj", seats);
    std::vector<Op> o1{translate({-12, 0, -9})}, o2{rotate_y(90), translate({-3, 0, -13})};
    s.obj("swing0_frame", fr, "blue", o1);
    s.obj("swing0_seats", se, "rubber", o1);
    s.obj("swing1_frame", fr, "red", o2);
    s.obj("swing1_seats", se, "rubber", o2);
  }

  {  // benches, one mesh instanced
    std::string b = s.mesh("bench.obj", bench_mesh());
    const double bxz[][3] = {{-6, 16, 180}, {0, 16, 180},  {6, 16, 180},  {-18, 2, 90},
                             {-18, -4, 90}, {18, 12, -90}, {8, -17, 0},   {-4, -17, 0}};
    for (int i = 0; i < 8; ++i)
      s.obj("bench" + std::to_string(i), b, "wood", {rotate_y(bxz[i][2]), translate({bxz[i][0], 0, bxz[i][1]})});
  }

  {  // sandbox with a heap of sand, a castle and a bucket
    Mesh border, sand, castle;
    const double c = 4.0, t = 0.3, hb = 0.4;
    add_aabox(border, {-c, 0, -c}, {c, hb, -c + t});
    add_aabox(border, {-c, 0, c - t}, {c, hb, c});
    add_aabox(border, {-c, 0, -c + t}, {-c + t, hb, c - t});
    add_aabox(border, {c - t, 0, -c + t}, {c, hb, c - t});
    Rng sr(0x73616e64);
    std::vector<double> noise(25 * 25);
    for (double& v : noise) v = sr.range(-0.025, 0.025);
    const double in = c - t;
    add_grid(sand, -in, -in, in, in, 24, 24, [&](double x, double z) {
      int i = int(std::floor((x + in) / (2 * in) * 24 + 0.5)), k = int(std::floor((z + in) / (2 * in) * 24 + 0.5));
      double dx = (x - 1.2) / 2.2, dz = (z + 0.8) / 2.2, r2 = dx * dx + dz * dz;
      double heap = r2 < 1 ? 0.45 * (1 - r2) * (1 - r2) : 0;
      return 0.22 + heap + noise[size_t(i * 25 + k)];
    });
    add_frustum(castle, {-1.5, 0.1, 1.2}, {-1.5, 0.85, 1.2}, 0.55, 0.45, 8);
    add_cone(castle, {-1.5, 0.85, 1.2}, {-1.5, 1.3, 1.2}, 0.5, 8);
    for (double dx : {-0.75, 0.75}) {
      add_frustum(castle, {-1.5 + dx, 0.1, 1.2 - 0.5}, {-1.5 + dx, 0.6, 1.2 - 0.5}, 0.25, 0.2, 8);
      add_cone(castle, {-1.5 + dx, 0.6, 1.2 - 0.5}, {-1.5 + dx, 0.9, 1.2 - 0.5}, 0.24, 8);
    }
    Mesh bucket;
    add_frustum(bucket, {-2.2, 0.15, -1.8}, {-2.2, 0.6, -1.8}, 0.2, 0.28, 16);
    std::vector<Op> o{translate({-12, 0, 8})};
    s.obj("sandbox_border", s.mesh("sandbox_border.obj", border), "wood", o);
    s.obj("sand", s.mesh("sand.obj", sand), "sand", o);
    s.obj("sand_castle", s.mesh("sand_castle.obj", castle), "sand", o);
    s.obj("bucket", s.mesh("bucket.obj", bucket), "", o).inl = {{0.15, 0.55, 0.8}, 0, 0, 1};
  }

  {  // climbing frame: 4 x 4 x 4 lattice of round bars, 1.6 apart
    Mesh m;
    const int nn = 4;
    const double sp = 1.6, r = 0.06, o = -sp * (nn - 1) * 0.5;
    for (int i = 0; i < nn; ++i)
      for (int j = 0; j < nn; ++j)
        for (int k = 0; k < nn; ++k) {
          V3 p{o + sp * i, sp * j, o + sp * k};
          if (i + 1 < nn) add_frustum(m, p, p + V3{sp, 0, 0}, r, r, 6);
          if (j + 1 < nn) add_frustum(m, p, p + V3{0, sp, 0}, r, r, 6);
          if (k + 1 < nn) add_frustum(m, p, p + V3{0, 0, sp}, r, r, 6);
        }
    s.obj("climbing_frame", s.mesh("climbing_frame.ply", m), "yellow", {rotate_y(15), translate({-1, 0.05, -4})});
  }

  {  // merry-go-round
    Mesh m;
    add_frustum(m, {0, 0, 0}, {0, 0.25, 0}, 0.45, 0.45, 12);
    add_frustum(m, {0, 0.25, 0}, {0, 0.45, 0}, 2.2, 2.2, 32);
    add_frustum(m, {0, 0.45, 0}, {0, 1.35, 0}, 0.09, 0.09, 12);
    for (int k = 0; k < 6; ++k) {
      V3 rim = rot_y({1.9, 0, 0}, 60.0 * k + 30);
      add_beam(m, {0, 1.3, 0}, rim + V3{0, 1.0, 0}, 0.05, 0.05);
      add_beam(m, rim + V3{0, 0.45, 0}, rim + V3{0, 1.03, 0}, 0.05, 0.05, kX);
    }
    s.obj("merry_go_round", s.mesh("merry_go_round.obj", m), "blue", {translate({7, 0, 13})});
  }

  {  // seesaws
    Mesh m;
    add_frustum(m, {0, 0.2, -0.3}, {0, 0.2, 0.3}, 0.4, 0.4, 3, -90);  // triangular pivot, apex up
    add_beam(m, {-2.0, 0.38, 0}, {2.0, 0.82, 0}, 0.08, 0.36, kY);
    for (double x : {-1.6, 1.6}) {
      double y = 0.6 + 0.11 * x;
      add_beam(m, {x, y, -0.2}, {x, y + 0.45, -0.2}, 0.04, 0.04, kX);
      add_beam(m, {x, y, 0.2}, {x, y + 0.45, 0.2}, 0.04, 0.04, kX);
      add_beam(m, {x, y + 0.45, -0.22}, {x, y + 0.45, 0.22}, 0.04, 0.04, kY);
    }
    std::string se = s.mesh("seesaw.obj", m);
    s.obj("seesaw0", se, "red", {translate({4, 0, -2})});
    s.obj("seesaw1", se, "", {rotate_y(25), translate({2, 0, 2})}).inl = {{0.3, 0.7, 0.25}, 0, 0, 1};
  }

  {  // lamp posts and litter bins
    Mesh lamp, bin;
    add_frustum(lamp, {0, 0, 0}, {0, 3.6, 0}, 0.09, 0.06, 8);
    add_sphere(lamp, {0, 3.85, 0}, {0.28, 0.28, 0.28}, 8, 6);
    add_frustum(bin, {0, 0, 0}, {0, 0.9, 0}, 0.3, 0.34, 16);
    std::string l = s.mesh("lamp.obj", lamp), b = s.mesh("bin.obj", bin);
    const double lxz[][2] = {{-9, 17}, {9, 17}, {-19, -9}, {19, 0}, {0, -18}, {19, 18}};
    for (int i = 0; i < 6; ++i) s.obj("lamp" + std::to_string(i), l, "rubber", {translate({lxz[i][0], 0, lxz[i][1]})});
    const double bxz[][2] = {{-3, 17}, {3, 17.2}, {-18.5, -1}, {10, -17.5}};
    for (int i = 0; i < 4; ++i) s.obj("bin" + std::to_string(i), b, "metal", {translate({bxz[i][0], 0, bxz[i][1]})});
  }

  {  // picnic tables
    Mesh m;
    add_aabox(m, {-1.2, 0.72, -0.45}, {1.2, 0.78, 0.45});
    for (double z : {-0.8, 0.8}) add_aabox(m, {-1.2, 0.42, z - 0.15}, {1.2, 0.46, z + 0.15});
    for (double x : {-0.9, 0.9})
      for (double z : {-0.85, 0.85}) add_beam(m, {x, 0.74, 0}, {x, 0, z}, 0.08, 0.08, kX);
    std::string t = s.mesh("picnic_table.obj", m);
    const double txz[][3] = {{17, -4, 80}, {-8, -12, 10}, {-18, 14, 45}};
    for (int i = 0; i < 3; ++i)
      s.obj("picnic" + std::to_string(i), t, "wood", {rotate_y(txz[i][2]), translate({txz[i][0], 0, txz[i][1]})});
  }

  {  // mirror in a wooden frame, facing the playground
    Mesh panel, frame;
    add_aabox(panel, {-2.5, 0.6, -0.04}, {2.5, 4.0, 0.04});
    add_aabox(frame, {-2.65, 0.45, -0.08}, {2.65, 0.6, 0.08});
    add_aabox(frame, {-2.65, 4.0, -0.08}, {2.65, 4.15, 0.08});
    for (double x : {-2.58, 2.58}) add_aabox(frame, {x - 0.08, 0, -0.1}, {x + 0.08, 4.0, 0.1});
    for (double x : {-2.58, 2.58}) add_aabox(frame, {x - 0.12, 0, -0.5}, {x + 0.12, 0.1, 0.5});
    std::vector<Op> o{rotate_y(73), translate({-14, 0, -1})};
    s.obj("mirror", s.mesh("mirror.obj", panel), "mirror", o);
    s.obj("mirror_frame", s.mesh("mirror_frame.obj", frame), "wood", o);
  }

  {  // glass ball on a stone pedestal
    Mesh ball, ped;
    add_sphere(ball, {0, 0, 0}, {1, 1, 1}, 48, 24);
    add_aabox(ped, {-0.8, 0, -0.8}, {0.8, 0.15, 0.8});
    add_frustum(ped, {0, 0.15, 0}, {0, 1.0, 0}, 0.5, 0.4, 24);
    s.obj("glass_ball", s.mesh("glass_ball.ply", ball), "glass", {scale(1.5), translate({3, 2.45, 8})}).smooth = true;
    s.obj("pedestal", s.mesh("pedestal.obj", ped), "stone", {translate({3, 0, 8})});
  }
  return s;
}

// ---------------------------------------------------------------- garden (~234k)
Scene make_garden() {
  Scene s;
  s.name = "garden";
  s.dir = "generated/garden";
  s.eye = {31, 25, 37};
  s.look_at = {-1, 1.0, -1};
  s.fov = 50;
  s.h = 2.0;
  // Radius 12: crowns about 5 up, lights 30-36 up: penumbrae about r = 2.1 wide.
  s.lights = {{{-16, 36, 12}, {0.8, 0.77, 0.7}, 12.0}, {{18, 30, -14}, {0.55, 0.6, 0.7}, 12.0}};
  s.mat("grass", diffuse(0.42, 0.6, 0.3));
  s.mat("bark", diffuse(0.38, 0.27, 0.18));
  s.mat("foliage", diffuse(0.2, 0.48, 0.17));
  s.mat("bush_dark", diffuse(0.13, 0.38, 0.15));
  s.mat("bush_light", diffuse(0.42, 0.62, 0.2));
  s.mat("hedge", diffuse(0.15, 0.42, 0.14));
  s.mat("path", diffuse(0.72, 0.68, 0.6));
  s.mat("wood", diffuse(0.55, 0.38, 0.22));
  s.mat("mirror", mirror_mat());
  s.mat("glass", glass_mat());

  s.obj("ground", s.mesh("ground.obj", ground_quad(28)), "grass");

  {  // trees: trunks with branches, crowns as clouds of leaves at the branch ends
    Mesh trunks, foliage;
    Rng rng(0x74726565);  // "tree"
    const double txz[][2] = {{-18, -17}, {-8, -19}, {4, -18}, {15, -16}, {-19, -4},
                             {18, -4},   {-17, 9},  {-6, -8}, {19, 10},  {9, -7}};
    for (const auto& xz : txz) {
      V3 base{xz[0] + rng.range(-1, 1), 0, xz[1] + rng.range(-1, 1)};
      double th = rng.range(3.0, 4.2);  // trunk height
      V3 top = base + V3{rng.range(-0.3, 0.3), th, rng.range(-0.3, 0.3)};
      add_frustum(trunks, base, top, 0.34, 0.22, 12);
      add_crown(foliage, rng, top + V3{0, 2.0, 0}, {2.2, 1.9, 2.2}, 2000, 0.14, 0.3);
      const int branches = 4;
      double yaw0 = rng.range(0, 360);
      for (int b = 0; b < branches; ++b) {
        double yaw = yaw0 + 90.0 * b + rng.range(-20, 20);
        double reach = rng.range(1.6, 2.3), rise = rng.range(1.0, 1.8);  // in this order
        V3 dir = rot_y({1, 0, 0}, yaw) * reach + V3{0, rise, 0};
        V3 start = base + (top - base) * rng.range(0.7, 0.95);
        V3 end = start + dir;
        add_frustum(trunks, start, end, 0.13, 0.06, 8);
        add_crown(foliage, rng, end + V3{0, 0.4, 0}, {1.5, 1.2, 1.5}, 780, 0.14, 0.3);
      }
    }
    s.obj("trunks", s.mesh("trunks.obj", trunks), "bark");
    s.obj("foliage", s.mesh("foliage.ply", foliage), "foliage");
  }

  {  // bushes: four leaf-cloud variants, each instanced six times
    std::vector<std::string> variants;
    for (int v = 0; v < 4; ++v) {
      Mesh m;
      Rng rng(0x62757368 + uint64_t(v));  // "bush"
      const int lobes = 3 + v % 2;
      for (int l = 0; l < lobes; ++l) {
        V3 c = l == 0 ? V3{0, 0.75, 0} : rot_y({0.55, 0, 0}, 360.0 * l / (lobes - 1) + 40 * v) + V3{0, 0.6, 0};
        add_crown(m, rng, c, {0.85, 0.7, 0.85}, 1750 / lobes, 0.12, 0.26);
      }
      variants.push_back(s.mesh("bush" + std::to_string(v) + ".ply", m));
    }
    const double bxz[][2] = {{-3, 20}, {3.5, 18}, {-4, 12}, {4, 9},   {-3, 4},   {5, 1},   {-12, 18},
                             {12, 20}, {-13, 2},  {13, 3},  {-10, -3}, {11, -12}, {-14, -11}, {0, -13},
                             {16, -21}, {-16, -22}, {21, -12}, {-21, -12}, {-22, 15}, {22, 16},
                             {8, 14},  {-8, 8},   {14, 9},  {-1, -19}};
    Rng rng(0x706c616e);  // "plan"
    for (int i = 0; i < 24; ++i) {
      double hgt = rng.range(1.2, 2.0), yaw = rng.range(0, 360);
      V3 base{bxz[i][0], 0, bxz[i][1]};
      s.obj("bush" + std::to_string(i), variants[size_t(i % 4)], i % 3 == 0 ? "bush_light" : "bush_dark",
            {rotate_y(yaw), fit_height(hgt, base)});
    }
  }

  {  // hedges: a box core wrapped in a shell of leaves, 10 long, instanced four times
    Mesh m;
    Rng rng(0x6865646765);  // "hedge"
    const double L = 5.0, W = 0.6, H = 1.6;  // half length, half width, height
    add_aabox(m, {-L + 0.15, 0, -W + 0.15}, {L - 0.15, H - 0.15, W - 0.15});
    const double top = 2 * L * 2 * W, side = 2 * L * H, end = 2 * W * H, total = top + 2 * side + 2 * end;
    for (int i = 0; i < 5200; ++i) {
      double pick = rng.uni() * total, depth = rng.range(-0.2, 0.08);
      double a = rng.range(-1, 1), b = rng.uni(), y = 0.15 + b * (H - 0.15);
      V3 p;
      if (pick < top) p = {a * L, H + depth, (2 * b - 1) * W};
      else if (pick < top + side) p = {a * L, y, W + depth};
      else if (pick < top + 2 * side) p = {a * L, y, -W - depth};
      else if (pick < top + 2 * side + end) p = {L + depth, y, a * W};
      else p = {-L - depth, y, a * W};
      add_leaf(m, rng, p, rng.range(0.12, 0.26));
    }
    std::string hg = s.mesh("hedge.ply", m);
    s.obj("hedge0", hg, "hedge", {translate({-12, 0, -23})});
    s.obj("hedge1", hg, "hedge", {translate({12, 0, -23})});
    s.obj("hedge2", hg, "hedge", {rotate_y(90), translate({-23, 0, -10})});
    s.obj("hedge3", hg, "hedge", {rotate_y(90), translate({-23, 0, 6})});
  }

  {  // a winding path of stepping stones from the front to the back
    Mesh m;
    Rng rng(0x70617468);  // "path"
    const int stones = 56;
    for (int i = 0; i < stones; ++i) {
      double z = 25 - 44.0 * i / (stones - 1);
      double x = 2.5 * dsin(z / 6.0) + rng.range(-0.12, 0.12);
      double w = rng.range(0.8, 1.1), d = rng.range(0.55, 0.7), t = rng.range(0.05, 0.09);
      double yaw = rng.range(-25, 25);
      add_ybox(m, {x, 0, z}, w, t, d, yaw);
    }
    s.obj("path", s.mesh("path.obj", m), "path");
  }

  {  // two benches by the path
    std::string b = s.mesh("bench.obj", bench_mesh());
    s.obj("bench0", b, "wood", {rotate_y(90), translate({-3.5, 0, 16})});
    s.obj("bench1", b, "wood", {rotate_y(-90), translate({5, 0, -4})});
  }

  {  // mirror on two posts, glass ball on a pedestal
    Mesh panel, posts, ball, ped;
    add_aabox(panel, {-2.2, 0.5, -0.04}, {2.2, 3.5, 0.04});
    for (double x : {-2.32, 2.32}) add_aabox(posts, {x - 0.1, 0, -0.1}, {x + 0.1, 3.7, 0.1});
    add_aabox(posts, {-2.42, 0.35, -0.08}, {2.42, 0.5, 0.08});
    std::vector<Op> o{rotate_y(55), translate({-13, 0, 11})};
    s.obj("mirror", s.mesh("mirror.obj", panel), "mirror", o);
    s.obj("mirror_posts", s.mesh("mirror_posts.obj", posts), "wood", o);
    add_sphere(ball, {0, 0, 0}, {1, 1, 1}, 64, 32);
    add_frustum(ped, {0, 0, 0}, {0, 0.2, 0}, 0.9, 0.9, 24);
    add_frustum(ped, {0, 0.2, 0}, {0, 1.1, 0}, 0.5, 0.42, 24);
    s.obj("glass_ball", s.mesh("glass_ball.ply", ball), "glass", {scale(1.6), translate({6, 2.7, 7})}).smooth = true;
    s.obj("pedestal", s.mesh("pedestal.obj", ped), "", {translate({6, 0, 7})}).inl = {{0.75, 0.72, 0.66}, 0, 0, 1};
  }
  return s;
}

// ---------------------------------------------------------------- default (small)
Scene make_default() {
  Scene s;
  s.name = "default";
  s.dir = "default";
  s.eye = {6.5, 5.0, 9.5};
  s.look_at = {0, 0.9, 0};
  s.fov = 45;
  s.width = 512;
  s.height = 384;
  s.h = 0.25;  // r = 0.525: penumbrae narrower than the boxes, so shadows stay visible
  s.background = {0.6, 0.72, 0.88};
  // Radius 2.8: boxes about 1.5 high, lights 9-10 up: penumbrae about r = 0.525 wide.
  s.lights = {{{-4, 10, 5}, {0.8, 0.77, 0.7}, 2.8}, {{6, 9, -3}, {0.5, 0.55, 0.65}, 2.8}};
  s.mat("floor", diffuse(0.75, 0.73, 0.68));
  s.mat("stone", diffuse(0.62, 0.6, 0.58));
  s.mat("red", diffuse(0.78, 0.2, 0.15));
  s.mat("blue", diffuse(0.2, 0.35, 0.75));
  s.mat("mirror", mirror_mat());
  s.mat("glass", glass_mat());

  s.obj("ground", s.mesh("ground.obj", ground_quad(6)), "floor");
  Mesh ped;  // stepped pedestal under the glass ball
  add_aabox(ped, {-0.9, 0, -0.9}, {0.9, 0.25, 0.9});
  add_frustum(ped, {0, 0.25, 0}, {0, 1.0, 0}, 0.5, 0.45, 16);
  add_aabox(ped, {-0.6, 1.0, -0.6}, {0.6, 1.12, 0.6});
  s.obj("pedestal", s.mesh("pedestal.obj", ped), "stone", {translate({0.5, 0, 0.5})});
  Mesh ball;
  add_sphere(ball, {0, 0, 0}, {1, 1, 1}, 32, 16);  // 992
  s.obj("glass_ball", s.mesh("glass_ball.obj", ball), "glass", {scale(0.8), translate({0.5, 1.92, 0.5})}).smooth = true;
  Mesh cube;  // unit cube with its base at the origin, instanced
  add_aabox(cube, {-0.5, 0, -0.5}, {0.5, 1, 0.5});
  std::string c = s.mesh("cube.obj", cube);
  s.obj("box_red", c, "red", {scale(1.2), rotate_y(20), translate({-2.4, 0, 1.2})});
  s.obj("box_blue", c, "blue", {scale(V3{0.9, 1.8, 0.9}), rotate_y(-15), translate({2.8, 0, -1.0})});
  s.obj("box_small", c, "", {scale(0.6), rotate_y(40), translate({-2.3, 1.2, 1.2})}).inl = {{0.9, 0.75, 0.2}, 0, 0, 1};
  Mesh cyl;
  add_frustum(cyl, {0, 0, 0}, {0, 1.4, 0}, 0.45, 0.45, 24);
  s.obj("column", s.mesh("column.obj", cyl), "stone", {translate({2.6, 0, 2.4})});
  Mesh panel;  // 4 x 2.6 mirror in a frame-less slab
  add_aabox(panel, {-2, 0, -0.05}, {2, 2.6, 0.05});
  s.obj("mirror", s.mesh("mirror.obj", panel), "mirror", {rotate_y(20), translate({-0.8, 0, -3.6})});
  return s;
}

int usage() {
  std::fprintf(stderr,
               "usage: gen_scenes OUTDIR            write gazebo.json, park.json, garden.json and\n"
               "                                    OUTDIR/generated/<scene>/ meshes\n"
               "       gen_scenes --default OUTDIR  write OUTDIR/default.json and OUTDIR/default/\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  bool def = false;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--default") def = true;
    else if (a == "-h" || a == "--help") return usage(), 0;
    else if (!a.empty() && a[0] == '-') return usage();
    else if (out.empty()) out = a;
    else return usage();
  }
  if (out.empty()) return usage();
  try {
    fs::path dir(out);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
      throw std::runtime_error("cannot create output directory " + out + (ec ? ": " + ec.message() : ""));
    if (def) {
      write_scene(dir, make_default());
    } else {
      write_scene(dir, make_gazebo());
      write_scene(dir, make_park());
      write_scene(dir, make_garden());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gen_scenes: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
