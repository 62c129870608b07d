// The host's rays for modules (see host_rays.h).
#include "pipeline/host_rays.h"

#include <cmath>

namespace lmm {

namespace {

int transmittance(void* host, const float* points, uint32_t count, const float* to, float tnear,
                  float* out) {
  if (count && (!points || !out || !to)) return 1;
  try {
    const RayLog::Scope not_logged(nullptr);
    static_cast<const EmbreeKernel*>(host)->node_transmittance(points, count, {to[0], to[1], to[2]},
                                                               tnear, out);
    return 0;
  } catch (...) {
    return 1;  // no exception crosses the C ABI
  }
}

int opaque_blocker(void* host, const float* points, uint32_t count, const float* to, float tnear,
                   float* dist) {
  if (count && (!points || !dist || !to)) return 1;
  try {
    const RayLog::Scope not_logged(nullptr);
    static_cast<const EmbreeKernel*>(host)->node_blockers(points, count, {to[0], to[1], to[2]},
                                                          tnear, dist);
    return 0;
  } catch (...) {
    return 1;
  }
}

}  // namespace

HostRays::HostRays(const EmbreeKernel& kernel) {
  table_.struct_size = sizeof(lmm_host_rays);
  table_.host = const_cast<EmbreeKernel*>(&kernel);  // the calls take it back as const
  table_.transmittance = transmittance;
  table_.opaque_blocker = opaque_blocker;
}

}  // namespace lmm
