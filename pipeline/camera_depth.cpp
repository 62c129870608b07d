// camera.depth on Embree (see camera_depth.h). Inactive packet lanes (at the
// image border) hold a copy of an active lane's ray: Debian's Embree build
// asserts on garbage even in masked-off lanes.
#include "pipeline/camera_depth.h"

#include <chrono>
#include <cmath>
#include <glm/geometric.hpp>

#include "pipeline/camera_rays.h"
#include "pipeline/tiles.h"

namespace lmm {

void HitBuffer::allocate(int w, int h, bool records) {
  width = w, height = h;
  surfaces.resize(size_t(tile_count(w, h)) * (kTileSize * kTileSize));
  if (records) hits.resize(surfaces.size());
}

void camera_depth_embree_tile(const Tracer& tracer, const CameraRays& cam, const Tile& t,
                              HitBuffer& buf) {
  const glm::vec3 org = cam.origin();
  const bool records = !buf.hits.empty();
  for (int by = t.y0; by < t.y1; by += 4) {
    for (int bx = t.x0; bx < t.x1; bx += 4) {
      int valid[16];
      glm::vec3 dir[16];
      for (int k = 0; k < 16; ++k) {
        const int x = bx + (k & 3), y = by + (k >> 2);
        const bool active = x < t.x1 && y < t.y1;
        valid[k] = active ? -1 : 0;
        dir[k] = cam.direction(active ? x : bx, active ? y : by);
      }
      RayHitRecord h[16];
      tracer.closest_hits16(org, dir, valid, h);
      for (int k = 0; k < 16; ++k) {
        if (!valid[k]) continue;
        const size_t i = buf.index(bx + (k & 3), by + (k >> 2));
        buf.surfaces[i].object = UINT32_MAX;  // no hit; the buffers are not initialised
        if (h[k].hit()) buf.surfaces[i] = tracer.hit_surface(h[k], dir[k]);
        if (records) buf.hits[i] = h[k];
      }
    }
  }
}

HitBuffer camera_depth_embree(const Scene& scene, const EmbreeKernel& es, bool reverse_tiles,
                              const std::atomic<bool>* cancel, std::atomic<int>* tiles_done,
                              bool records) {
  const int W = scene.camera.width, H = scene.camera.height;
  HitBuffer buf;
  buf.allocate(W, H, records);
  const CameraRays cam(scene.camera);
  const Tracer tracer(scene, es);
  for_each_tile(W, H, reverse_tiles, cancel, tiles_done,
                [&](const Tile& t) { camera_depth_embree_tile(tracer, cam, t, buf); });
  return buf;
}

}  // namespace lmm

// ---- camera.depth from a module's visibility buffer ----

namespace lmm {

namespace {

// Moller-Trumbore in double without early rejection: the ray's parameters on
// the triangle's plane. false when the ray is parallel to the plane.
bool ray_triangle(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& v0,
                  const glm::dvec3& v1, const glm::dvec3& v2, double* t, double* u, double* v) {
  const glm::dvec3 e1 = v1 - v0, e2 = v2 - v0;
  const glm::dvec3 p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (!(std::abs(det) > 0.0)) return false;
  const glm::dvec3 s = o - v0;
  const glm::dvec3 q = glm::cross(s, e1);
  *u = glm::dot(s, p) / det;
  *v = glm::dot(d, q) / det;
  *t = glm::dot(e2, q) / det;
  return true;
}

}  // namespace

HitBuffer camera_depth_module(const Scene& scene, VisibilityModule& module, const EmbreeKernel& es,
                              ModuleDepthStats* stats, bool records) {
  using Clock = std::chrono::steady_clock;
  const int W = scene.camera.width, H = scene.camera.height;
  HitBuffer buf;
  buf.allocate(W, H, records);
  const Tracer tracer(scene, es);
  std::vector<uint32_t> obj(size_t(W) * H), tri(size_t(W) * H);
  auto t0 = Clock::now();
  module.camera_depth(scene.camera, obj.data(), tri.data());
  auto t1 = Clock::now();
  const CameraRays cam(scene.camera);
  const glm::vec3 org = cam.origin();
  const glm::dvec3 O(org);
  // A barycentric this far outside [0, 1] is a pixel centre on an edge in
  // float rounding: keep the module's triangle (clamped onto it). Further
  // out, the module and the ray disagree: ask Embree.
  constexpr double kEdge = 1e-5;
  std::atomic<uint64_t> hits{0}, fallback{0};
  for_each_tile(W, H, false, nullptr, nullptr, [&](const Tile& tile) {
    uint64_t h_local = 0, f_local = 0;
    for (int y = tile.y0; y < tile.y1; ++y)
      for (int x = tile.x0; x < tile.x1; ++x) {
        const size_t p = size_t(y) * W + x, i = buf.index(x, y);
        RayHitRecord scratch;
        RayHitRecord& rec = records ? buf.hits[i] : scratch;
        rec = RayHitRecord{};  // the buffers are not initialised
        buf.surfaces[i].object = UINT32_MAX;
        if (obj[p] == UINT32_MAX) continue;
        const glm::vec3 dir = cam.direction(x, y);
        bool ok = obj[p] < scene.objects.size() && tri[p] < scene.objects[obj[p]].triangles.size();
        double t = 0, u = 0, v = 0;
        if (ok) {
          const Object& o = scene.objects[obj[p]];
          const glm::u32vec3 T = o.triangles[tri[p]];
          ok = ray_triangle(O, glm::dvec3(dir), glm::dvec3(o.positions[T.x]),
                            glm::dvec3(o.positions[T.y]), glm::dvec3(o.positions[T.z]), &t, &u,
                            &v) &&
               t > 0.0 && u >= -kEdge && v >= -kEdge && u + v <= 1.0 + kEdge;
        }
        if (ok) {
          u = std::max(u, 0.0), v = std::max(v, 0.0);
          if (u + v > 1.0) u /= (u + v), v = 1.0 - u;
          rec = {float(t), obj[p], tri[p], float(u), float(v)};
          buf.surfaces[i] = tracer.hit_surface(rec, dir);
          ++h_local;
          continue;
        }
        RTCRayHit rh;
        rh.ray.org_x = org.x, rh.ray.org_y = org.y, rh.ray.org_z = org.z;
        rh.ray.dir_x = dir.x, rh.ray.dir_y = dir.y, rh.ray.dir_z = dir.z;
        rh.ray.tnear = 0.0f, rh.ray.tfar = INFINITY, rh.ray.time = 0.0f;
        rh.ray.mask = 0xFFFFFFFFu, rh.ray.id = 0, rh.ray.flags = 0;
        rh.hit.geomID = rh.hit.primID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        es.intersect1(rh);
        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
          rec = {rh.ray.tfar, rh.hit.geomID, rh.hit.primID, rh.hit.u, rh.hit.v};
          buf.surfaces[i] = tracer.hit_surface(rec, dir);
        }
        ++f_local;
      }
    hits += h_local, fallback += f_local;
  });
  if (stats) {
    stats->hits = hits.load(), stats->fallback = fallback.load();
    stats->module_s = std::chrono::duration<double>(t1 - t0).count();
    stats->rebuild_s = std::chrono::duration<double>(Clock::now() - t1).count();
  }
  return buf;
}

}  // namespace lmm
