// Stage camera.depth: the closest hit of every pixel's primary ray, stored as
// (object, triangle, barycentrics, t), and its hit point and normals (rebuilt
// from the triangle in double: the exact point, whoever found the triangle).
// Served by Embree 16-wide ray packets over 4x4 pixel blocks, or (--camera-
// depth NAME: a module's name, the alias it declares, or a path) by a module
// with LMM_CAP_CAMERA_DEPTH that names each pixel's triangle; the hit on it
// is then rebuilt here from the pixel's ray.
#pragma once
#include <atomic>
#include <string>
#include <vector>

#include "core/embree/embree_kernel.h"
#include "core/huge_alloc.h"
#include "core/scene.h"
#include "pipeline/camera_rays.h"
#include "pipeline/tiles.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"

namespace lmm {

struct HitBuffer {
  int width = 0, height = 0;
  // Per pixel, in tile-major order (index()): every pixel is written by the
  // camera.depth stage; slots past the image's edge in its border tiles are
  // never written nor read. The hit records proper (t, triangle,
  // barycentrics) are kept only when asked for (tests and tools compare
  // them): the render reads the surfaces alone, and not writing 20 bytes a
  // pixel it never reads spares the stage their page faults.
  std::vector<RayHitRecord, UninitHugePageAllocator<RayHitRecord>> hits;
  // Per pixel, the hit's object (UINT32_MAX: none) and, where there is one,
  // its point and normals, computed once here for the stages after (each
  // would otherwise rebuild them from the mesh: three vertex fetches that
  // miss the cache on large scenes). Those stages read this buffer alone.
  std::vector<HitSurface, UninitHugePageAllocator<HitSurface>> surfaces;

  // Buffers for a width x height image (the records only with `records`).
  void allocate(int w, int h, bool records);
  // The slots of the buffers: kTileSize^2 per tile, tiles row by row.
  size_t slots() const { return surfaces.size(); }
  // The slot of pixel (x, y). The stages after camera.depth visit the image
  // tile by tile and each tile 4x4 block by block (tiles.h), so a tile's
  // pixels are stored together, block after block, each block's row by
  // row: the stages read every buffer as one forward stream (row-major
  // buffers gave them sixteen short ones per tile, which the prefetchers
  // did not follow: the loads stalled).
  size_t index(int x, int y) const {
    const int tiles_x = (width + kTileSize - 1) / kTileSize;
    const size_t tile = size_t(y / kTileSize) * size_t(tiles_x) + size_t(x / kTileSize);
    const int lx = x % kTileSize, ly = y % kTileSize;
    const int block = (ly >> 2) * (kTileSize / 4) + (lx >> 2);
    return tile * (kTileSize * kTileSize) + size_t(block * 16 + (ly & 3) * 4 + (lx & 3));
  }
  // Pixel (x, y)'s record (kept only when camera.depth was asked to).
  const RayHitRecord& at(int x, int y) const { return hits[index(x, y)]; }
  const HitSurface& surface(int x, int y) const { return surfaces[index(x, y)]; }
  // The surface point of pixel (x, y), which must have a hit.
  SurfacePoint surface_point(int x, int y) const {
    return Tracer::surface_point(surfaces[index(x, y)]);
  }
};

// `records`: keep the hit records too (HitBuffer::hits).
HitBuffer camera_depth_embree(const Scene& scene, const EmbreeKernel& es, bool reverse_tiles,
                              const std::atomic<bool>* cancel, std::atomic<int>* tiles_done,
                              bool records = true);

// camera.depth of one tile into buf (allocated; records kept where buf has
// them): what camera_depth_embree does for each tile (distributed renders
// run it on the tiles dealt to their process, pipeline/peers.h).
void camera_depth_embree_tile(const Tracer& tracer, const CameraRays& cam, const Tile& t,
                              HitBuffer& buf);

struct ModuleDepthStats {
  uint64_t hits = 0;      // pixels whose ray meets the module's triangle
  uint64_t fallback = 0;  // pixels the module named a triangle the ray misses: traced by Embree
  double module_s = 0, rebuild_s = 0;
};

// camera.depth by `module`: its (object, triangle) per pixel, then for each
// such pixel the intersection of the pixel's ray (CameraRays) with that
// triangle in double (t, u, v as Embree defines them: hit = (1-u-v) v0 + u v1
// + v v2); a ray that misses the triangle by more than rounding is traced by
// `es` instead. Background pixels stay background.
HitBuffer camera_depth_module(const Scene& scene, VisibilityModule& module, const EmbreeKernel& es,
                              ModuleDepthStats* stats, bool records = true);

}  // namespace lmm
