// camera.depth on Embree (see camera_depth.h). Inactive packet lanes (at the
// image border) hold a copy of an active lane's ray: Debian's Embree build
// asserts on garbage even in masked-off lanes.
#include "pipeline/camera_depth.h"

#include <cmath>

#include "pipeline/camera_rays.h"
#include "pipeline/tiles.h"

namespace lmm {

HitBuffer camera_depth_embree(const Scene& scene, const EmbreeKernel& es, bool reverse_tiles,
                              const std::atomic<bool>* cancel, std::atomic<int>* tiles_done) {
  const int W = scene.camera.width, H = scene.camera.height;
  HitBuffer buf;
  buf.width = W, buf.height = H;
  buf.hits.resize(size_t(W) * H);
  const CameraRays cam(scene.camera);
  const glm::vec3 org = cam.origin();

  for_each_tile(W, H, reverse_tiles, cancel, tiles_done, [&](const Tile& t) {
    RTCIntersectContext ctx;
    for (int by = t.y0; by < t.y1; by += 4) {
      for (int bx = t.x0; bx < t.x1; bx += 4) {
        alignas(64) int valid[16];
        alignas(64) RTCRayHit16 rh;
        for (int k = 0; k < 16; ++k) {
          int x = bx + (k & 3), y = by + (k >> 2);
          bool active = x < t.x1 && y < t.y1;
          valid[k] = active ? -1 : 0;
          glm::vec3 d = cam.direction(active ? x : bx, active ? y : by);
          rh.ray.org_x[k] = org.x, rh.ray.org_y[k] = org.y, rh.ray.org_z[k] = org.z;
          rh.ray.dir_x[k] = d.x, rh.ray.dir_y[k] = d.y, rh.ray.dir_z[k] = d.z;
          rh.ray.tnear[k] = 0.0f;
          rh.ray.tfar[k] = INFINITY;
          rh.ray.time[k] = 0.0f;
          rh.ray.mask[k] = 0xFFFFFFFFu;
          rh.ray.id[k] = unsigned(k);
          rh.ray.flags[k] = 0;
          rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        rtcIntersect16(valid, es.all(), &ctx, &rh);
        for (int k = 0; k < 16; ++k) {
          if (!valid[k]) continue;
          int x = bx + (k & 3), y = by + (k >> 2);
          RayHitRecord& h = buf.hits[size_t(y) * W + x];
          if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID)
            h = {rh.ray.tfar[k], rh.hit.geomID[k], rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k]};
        }
      }
    }
  });
  return buf;
}

}  // namespace lmm
