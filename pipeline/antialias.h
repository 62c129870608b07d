// Adaptive supersampling, as POV-Ray's +A does it (method 1, one step): after
// the one-sample image, a pixel whose value differs from one of its four
// neighbours' by more than a threshold is rendered again with n x n
// sub-samples at the centres of an n x n grid of cells over the pixel, and
// replaced by their mean (a box filter; no other filter is offered). The
// difference is the largest channel difference of the linear values clamped to
// [0, 1]; threshold 0 supersamples every pixel. The sub-samples' rays are
// primary rays like any other: lmm builds their interpolation sets on the spot
// (rule (2), the same node stores), rt and area trace their shadow rays. The
// sub-pixel hits are always Embree's, whatever served camera.depth.
// Parameters: n (render.aa, --aa; 1 = off, up to kMaxAa), threshold
// (render.aa_threshold, --aa-threshold). Limits: no recursion into
// sub-pixels, no jitter; deterministic (the same bits for any thread count).
#pragma once
#include <atomic>
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "pipeline/camera_rays.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/tracer.h"

namespace lmm {

// The pixels (y * width + x, ascending) to supersample in img.
std::vector<uint32_t> aa_pixels(const Image& img, double threshold);

// Replaces each listed pixel of img by the mean of its n x n sub-samples,
// shaded by `shader` (lmm: `lmm` is its policy; else null); `done` counts the
// pixels finished, `cancel` stops early. Returns the sub-samples traced.
uint64_t supersample(const Tracer& shader, const LightMeshMethod* lmm, const CameraRays& cam,
                     const glm::vec3& background, int n, const std::vector<uint32_t>& pixels,
                     Image& img, RayCounters& rc, std::atomic<int>* done,
                     const std::atomic<bool>* cancel);

}  // namespace lmm
