// Stage camera.depth: the closest hit of every pixel's primary ray, stored as
// (object, triangle, barycentrics, t) so that later stages rebuild the exact
// hit point. Served by Embree 16-wide ray packets over 4x4 pixel blocks.
#pragma once
#include <atomic>
#include <vector>

#include "backends/embree/embree_kernel.h"
#include "core/huge_alloc.h"
#include "core/scene.h"
#include "pipeline/tracer.h"

namespace lmm {

struct HitBuffer {
  int width = 0, height = 0;
  std::vector<RayHitRecord, HugePageAllocator<RayHitRecord>> hits;  // row-major, top to bottom
  const RayHitRecord& at(int x, int y) const { return hits[size_t(y) * width + x]; }
};

HitBuffer camera_depth_embree(const Scene& scene, const EmbreeKernel& es, bool reverse_tiles,
                              const std::atomic<bool>* cancel, std::atomic<int>* tiles_done);

}  // namespace lmm
