// The local term of the Whitted model (Tracer::local_term: ambient plus the
// diffuse terms of the lights with S_l given) for up to 16 points at once: the
// points of a 4x4 pixel block, in the shade stage. Each lane does the same
// IEEE operations in the same order as Tracer::local_term (glm's normalize is
// v * (1 / sqrt(dot(v, v))), dot sums x, y, then z), so the colors are the same
// bits; the loops run over the points so that the compiler makes vector code of
// them (a 16-wide normalize instead of sixteen scalar ones).
#pragma once
#include <cstdint>
#include <glm/vec3.hpp>

#include "core/scene.h"
#include "pipeline/tracer.h"

namespace lmm {

// Up to 16 shaded points in structure-of-arrays form; lanes past n (or
// without a hit) hold zeros.
struct BlockPoints {
  alignas(64) float px[16], py[16], pz[16], nx[16], ny[16], nz[16];
  uint32_t object[16];
  int n = 0;
};

// color[k] for the points of `pts`: need[l] has bit k set where point k
// needs light l, whose S_l is S[l * 16 + k].
void local_terms_soa(const Tracer& tracer, const BlockPoints& pts, const uint16_t* need,
                     const float* S, glm::vec3* color);

// The same for n <= 16 surface points, need and S being [point][light].
void local_terms16(const Tracer& tracer, const SurfacePoint* sp, int n, const uint8_t* need,
                   const float* S, glm::vec3* color);

// Lights needed (Tracer::lights_needed, the same operations) for the points
// of `pts` whose bit is set in `lanes`, which must leave out those whose
// material has kd = 0 (ObjectShading::lit): need[l], bit k for point k.
void lights_needed_soa(const Tracer& tracer, const BlockPoints& pts, uint16_t lanes,
                       uint16_t* need);

}  // namespace lmm
