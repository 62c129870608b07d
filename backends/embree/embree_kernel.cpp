// Builds the Embree BVHs (see embree_scene.h). Embree reports errors through
// one device callback; the first is kept and turned into an exception after
// each build step, since a C callback cannot throw.
#include "pipeline/embree_scene.h"

#include <cstring>
#include <mutex>
#include <stdexcept>

#include <fmt/format.h>

namespace lmm {

// Errors may be raised on Embree's build threads, hence a lock, not thread_local.
struct ErrorSink {
  std::mutex m;
  std::string first;
};

namespace {

void on_embree_error(void* user, RTCError code, const char* msg) {
  auto* sink = static_cast<ErrorSink*>(user);
  std::lock_guard<std::mutex> lock(sink->m);
  if (sink->first.empty()) sink->first = fmt::format("Embree error {}: {}", int(code), msg ? msg : "");
}

void check(ErrorSink& sink, const char* step) {
  std::lock_guard<std::mutex> lock(sink.m);
  if (!sink.first.empty())
    throw std::runtime_error(fmt::format("bvh.build: {} failed: {}", step, sink.first));
}

// Occlusion rays ignore transparent surfaces; their kt is applied by walking
// the transparent-only scene afterwards.
void reject_hit(const RTCFilterFunctionNArguments* args) {
  for (unsigned i = 0; i < args->N; ++i) args->valid[i] = 0;
}

RTCGeometry make_geometry(RTCDevice dev, const Object& o) {
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), o.positions.size()));
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), o.triangles.size()));
  if (!v || !t) return g;
  std::memcpy(v, o.positions.data(), o.positions.size() * sizeof(glm::vec3));
  std::memcpy(t, o.triangles.data(), o.triangles.size() * sizeof(glm::u32vec3));
  return g;
}

}  // namespace

EmbreeScene::EmbreeScene(const Scene& scene, int threads) {
  std::string cfg = threads > 0 ? fmt::format("threads={},verbose=0", threads) : "verbose=0";
  device_ = rtcNewDevice(cfg.c_str());
  if (!device_) throw std::runtime_error(fmt::format("bvh.build: cannot create the Embree device (error {})",
                                                     int(rtcGetDeviceError(nullptr))));
  errors_ = std::make_unique<ErrorSink>();
  rtcSetDeviceErrorFunction(device_, on_embree_error, errors_.get());

  all_ = rtcNewScene(device_);
  rtcSetSceneFlags(all_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(all_, RTC_BUILD_QUALITY_MEDIUM);
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    bool transparent = scene.materials[o.material].kt > 0.0f;
    RTCGeometry g = make_geometry(device_, o);
    if (transparent) rtcSetGeometryOccludedFilterFunction(g, reject_hit);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(all_, g, unsigned(i));
    rtcReleaseGeometry(g);
    check(*errors_, "adding a geometry");
    if (transparent) {
      if (!transparent_) {
        transparent_ = rtcNewScene(device_);
        rtcSetSceneFlags(transparent_, RTC_SCENE_FLAG_ROBUST);
      }
      RTCGeometry gt = make_geometry(device_, o);
      rtcCommitGeometry(gt);
      transparent_ids_.push_back(unsigned(i));
      rtcAttachGeometryByID(transparent_, gt, unsigned(transparent_ids_.size() - 1));
      rtcReleaseGeometry(gt);
    }
  }
  rtcCommitScene(all_);
  check(*errors_, "committing the scene");
  if (transparent_) rtcCommitScene(transparent_);
  check(*errors_, "committing the transparent scene");
}

EmbreeScene::~EmbreeScene() {
  if (transparent_) rtcReleaseScene(transparent_);
  if (all_) rtcReleaseScene(all_);
  if (device_) rtcReleaseDevice(device_);
}

}  // namespace lmm
