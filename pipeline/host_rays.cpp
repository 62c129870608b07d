// The host's rays for modules (see host_rays.h).
#include "pipeline/host_rays.h"

#include <cmath>

namespace lmm {

namespace {

// One call of the table: its arrays checked, the kernel's work not logged
// for the bench's replays, and no exception across the C ABI (0 = ok).
template <class Work>
int serve(void* host, const float* points, uint32_t count, const float* to, const float* out,
          Work&& work) {
  if (count && (!points || !out || !to)) return 1;
  try {
    const RayLog::Scope not_logged(nullptr);
    work(*static_cast<const EmbreeKernel*>(host), glm::vec3(to[0], to[1], to[2]));
    return 0;
  } catch (...) {
    return 1;
  }
}

int transmittance(void* host, const float* points, uint32_t count, const float* to, float tnear,
                  float* out) {
  return serve(host, points, count, to, out, [&](const EmbreeKernel& k, glm::vec3 L) {
    k.node_transmittance(points, count, L, tnear, out);
  });
}

int opaque_blocker(void* host, const float* points, uint32_t count, const float* to, float tnear,
                   float* dist) {
  return serve(host, points, count, to, dist, [&](const EmbreeKernel& k, glm::vec3 L) {
    k.node_blockers(points, count, L, tnear, dist);
  });
}

}  // namespace

HostRays::HostRays(const EmbreeKernel& kernel) {
  table_.struct_size = sizeof(lmm_host_rays);
  table_.host = const_cast<EmbreeKernel*>(&kernel);  // the calls take it back as const
  table_.transmittance = transmittance;
  table_.opaque_blocker = opaque_blocker;
}

}  // namespace lmm
