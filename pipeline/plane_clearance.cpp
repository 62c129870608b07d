// Planar groups and their lazily computed clearance (see plane_clearance.h).
#include "pipeline/plane_clearance.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>

#include "backends/embree/embree_kernel.h"

namespace lmm {

namespace {

constexpr int kBrick = 4;

float float_ulp(double m) {
  const float f = float(std::max(m, 1e-30));
  return std::nextafter(f, INFINITY) - f;
}

// Squared distance from p to triangle abc (Ericson, Real-Time Collision
// Detection, 5.1.5: the closest point by Voronoi region).
double dist2_point_triangle(glm::dvec3 p, glm::dvec3 a, glm::dvec3 b, glm::dvec3 c) {
  auto len2 = [](glm::dvec3 v) { return glm::dot(v, v); };
  const glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return len2(ap);
  const glm::dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return len2(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return len2(p - (a + d1 / (d1 - d3) * ab));
  const glm::dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return len2(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return len2(p - (a + d2 / (d2 - d6) * ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return len2(p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b)));
  const double inv = 1.0 / (va + vb + vc);
  return len2(p - (a + ab * (vb * inv) + ac * (vc * inv)));
}

struct Plane {
  glm::dvec3 n;
  double d;
  double tol;
};

// The plane of o's largest triangle, if every vertex of o lies on it to
// within one ulp of o's largest coordinate.
bool planar(const Object& o, Plane* out) {
  if (o.triangles.empty()) return false;
  double best = 0.0;
  glm::dvec3 n(0.0);
  glm::dvec3 p0(0.0);
  for (const glm::u32vec3& t : o.triangles) {
    const glm::dvec3 a(o.positions[t.x]), b(o.positions[t.y]), c(o.positions[t.z]);
    const glm::dvec3 x = glm::cross(b - a, c - a);
    const double l = glm::dot(x, x);
    if (l > best) best = l, n = x, p0 = a;
  }
  if (!(best > 0.0)) return false;
  n /= std::sqrt(best);
  int big = 0;  // sign convention: the largest component of n is positive
  for (int a = 1; a < 3; ++a)
    if (std::fabs(n[a]) > std::fabs(n[big])) big = a;
  if (n[big] < 0) n = -n;
  double scale = 0.0;
  for (const glm::vec3& v : o.positions)
    scale =
        std::max({scale, double(std::fabs(v.x)), double(std::fabs(v.y)), double(std::fabs(v.z))});
  const Plane pl{n, glm::dot(n, p0), double(float_ulp(scale))};
  for (const glm::vec3& v : o.positions)
    if (std::fabs(glm::dot(pl.n, glm::dvec3(v)) - pl.d) > pl.tol) return false;
  *out = pl;
  return true;
}

bool lies_on(const Object& o, const Plane& pl, double tol) {
  for (const glm::vec3& v : o.positions)
    if (std::fabs(glm::dot(pl.n, glm::dvec3(v)) - pl.d) > tol) return false;
  return true;
}

struct QueryCtx {
  const Scene* scene;
  const std::vector<int>* group_of;  // every object's group, left-out ones too
  int group;
  glm::dvec3 x;
  double best2;
};

bool nearest_other(RTCPointQueryFunctionArguments* a) {
  QueryCtx& c = *static_cast<QueryCtx*>(a->userPtr);
  if ((*c.group_of)[a->geomID] == c.group) return false;  // the plane's own triangles
  const Object& o = c.scene->objects[a->geomID];
  const glm::u32vec3 t = o.triangles[a->primID];
  const double d2 =
      dist2_point_triangle(c.x, glm::dvec3(o.positions[t.x]), glm::dvec3(o.positions[t.y]),
                           glm::dvec3(o.positions[t.z]));
  if (d2 >= c.best2) return false;
  c.best2 = d2;
  // Rounded up: the query must still reach a triangle at exactly this distance.
  a->query->radius = std::nextafter(float(std::sqrt(d2)), INFINITY);
  return true;
}

}  // namespace

struct PlaneClearance::Group {
  Plane plane;
  glm::ivec3 lo{0}, dims{0}, bricks{0};
  std::unique_ptr<float[]> rho2;                  // uninitialised: pages are touched brick by brick
  std::unique_ptr<std::atomic<uint8_t>[]> state;  // per brick: 0 unknown, 1 computing, 2 ready
};

PlaneClearance::PlaneClearance(const Scene& scene, const EmbreeKernel& kernel,
                               const LightMeshGrid& grid, double r, double on_plane)
    : scene_(scene), kernel_(kernel), grid_(grid), r_(r) {
  const glm::dvec3 far = grid.position(glm::max(grid.dims - 1, glm::ivec3(0)));
  const double big =
      std::max({std::fabs(grid.origin.x), std::fabs(grid.origin.y), std::fabs(grid.origin.z),
                std::fabs(far.x), std::fabs(far.y), std::fabs(far.z)});
  margin_ = on_plane + 64.0 * double(float_ulp(big));

  // Group the planar objects that can be shaded with a light term by plane.
  std::vector<int> all(scene.objects.size(), -1);
  std::vector<Plane> planes;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    if (scene.materials[o.material].kd == glm::vec3(0.0f)) continue;
    Plane pl;
    if (!planar(o, &pl)) continue;
    size_t g = 0;
    for (; g < planes.size(); ++g)
      if (glm::dot(planes[g].n, pl.n) > 1.0 - 1e-12 &&
          lies_on(o, planes[g], std::max(planes[g].tol, pl.tol)))
        break;
    if (g == planes.size())
      planes.push_back(pl);
    else
      planes[g].tol = std::max(planes[g].tol, pl.tol);
    all[i] = int(g);
  }
  // Each group's node box: its vertices' bounds grown by r (+ margins).
  group_.assign(scene.objects.size(), -1);
  std::vector<int> kept(planes.size(), -1);
  for (size_t g = 0; g < planes.size(); ++g) {
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
    for (size_t i = 0; i < scene.objects.size(); ++i)
      if (all[i] == int(g))
        for (const glm::vec3& v : scene.objects[i].positions)
          lo = glm::min(lo, glm::dvec3(v)), hi = glm::max(hi, glm::dvec3(v));
    const double grow = r + 4.0 * margin_;
    glm::ivec3 nlo, nhi;
    for (int a = 0; a < 3; ++a) {
      nlo[a] = std::max(0, int(std::ceil((lo[a] - grow - grid.origin[a]) / grid.h)));
      nhi[a] =
          std::min(grid.dims[a] - 1, int(std::floor((hi[a] + grow - grid.origin[a]) / grid.h)));
    }
    if (nhi.x < nlo.x || nhi.y < nlo.y || nhi.z < nlo.z) continue;
    const glm::ivec3 dims = nhi - nlo + 1;
    if (uint64_t(dims.x) * uint64_t(dims.y) * uint64_t(dims.z) > kMaxNodes) continue;
    auto grp = std::make_unique<Group>();
    grp->plane = planes[g];
    grp->lo = nlo, grp->dims = dims;
    grp->bricks = (dims + kBrick - 1) / kBrick;
    grp->rho2.reset(new float[size_t(dims.x) * dims.y * dims.z]);
    grp->state.reset(
        new std::atomic<uint8_t>[size_t(grp->bricks.x) * grp->bricks.y * grp->bricks.z]());
    View v;
    v.lo = nlo, v.dims = dims, v.rho2 = grp->rho2.get();
    v.n = glm::vec3(planes[g].n), v.d = float(planes[g].d);
    v.front = float(margin_);
    kept[g] = int(groups_.size());
    groups_.push_back(std::move(grp));
    views_.push_back(v);
  }
  // The point queries skip the group's own objects: the kept index per object.
  for (size_t i = 0; i < all.size(); ++i)
    if (all[i] >= 0) group_[i] = kept[size_t(all[i])];
}

PlaneClearance::~PlaneClearance() = default;

void PlaneClearance::compute_brick(int g, glm::ivec3 brick) const {
  const Group& grp = *groups_[size_t(g)];
  const glm::ivec3 b0 = brick * kBrick;
  const glm::ivec3 b1 = glm::min(b0 + kBrick, grp.dims);
  // The farthest a ray origin can be from a node of its set: r, plus the
  // origin's offset off the surface (far below the margin).
  const double reach = r_ + 2.0 * margin_;
  for (int z = b0.z; z < b1.z; ++z)
    for (int y = b0.y; y < b1.y; ++y)
      for (int x = b0.x; x < b1.x; ++x) {
        const glm::ivec3 n = grp.lo + glm::ivec3(x, y, z);
        const glm::dvec3 p = grid_.position(n);
        float& out =
            grp.rho2[size_t(x) + size_t(grp.dims.x) * (size_t(y) + size_t(grp.dims.y) * z)];
        if (std::fabs(glm::dot(grp.plane.n, p) - grp.plane.d) <= margin_) {
          out = -1.0f;  // on the plane: the shortcut never applies
          continue;
        }
        QueryCtx ctx{&scene_, &group_, g, p, reach * reach};
        RTCPointQuery q;
        q.x = float(p.x), q.y = float(p.y), q.z = float(p.z);
        q.radius = std::nextafter(float(reach), INFINITY);
        q.time = 0.0f;
        RTCPointQueryContext qc;
        rtcInitPointQueryContext(&qc);
        rtcPointQuery(kernel_.all(), &q, &qc, nearest_other, &ctx);
        const double rho = std::sqrt(ctx.best2) - margin_;
        out = rho > 0.0 ? float(rho * rho) : -1.0f;
        // float(rho^2) may round up by half an ulp: far below the margin.
      }
  computed_.fetch_add(uint64_t(b1.x - b0.x) * (b1.y - b0.y) * (b1.z - b0.z),
                      std::memory_order_relaxed);
}

bool PlaneClearance::prepare(int g, glm::ivec3 lo, glm::ivec3 hi) const {
  const Group& grp = *groups_[size_t(g)];
  const glm::ivec3 a = glm::max(lo - grp.lo, glm::ivec3(0));
  const glm::ivec3 b = glm::min(hi - grp.lo, grp.dims - 1);
  if (b.x < a.x || b.y < a.y || b.z < a.z) return true;  // nothing of the box: no lane passes
  bool ok = true;
  const glm::ivec3 ba = a / kBrick, bb = b / kBrick;
  for (int z = ba.z; z <= bb.z; ++z)
    for (int y = ba.y; y <= bb.y; ++y)
      for (int x = ba.x; x <= bb.x; ++x) {
        std::atomic<uint8_t>& st =
            grp.state[size_t(x) + size_t(grp.bricks.x) * (size_t(y) + size_t(grp.bricks.y) * z)];
        uint8_t s = st.load(std::memory_order_acquire);
        if (s == 2) continue;
        if (s == 0 && st.compare_exchange_strong(s, 1, std::memory_order_acq_rel)) {
          compute_brick(g, {x, y, z});
          st.store(2, std::memory_order_release);
        } else {
          ok = false;  // another thread is on it
        }
      }
  return ok;
}

uint64_t PlaneClearance::bytes() const {
  uint64_t b = 0;
  for (const auto& g : groups_) b += uint64_t(g->bricks.x) * g->bricks.y * g->bricks.z;
  return b + computed_.load() * sizeof(float);
}

}  // namespace lmm
