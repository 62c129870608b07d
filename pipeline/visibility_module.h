// A created visibility module with the scene set: the host's handle on one
// module context (see backends/lmm_module.h). Hides the C calling convention:
// failures become exceptions naming the stage and the module.
#pragma once
#include <glm/vec3.hpp>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "core/lightmesh.h"
#include "core/scene.h"
#include "pipeline/module_registry.h"

namespace lmm {

class VisibilityModule {
 public:
  VisibilityModule(ModuleInfo info, const std::string& options);
  ~VisibilityModule();
  VisibilityModule(const VisibilityModule&) = delete;
  VisibilityModule& operator=(const VisibilityModule&) = delete;

  // Hands the scene's triangles, kt and light positions to the module.
  // `grid`: the light mesh every query point is a node of (ABI 1.1); null
  // when the points are arbitrary (tests). `host_rays`: the host's rays over
  // the same objects (ABI 1.5, pipeline/host_rays.h), alive as long as this
  // context, or null.
  void set_scene(const Scene& scene, float tolerance, const LightMeshGrid* grid = nullptr,
                 const lmm_host_rays* host_rays = nullptr);
  // Visibility of light `light` from n points into out[n]. Serialised when
  // the module does not declare LMM_CAP_THREAD_SAFE_QUERY. `nodes`: the
  // points' indices on the set_scene grid, passed on to a module with
  // LMM_CAP_NODE_INDICES (ABI 1.4); null when the points are not nodes.
  void query(uint32_t light, const glm::vec3* points, size_t n, float* out,
             const glm::ivec3* nodes = nullptr);

  const ModuleInfo& info() const { return info_; }
  bool handles_transparency() const { return info_.capabilities & LMM_CAP_TRANSPARENT_OCCLUDERS; }
  bool thread_safe() const { return info_.capabilities & LMM_CAP_THREAD_SAFE_QUERY; }
  // The camera.depth call of ABI 1.2 (LMM_CAP_CAMERA_DEPTH; the registry
  // clears the flag when the table lacks the call): each pixel's object and
  // triangle, rows top to bottom, UINT32_MAX where nothing is hit.
  bool has_camera_depth() const { return info_.capabilities & LMM_CAP_CAMERA_DEPTH; }
  void camera_depth(const Camera& cam, uint32_t* object_ids, uint32_t* triangle_ids);
  // The query_blockers call of ABI 1.3 (LMM_CAP_BLOCKER_DISTANCE; cleared by
  // the registry when the table lacks it): query's values in out[n] and the
  // distance to the first opaque blocker in dist[n] (INFINITY: none).
  bool has_blocker_distance() const { return info_.capabilities & LMM_CAP_BLOCKER_DISTANCE; }
  void query_blockers(uint32_t light, const glm::vec3* points, size_t n, float* out, float* dist);
  nlohmann::json stats();

 private:
  [[noreturn]] void fail(const char* call);
  ModuleInfo info_;
  void* ctx_ = nullptr;
  std::mutex serial_;
};

}  // namespace lmm
