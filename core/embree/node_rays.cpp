// Lattice nodes' transmittance to a light and their blockers' distances
// (embree_kernel.h): the `embree` module's queries, kept beside the kernel so that the module over
// its own BVH and the host serving it over the host's (lmm_host_rays, pipeline/host_rays.cpp) make
// the same rays, bit for bit.
#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

#include "core/embree/embree_kernel.h"
#include "core/ray_offset.h"

namespace lmm {

uint64_t EmbreeKernel::node_transmittance(const float* points, uint32_t count, glm::vec3 to,
                                          float tnear, float* out) const {
  uint64_t packets = 0;
  for (uint32_t base = 0; base < count; base += 16) {
    const uint32_t n = std::min<uint32_t>(16, count - base);
    alignas(64) int valid[16];
    alignas(64) RTCRay16 r;
    for (uint32_t k = 0; k < 16; ++k) {
      // Masked-off lanes repeat lane 0: Debian's Embree asserts on garbage.
      const uint32_t src = base + (k < n ? k : 0);
      glm::vec3 x(points[3 * src], points[3 * src + 1], points[3 * src + 2]);
      glm::vec3 d = to - x;
      float dist = glm::length(d);
      valid[k] = (k < n && dist > 0.0f) ? -1 : 0;
      d = dist > 0.0f ? d / dist : glm::vec3(0, 0, 1);
      r.org_x[k] = x.x, r.org_y[k] = x.y, r.org_z[k] = x.z;
      r.dir_x[k] = d.x, r.dir_y[k] = d.y, r.dir_z[k] = d.z;
      r.tnear[k] = 0.0f;
      r.tfar[k] = dist > 0.0f ? shadow_tfar(x, to, dist) : 0.0f;
      // A surface through the node itself is not an occluder.
      if (r.tfar[k] > tnear) r.tnear[k] = tnear;
      r.time[k] = 0.0f;
      r.mask[k] = 0xFFFFFFFFu;
      r.id[k] = k;
      r.flags[k] = 0;
    }
    alignas(64) float T[16];
    occluded16(valid, r, /*see_transparent=*/false, /*coherent=*/true, T);
    ++packets;
    for (uint32_t k = 0; k < n; ++k) out[base + k] = valid[k] ? T[k] : 1.0f;  // invalid: at `to`
  }
  return packets;
}

void EmbreeKernel::node_blockers(const float* points, uint32_t count, glm::vec3 to, float tnear,
                                 float* dist) const {
  for (uint32_t base = 0; base < count; base += 16) {
    const uint32_t n = std::min<uint32_t>(16, count - base);
    alignas(64) int valid[16];
    glm::vec3 from[16];
    float t[16];
    for (uint32_t k = 0; k < 16; ++k) {
      const uint32_t src = base + (k < n ? k : 0);
      from[k] = {points[3 * src], points[3 * src + 1], points[3 * src + 2]};
      valid[k] = k < n ? -1 : 0;
    }
    opaque_blockers16(valid, from, to, tnear, t);
    std::copy(t, t + n, dist + base);
  }
}

}  // namespace lmm
