// The host's rays offered to visibility modules (ABI 1.5, lmm_host_rays in
// backends/lmm_module.h): the render's own Embree BVH answers a module's
// node rays, so that the `embree` module need not build a second BVH over
// the same triangles (garden: 235k triangles, 0.07 s, a third of rt's time).
// The calls are EmbreeKernel::node_transmittance and node_blockers, the
// module's own code over its own BVH: the same rays, bit for bit. They are
// not logged for the bench's replays (RayLog): the host's own rays are.
#pragma once
#include "backends/lmm_module.h"
#include "core/embree/embree_kernel.h"

namespace lmm {

class HostRays {
 public:
  // `kernel` must outlive every module context given table().
  explicit HostRays(const EmbreeKernel& kernel);
  const lmm_host_rays* table() const { return &table_; }

 private:
  lmm_host_rays table_{};
};

}  // namespace lmm
