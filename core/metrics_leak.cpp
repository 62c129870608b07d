// Shadow-edge mask, distance transform and leak (see metrics_leak.h).
#include "core/metrics_leak.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <limits>
#include <unordered_map>

#include "core/error.h"

namespace lmm {

namespace {

constexpr double kOver = 1.0 / 255.0;

bool differs(const float* a, const float* b, int lights) {
  for (int l = 0; l < lights; ++l)
    if (std::fabs(double(a[l]) - double(b[l])) > kOver) return true;
  return false;
}

// 1D squared distance transform of f (0 on the mask, +inf elsewhere, or the
// column pass's input) into d: d[q] = min_p (q - p)^2 + f[p].
void dt1d(const std::vector<double>& f, std::vector<double>& d, std::vector<int>& v,
          std::vector<double>& z) {
  const int n = int(f.size());
  const double inf = std::numeric_limits<double>::infinity();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] == inf) continue;
    // Lower envelope of parabolas rooted at finite samples only.
    double s = -inf;
    while (k >= 0) {
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * q - 2.0 * p);
      if (s <= z[k]) {
        --k;
        continue;
      }
      break;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -inf : s;
    z[k + 1] = inf;
  }
  if (k < 0) {
    std::fill(d.begin(), d.end(), inf);
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const double dq = double(q) - v[j];
    d[q] = dq * dq + f[v[j]];
  }
}

}  // namespace

std::vector<uint8_t> shadow_edge_mask(int width, int height, int lights,
                                      const std::vector<float>& vis,
                                      const std::vector<uint8_t>& valid) {
  const size_t n = size_t(width) * height;
  if (valid.size() != n || vis.size() != n * size_t(lights))
    throw InputError(
        fmt::format("shadow_edge_mask: {}x{} pixels, {} lights: got {} valid flags "
                    "and {} values",
                    width, height, lights, valid.size(), vis.size()));
  std::vector<uint8_t> mask(n, 0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t p = size_t(y) * width + x;
      if (!valid[p]) continue;
      // Right and down neighbours: each pair is looked at once, both marked.
      const size_t qs[2] = {x + 1 < width ? p + 1 : p, y + 1 < height ? p + width : p};
      for (size_t q : qs) {
        if (q == p || !valid[q]) continue;
        if (differs(&vis[p * lights], &vis[q * lights], lights)) mask[p] = mask[q] = 1;
      }
    }
  return mask;
}

std::vector<float> distance_to_mask(int width, int height, const std::vector<uint8_t>& mask) {
  const size_t n = size_t(width) * height;
  if (mask.size() != n)
    throw InputError(fmt::format("distance_to_mask: {}x{} pixels but {} mask values", width, height,
                                 mask.size()));
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> sq(n);
  const int m = std::max(width, height);
  std::vector<double> f, d;
  std::vector<int> v(size_t(m) + 1);
  std::vector<double> z(size_t(m) + 2);
  // Columns first (vertical distance to the mask), then rows over those.
  f.resize(size_t(height));
  d.resize(size_t(height));
  for (int x = 0; x < width; ++x) {
    for (int y = 0; y < height; ++y) f[y] = mask[size_t(y) * width + x] ? 0.0 : inf;
    dt1d(f, d, v, z);
    for (int y = 0; y < height; ++y) sq[size_t(y) * width + x] = d[y];
  }
  f.resize(size_t(width));
  d.resize(size_t(width));
  std::vector<float> out(n);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) f[x] = sq[size_t(y) * width + x];
    dt1d(f, d, v, z);
    for (int x = 0; x < width; ++x) out[size_t(y) * width + x] = float(std::sqrt(d[x]));
  }
  return out;
}

LeakResult leak_share(const Image& rt, const Image& approx, const std::vector<float>& edge_distance,
                      const std::vector<float>& radius_px) {
  const size_t n = size_t(rt.width) * rt.height;
  if (approx.width != rt.width || approx.height != rt.height || edge_distance.size() != n ||
      radius_px.size() != n)
    throw InputError(fmt::format(
        "leak: the images ({}x{} and {}x{}), edge distances ({}) and radii ({}) differ in size",
        rt.width, rt.height, approx.width, approx.height, edge_distance.size(), radius_px.size()));
  LeakResult r;
  for (size_t p = 0; p < n; ++p) {
    if (!(radius_px[p] >= 0.0f)) continue;
    ++r.domain;
    if (!(edge_distance[p] > radius_px[p])) continue;
    double e = 0;
    for (int c = 0; c < 3; ++c)
      e = std::max(e, std::fabs(double(rt.rgb[3 * p + c]) - double(approx.rgb[3 * p + c])));
    if (e > kOver) ++r.pixels;
  }
  r.share = n ? double(r.pixels) / double(n) : 0.0;
  return r;
}

LeakResult leak_share_3d(const Image& rt, const Image& approx, const std::vector<glm::vec3>& points,
                         const std::vector<uint8_t>& edge, const std::vector<uint8_t>& domain,
                         double r) {
  const size_t n = size_t(rt.width) * rt.height;
  if (approx.width != rt.width || approx.height != rt.height || points.size() != n ||
      edge.size() != n || domain.size() != n)
    throw InputError(fmt::format(
        "leak: the images ({}x{} and {}x{}), points ({}), edge ({}) and domain ({}) differ in size",
        rt.width, rt.height, approx.width, approx.height, points.size(), edge.size(),
        domain.size()));
  // Edge points hashed into cubes whose diagonal is just under r: a pixel
  // whose own cube holds an edge point is near at once (the dense case, e.g.
  // foliage); otherwise the cubes within r, 2 on each side, are searched.
  const double side = 0.999 * r / std::sqrt(3.0);
  auto cell = [&](glm::vec3 x) { return glm::ivec3(glm::floor(glm::dvec3(x) / side)); };
  struct CellHash {
    size_t operator()(glm::ivec3 c) const {
      return (size_t(uint32_t(c.x)) * 73856093u) ^ (size_t(uint32_t(c.y)) * 19349663u) ^
             (size_t(uint32_t(c.z)) * 83492791u);
    }
  };
  std::unordered_map<glm::ivec3, std::vector<glm::vec3>, CellHash> cells;
  if (r > 0)
    for (size_t p = 0; p < n; ++p)
      if (edge[p]) cells[cell(points[p])].push_back(points[p]);
  const double r2 = r * r;
  LeakResult res;
  for (size_t p = 0; p < n; ++p) {
    if (!domain[p]) continue;
    ++res.domain;
    double e = 0;
    for (int c = 0; c < 3; ++c)
      e = std::max(e, std::fabs(double(rt.rgb[3 * p + c]) - double(approx.rgb[3 * p + c])));
    if (!(e > kOver)) continue;
    if (!(r > 0)) {  // nothing lies closer than 0
      ++res.pixels;
      continue;
    }
    const glm::ivec3 c0 = cell(points[p]);
    bool near = cells.count(c0) > 0;
    for (int dz = -2; dz <= 2 && !near; ++dz)
      for (int dy = -2; dy <= 2 && !near; ++dy)
        for (int dx = -2; dx <= 2 && !near; ++dx) {
          auto it = cells.find(c0 + glm::ivec3(dx, dy, dz));
          if (it == cells.end()) continue;
          for (const glm::vec3& q : it->second) {
            const glm::dvec3 d = glm::dvec3(q) - glm::dvec3(points[p]);
            if (glm::dot(d, d) < r2) {
              near = true;
              break;
            }
          }
        }
    if (!near) ++res.pixels;
  }
  res.share = n ? double(res.pixels) / double(n) : 0.0;
  return res;
}

}  // namespace lmm
