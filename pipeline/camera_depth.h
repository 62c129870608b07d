// Stage camera.depth: the closest hit of every pixel's primary ray, stored as
// (object, triangle, barycentrics, t), and its hit point and normals (rebuilt
// from the triangle in double: the exact point, whoever found the triangle).
// Served by Embree 16-wide ray packets over 4x4 pixel blocks, or (--camera-
// depth NAME, NAME "gl" meaning the module gl-shadowmap) by a module with
// LMM_CAP_CAMERA_DEPTH that names each pixel's triangle; the hit on it is
// then rebuilt here from the pixel's ray.
#pragma once
#include <atomic>
#include <string>
#include <vector>

#include "backends/embree/embree_kernel.h"
#include "core/huge_alloc.h"
#include "core/scene.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"

namespace lmm {

struct HitBuffer {
  int width = 0, height = 0;
  // Row-major, top to bottom; every pixel is written by the camera.depth stage.
  std::vector<RayHitRecord, UninitHugePageAllocator<RayHitRecord>> hits;
  // Per pixel, valid where its hit is: the hit point and normals, computed
  // once here for the stages after (each would otherwise rebuild them from
  // the mesh: three vertex fetches that miss the cache on large scenes).
  std::vector<HitSurface, UninitHugePageAllocator<HitSurface>> surfaces;
  const RayHitRecord& at(int x, int y) const { return hits[size_t(y) * width + x]; }
  // The surface point of pixel (x, y), which must have a hit.
  SurfacePoint surface_point(int x, int y) const {
    const size_t i = size_t(y) * width + x;
    return Tracer::surface_point(hits[i], surfaces[i]);
  }
};

HitBuffer camera_depth_embree(const Scene& scene, const EmbreeKernel& es, bool reverse_tiles,
                              const std::atomic<bool>* cancel, std::atomic<int>* tiles_done);

// The module name --camera-depth NAME selects: "gl" is gl-shadowmap's camera
// depth; any other name is a module name (or path) as for --visibility.
std::string camera_depth_module_name(const std::string& option);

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
                              ModuleDepthStats* stats);

}  // namespace lmm
