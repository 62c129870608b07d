// The camera view as a visibility buffer: per pixel, which triangle the
// pixel-centre ray sees first (an R32UI target holding gl_PrimitiveID + 1 of
// the one draw of every object, 0 = background), read back and mapped to
// (object, triangle). The host rebuilds the exact hit from the ray and that
// triangle, so no precision is lost to depth-buffer quantisation far away.
//
// The projection puts pixel (i, j) (j counted from the top) at exactly the
// centre CameraRays gives it: NDC x = 2 (i + 0.5) / W - 1 maps to the ray
// f + x t (W/H) r + y t u, with f, r, u, t computed as CameraRays does (in
// double) and the vertices uploaded relative to the eye. Rasterisation
// samples pixel centres, so a pixel's triangle is the one whose projection
// covers the centre: it can differ from Embree's only where the centre lies
// on (within float rounding of) a shared edge or a silhouette.
#pragma once
#include <epoxy/gl.h>

#include <cstdint>
#include <memory>

#include "backends/gl_shadowmap/gl_program.h"
#include "backends/gl_shadowmap/gl_scene.h"

namespace lmm::gl {

struct CameraStats {
  uint64_t frames = 0, pixels = 0;
  double gpu_ms = 0, readback_ms = 0, upload_ms = 0;
};

class VisibilityBuffer {
 public:
  VisibilityBuffer(const SceneGeometry& g, GlGeometry& geo);  // context current
  ~VisibilityBuffer();
  VisibilityBuffer(const VisibilityBuffer&) = delete;
  VisibilityBuffer& operator=(const VisibilityBuffer&) = delete;
  // Fills object_ids / triangle_ids (w*h each, rows top to bottom; UINT32_MAX
  // where nothing is hit). Throws std::runtime_error naming what failed.
  void render(const lmm_camera_desc& cam, uint32_t w, uint32_t h, uint32_t* object_ids,
              uint32_t* triangle_ids);
  const CameraStats& stats() const { return st_; }

 private:
  const SceneGeometry& g_;
  GlGeometry& geo_;
  GLuint prog_ = 0, tex_ = 0, depth_ = 0, fbo_ = 0;
  std::unique_ptr<GpuTimer> timer_;
  uint32_t w_ = 0, h_ = 0;
  CameraStats st_;
};

}  // namespace lmm::gl
