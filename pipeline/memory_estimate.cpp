// Up-front memory estimate of a render (see memory_estimate.h).
#include "pipeline/memory_estimate.h"

#include <fmt/format.h>

#include <cmath>

#include "core/error.h"
#include "core/input_file.h"
#include "pipeline/tiles.h"
#include "pipeline/tracer.h"

namespace lmm {

MemoryEstimate estimate_render_memory(const Scene& scene, const LightMeshGrid* grid, int threads) {
  MemoryEstimate e;
  const double W = scene.camera.width, H = scene.camera.height;
  // The hit buffer and the masks have a slot per pixel of whole tiles.
  const double slots =
      double(tile_count(scene.camera.width, scene.camera.height)) * (kTileSize * kTileSize);
  e.image = W * H * 3 * sizeof(float);
  e.hits = slots * sizeof(HitSurface);
  if (grid) {
    const double K = std::floor(2.0 * scene.render.lightmesh.r_over_h) + 1.0;
    const double words = std::ceil(K * K * K / 64.0);
    // Masks and their valid flags per slot; the cube's offsets; per thread a
    // block's 16 sets.
    e.sets = slots * (words * 8.0 + 1.0) + K * K * K * 12.0 + threads * 16.0 * words * 8.0;
    const double bricks = std::ceil(grid->dims.x / 4.0) * std::ceil(grid->dims.y / 2.0) *
                          std::ceil(grid->dims.z / 4.0);
    e.grid = bricks * 8.0 * double(scene.lights.size());
  }
  return e;
}

void check_render_memory(const Scene& scene, const LightMeshGrid* grid, int threads) {
  const MemoryEstimate e = estimate_render_memory(scene, grid, threads);
  const double limit = double(usable_memory_bytes());
  if (e.total() <= limit) return;
  std::string parts =
      fmt::format("image {:.3g} GB, hit buffer {:.3g} GB", e.image / 1e9, e.hits / 1e9);
  if (grid)
    parts += fmt::format(", interpolation sets {:.3g} GB at r/h = {:g}, light-mesh index {:.3g} GB",
                         e.sets / 1e9, scene.render.lightmesh.r_over_h, e.grid / 1e9);
  throw InputError(fmt::format(
      "{}: a {}x{} render would need about {:.3g} GB ({}), more than the {:.3g} GB this machine "
      "has; use a smaller --size{}",
      scene.file.string(), scene.camera.width, scene.camera.height, e.total() / 1e9, parts,
      limit / 1e9,
      e.sets > 0.25 * e.total()   ? " or --r-over-h"
      : e.grid > 0.25 * e.total() ? " or a larger --h"
                                  : ""));
}

}  // namespace lmm
