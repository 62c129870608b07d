// The LEAK of an approximate render against the ray-traced one (issue 6,
// docs/benchmarks.md "Leak"): LMM spreads every shadow edge over a band of
// width about r, so near an RT shadow edge LMM may differ from RT; away from
// every edge it should equal RT. The leak is the share of the image's pixels
// that are farther than r (projected into the image) from every RT shadow
// edge and whose value still differs from RT by more than 1/255.
//
// The three pieces, kept apart so that each can be tested on tiny inputs:
//   shadow_edge_mask   which pixels lie on an RT shadow edge
//   distance_to_mask   exact Euclidean distance (pixels) to the nearest one
//   leak_share         the leak, given that distance and r in pixels
#pragma once
#include <cstddef>
#include <cstdint>
#include <glm/vec3.hpp>
#include <vector>

#include "core/image.h"

namespace lmm {

// Edge pixels. `vis` holds, per pixel, `lights` values: the lit-ness θ_l·S_l
// of each light at the pixel's primary hit as RT computes it (0 for a light
// behind the surface). `valid[p]` = 0 for pixels without a primary hit (the
// background), which never form edges. Pixel p is an edge pixel when p is
// valid and some 4-neighbour q is valid with |vis_l(p) - vis_l(q)| > 1/255
// for some light l: both sides of a lit/shadow boundary are marked.
std::vector<uint8_t> shadow_edge_mask(int width, int height, int lights,
                                      const std::vector<float>& vis,
                                      const std::vector<uint8_t>& valid);

// Euclidean distance from each pixel centre to the nearest pixel with
// mask != 0 (0 on the mask; +infinity everywhere when the mask is empty).
// Exact: the separable squared-distance transform of Felzenszwalb and
// Huttenlocher (2012), rows then columns.
std::vector<float> distance_to_mask(int width, int height, const std::vector<uint8_t>& mask);

struct LeakResult {
  double share = 0;   // leak pixels / all pixels of the image
  size_t pixels = 0;  // leak pixels
  size_t domain = 0;  // pixels eligible (radius_px >= 0)
};

// A pixel p leaks when radius_px[p] >= 0 (p is in the domain; negative marks
// pixels left out, e.g. the background or mirrors whose shadows come from
// elsewhere), edge_distance[p] > radius_px[p], and the largest channel
// difference |approx - rt| at p exceeds 1/255 (as in compare_images).
// Throws InputError when the sizes differ.
LeakResult leak_share(const Image& rt, const Image& approx, const std::vector<float>& edge_distance,
                      const std::vector<float>& radius_px);

// The same leak with the distance taken in the scene instead of the image:
// p leaks when domain[p] != 0, no edge pixel q (edge[q] != 0) has its
// primary-hit point within r of p's (|points[q] - points[p]| < r), and p is
// off by more than 1/255. No foreshortening: a band of width r on a ground
// seen at a grazing angle is thinner in the image than r projected at the
// pixel's depth, which the image-space leak_share ignores.
LeakResult leak_share_3d(const Image& rt, const Image& approx, const std::vector<glm::vec3>& points,
                         const std::vector<uint8_t>& edge, const std::vector<uint8_t>& domain,
                         double r);

}  // namespace lmm
