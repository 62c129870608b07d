// Stage shade for up to 16 surface points at once, whatever rays hit them:
// S_l of all of them together by the shader's visibility policy (rt: 16-wide
// shadow-ray packets per light; lmm: its sets built or read and the node
// values fetched once; area: the lights sampled), then each point's radiance.
// lmm and `--penumbra light` trace reflection and refraction breadth first
// (shade_block.h), rt and area depth first, point by point. The primary hits of a pixel block and
// the sub-samples of an anti-aliased pixel (antialias.h) both come here.
#pragma once
#include <glm/vec3.hpp>

#include "pipeline/lightmesh_method.h"
#include "pipeline/tracer.h"

namespace lmm {

// sp, dir (the rays' directions) and need ([point][light], from
// Tracer::lights_needed) describe n <= 16 hits at recursion depth 0; their
// radiances go to color. lmm is the light mesh when the method is lmm (the
// tracer's policy then), else null.
void shade_points(const Tracer& tracer, const LightMeshMethod* lmm, int n, const SurfacePoint* sp,
                  const glm::vec3* dir, const uint8_t* need, glm::vec3* color, RayCounters& rc);

}  // namespace lmm
