// Adaptive supersampling, as POV-Ray's +A does it (method 1), in two steps:
// after the one-sample image, a pixel whose value differs from one of its four
// neighbours' by more than a threshold T is rendered again at the centres of
// the four corner cells of an n x n grid over the pixel; if those four and
// its one-sample value agree to kAaRefineGap * T the pixel is the mean of the
// five, else it gets all n x n sub-samples and their mean (a box filter; no
// other filter is offered). Both sides of an edge are flagged, and the side
// the edge does not cross is uniform inside: the corners spare it the other
// n x n - 4. The five already halve a flagged pixel's error; the n x n pay
// where they still differ by more than 2 T (docs/benchmarks.md,
// "Anti-aliasing", the refinement gap swept). The difference is the largest
// channel difference of the linear values clamped to [0, 1]; threshold 0 supersamples every pixel
// with all n x n. The sub-samples' rays are primary rays like any other: lmm builds their
// interpolation sets on the spot (rule (2), the same node stores), rt and area trace their shadow
// rays. The sub-pixel hits are always Embree's, whatever served camera.depth. Parameters: n
// (render.aa, --aa; 1 = off, up to kMaxAa), threshold (render.aa_threshold, --aa-threshold).
// Limits: two levels, no deeper recursion, no jitter; a feature inside a pixel that misses all four
// corners is missed; deterministic (the same bits for any thread count).
#pragma once
#include <atomic>
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "pipeline/camera_rays.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/tracer.h"

namespace lmm {

// A flagged pixel gets all n x n sub-samples when its four corner samples
// and its centre differ by more than this many times T: at 1 most flagged
// pixels pay n x n for a gain the five nearly had (docs/benchmarks.md,
// "Anti-aliasing": the sweep that chose 2).
constexpr double kAaRefineGap = 2.0;

// Whether a flagged pixel whose corner cells' samples are `corners` and whose
// one-sample value is `centre` gets all n x n (threshold: T).
bool aa_refines(const glm::vec3 corners[4], const glm::vec3& centre, double threshold);

// The pixels (y * width + x, ascending) to supersample in img.
std::vector<uint32_t> aa_pixels(const Image& img, double threshold);

// Replaces each listed pixel of img by the mean of its sub-samples, shaded
// by `shader` (lmm: `lmm` is its policy; else null): for n > 2 and T > 0 the
// four corner cells first, and the mean of those four and the pixel's value
// in img unless aa_refines, else the mean of all n x n. `done` counts the pixels finished, `cancel`
// stops early. Returns the sub-samples traced; *refined gets the pixels given all n x n.
uint64_t supersample(const Tracer& shader, const LightMeshMethod* lmm, const CameraRays& cam,
                     const glm::vec3& background, int n, double threshold,
                     const std::vector<uint32_t>& pixels, Image& img, RayCounters& rc,
                     std::atomic<int>* done, const std::atomic<bool>* cancel, uint64_t* refined);

}  // namespace lmm
