// What a render will allocate, estimated before any of it is: the image, the
// hit buffer, and for method lmm the per-pixel interpolation-set masks, the
// candidate cube and the light meshes' brick indices. A render that would
// not fit this machine's memory is refused with the figures.
#pragma once
#include <string>

#include "core/lightmesh.h"
#include "core/scene.h"

namespace lmm {

// The largest r/h the interpolation sets are built for: its candidate cube
// has (2 r/h + 1)^3 nodes per shaded point (68,921 at 20), each a segment test.
inline constexpr double kMaxROverH = 20.0;

struct MemoryEstimate {
  double image = 0, hits = 0, sets = 0, grid = 0;
  double total() const { return image + hits + sets + grid; }
};

MemoryEstimate estimate_render_memory(const Scene& scene, const LightMeshGrid* grid, int threads);

// Throws InputError naming the scene, the estimate, its parts and the limit
// (core/input_file.h usable_memory_bytes) when the render would not fit.
void check_render_memory(const Scene& scene, const LightMeshGrid* grid, int threads);

}  // namespace lmm
