// Stage shade, method lmm (and `--penumbra light`, through its policy's
// visibility_batch), for the primary hits of one 4x4 pixel block. The
// reflection and refraction rays of the block are traced breadth first, level
// by level (a level's reflections, then its refractions), and S_l of each
// level's hits is computed up to 16 hits at a time with
// LightMeshMethod::visibility_at_depth: one interpolation-set call shares
// segment packets among neighbouring hits (a mirror sends neighbouring pixels
// to neighbouring points) where the depth-first recursion of
// Tracer::shade_point made one call, and part-empty packets, per hit. The
// colors are then summed bottom up in shade_point's order, so the image is the
// recursion's, bit for bit (tests/test_lmm.cpp compares the two).
#pragma once
#include <glm/vec3.hpp>

#include "pipeline/lightmesh_method.h"
#include "pipeline/tracer.h"

namespace lmm {

// sp, dir, need ([point][light]) and S ([point][light], set where need is)
// describe n <= 16 primary hits; their radiances go to color.
void shade_block_lmm(const Tracer& tracer, const LightMeshMethod& lmm, int n,
                     const SurfacePoint* sp, const glm::vec3* dir, const uint8_t* need,
                     const float* S, glm::vec3* color, RayCounters& rc);

// The same for a tracer whose policy batches_secondaries() (the penumbra
// mesh): each level's hits get S from LightVisibility::visibility_batch.
void shade_block_batched(const Tracer& tracer, int n, const SurfacePoint* sp, const glm::vec3* dir,
                         const uint8_t* need, const float* S, glm::vec3* color, RayCounters& rc);

}  // namespace lmm
