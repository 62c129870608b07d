// Host side of a visibility module context (see visibility_module.h).
#include "pipeline/visibility_module.h"

#include <fmt/format.h>

#include <stdexcept>

namespace lmm {

VisibilityModule::VisibilityModule(ModuleInfo info, const std::string& options)
    : info_(std::move(info)) {
  ctx_ = info_.table->create(options.c_str());
  if (!ctx_)
    throw std::runtime_error(fmt::format("lightmesh.fill: module {} ({}): create failed: {}",
                                         info_.name, info_.file.string(),
                                         info_.table->last_error(nullptr)));
}

VisibilityModule::~VisibilityModule() {
  if (ctx_) info_.table->destroy(ctx_);
}

void VisibilityModule::fail(const char* call) {
  throw std::runtime_error(fmt::format("lightmesh.fill: module {}: {} failed: {}", info_.name, call,
                                       info_.table->last_error(ctx_)));
}

void VisibilityModule::set_scene(const Scene& scene, float tolerance, const LightMeshGrid* grid,
                                 const lmm_host_rays* host_rays) {
  std::vector<lmm_object_desc> objs;
  for (const Object& o : scene.objects)
    objs.push_back({&o.positions[0].x, uint32_t(o.positions.size()), &o.triangles[0].x,
                    uint32_t(o.triangles.size()), scene.materials[o.material].kt});
  std::vector<float> lights;
  for (const PointLight& l : scene.lights)
    lights.insert(lights.end(), {l.position.x, l.position.y, l.position.z});
  lmm_scene_desc d{};
  d.struct_size = sizeof(lmm_scene_desc);
  d.object_count = uint32_t(objs.size());
  d.objects = objs.data();
  d.light_count = uint32_t(scene.lights.size());
  d.light_positions = lights.data();
  d.tolerance = tolerance;
  if (grid) {
    for (int a = 0; a < 3; ++a) {
      d.grid_origin[a] = grid->origin[a];
      d.grid_dims[a] = uint32_t(grid->dims[a]);
    }
    d.grid_step = grid->h;
  }
  d.host_rays = host_rays;
  if (info_.table->set_scene(ctx_, &d) != 0) fail("set_scene");
}

void VisibilityModule::query_blockers(uint32_t light, const glm::vec3* points, size_t n, float* out,
                                      float* dist) {
  if (!has_blocker_distance())
    throw std::logic_error("query_blockers on a module without LMM_CAP_BLOCKER_DISTANCE");
  std::unique_lock<std::mutex> lock(serial_, std::defer_lock);
  if (!thread_safe()) lock.lock();
  for (size_t done = 0; done < n;) {
    uint32_t chunk = uint32_t(std::min<size_t>(n - done, 1u << 30));
    if (info_.table->query_blockers(ctx_, light, &points[done].x, chunk, out + done, dist + done) !=
        0)
      fail("query_blockers");
    done += chunk;
  }
}

void VisibilityModule::query(uint32_t light, const glm::vec3* points, size_t n, float* out,
                             const glm::ivec3* nodes) {
  static_assert(sizeof(glm::ivec3) == 3 * sizeof(int32_t), "nodes are passed as int32 triples");
  if (!(info_.capabilities & LMM_CAP_NODE_INDICES)) nodes = nullptr;
  std::unique_lock<std::mutex> lock(serial_, std::defer_lock);
  if (!thread_safe()) lock.lock();
  for (size_t done = 0; done < n;) {
    uint32_t chunk = uint32_t(std::min<size_t>(n - done, 1u << 30));
    const int rc = nodes ? info_.table->query_nodes(ctx_, light, &points[done].x, &nodes[done].x,
                                                    chunk, out + done)
                         : info_.table->query(ctx_, light, &points[done].x, chunk, out + done);
    if (rc != 0) fail(nodes ? "query_nodes" : "query");
    done += chunk;
  }
}

void VisibilityModule::camera_depth(const Camera& cam, uint32_t* object_ids,
                                    uint32_t* triangle_ids) {
  if (!has_camera_depth())
    throw std::runtime_error(
        fmt::format("camera.depth: module {} has no camera-depth call", info_.name));
  lmm_camera_desc c{};
  c.struct_size = sizeof(lmm_camera_desc);
  for (int a = 0; a < 3; ++a)
    c.eye[a] = cam.eye[a], c.look_at[a] = cam.look_at[a], c.up[a] = cam.up[a];
  c.fov_y_deg = cam.fov_y_deg;
  std::lock_guard<std::mutex> lock(serial_);
  if (info_.table->camera_depth(ctx_, &c, uint32_t(cam.width), uint32_t(cam.height), object_ids,
                                triangle_ids) != 0)
    throw std::runtime_error(fmt::format("camera.depth: module {}: camera_depth failed: {}",
                                         info_.name, info_.table->last_error(ctx_)));
}

nlohmann::json VisibilityModule::stats() {
  std::lock_guard<std::mutex> lock(serial_);
  const char* s = info_.table->stats_json(ctx_);
  try {
    return nlohmann::json::parse(s ? s : "{}");
  } catch (const std::exception&) {
    return nlohmann::json{{"unparsed", s ? s : ""}};
  }
}

}  // namespace lmm
