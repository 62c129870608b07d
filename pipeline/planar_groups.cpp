// Planar objects grouped by plane (see planar_groups.h).
#include "pipeline/planar_groups.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/ray_offset.h"

namespace lmm {

namespace {

struct Plane {
  glm::dvec3 n;  // unit; its largest component positive
  double d;      // the plane is n . x = d
  double tol;
};

bool lies_on(const Object& o, const Plane& pl, double tol) {
  for (const glm::vec3& v : o.positions)
    if (std::fabs(glm::dot(pl.n, glm::dvec3(v)) - pl.d) > tol) return false;
  return true;
}

// The plane of o's largest triangle, if every vertex of o lies on it to
// within one ulp of o's largest coordinate.
bool planar(const Object& o, Plane* out) {
  double best = 0.0;
  glm::dvec3 n(0.0), p0(0.0);
  for (const glm::u32vec3& t : o.triangles) {
    const glm::dvec3 a(o.positions[t.x]), b(o.positions[t.y]), c(o.positions[t.z]);
    const glm::dvec3 x = glm::cross(b - a, c - a);
    const double l = glm::dot(x, x);
    if (l > best) best = l, n = x, p0 = a;
  }
  if (!(best > 0.0)) return false;
  n /= std::sqrt(best);
  int big = 0;
  for (int a = 1; a < 3; ++a)
    if (std::fabs(n[a]) > std::fabs(n[big])) big = a;
  if (n[big] < 0) n = -n;
  float scale = 0.0f;
  for (const glm::vec3& v : o.positions) scale = std::max(scale, max_abs(v));
  const Plane pl{n, glm::dot(n, p0), double(ulp_of(std::max(scale, 1e-30f)))};
  if (!lies_on(o, pl, pl.tol)) return false;
  *out = pl;
  return true;
}

}  // namespace

PlanarGroups::PlanarGroups(const Scene& scene) : group_(scene.objects.size(), -1) {
  std::vector<Plane> planes;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    if (scene.materials[o.material].kd == glm::vec3(0.0f)) continue;
    Plane pl;
    if (!planar(o, &pl)) continue;
    size_t g = 0;
    while (g < planes.size() && !(glm::dot(planes[g].n, pl.n) > 1.0 - 1e-12 &&
                                  lies_on(o, planes[g], std::max(planes[g].tol, pl.tol))))
      ++g;
    if (g == planes.size())
      planes.push_back(pl);
    else
      planes[g].tol = std::max(planes[g].tol, pl.tol);
    group_[i] = int(g);
  }
  groups_ = int(planes.size());
}

}  // namespace lmm
