// Embree BVHs and ray kernels (see embree_kernel.h). Embree reports errors
// through one device callback; the first is kept and turned into an exception
// after each build step, since a C callback cannot throw.
#include "backends/embree/embree_kernel.h"

#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "core/ray_offset.h"

namespace lmm {

// Errors may be raised on Embree's build threads, hence a lock.
struct ErrorSink {
  std::mutex m;
  std::string first;
};

namespace {

// Our context: Embree hands it back to filter functions unchanged.
struct KernelContext {
  RTCIntersectContext ctx;
  bool see_transparent;
};

void on_embree_error(void* user, RTCError code, const char* msg) {
  auto* sink = static_cast<ErrorSink*>(user);
  std::lock_guard<std::mutex> lock(sink->m);
  if (sink->first.empty()) sink->first = fmt::format("Embree error {}: {}", int(code), msg ? msg : "");
}

void check(ErrorSink& sink, const char* step) {
  std::lock_guard<std::mutex> lock(sink.m);
  if (!sink.first.empty()) throw std::runtime_error(fmt::format("{} failed: {}", step, sink.first));
}

// Plain occlusion queries ignore transparent surfaces: their kt is applied by
// walking the transparent-only scene afterwards.
void transparent_occlusion_filter(const RTCFilterFunctionNArguments* args) {
  const auto* kc = reinterpret_cast<const KernelContext*>(args->context);
  if (kc->see_transparent) return;
  for (unsigned i = 0; i < args->N; ++i) args->valid[i] = 0;
}

RTCGeometry make_geometry(RTCDevice dev, const KernelObject& o) {
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), o.vertex_count));
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), o.triangle_count));
  if (v && t) {
    std::memcpy(v, o.positions, o.vertex_count * sizeof(glm::vec3));
    std::memcpy(t, o.triangles, o.triangle_count * sizeof(glm::u32vec3));
  }
  return g;
}

RTCRay make_ray(glm::vec3 org, glm::vec3 dir, float tfar) {
  RTCRay r;
  r.org_x = org.x, r.org_y = org.y, r.org_z = org.z;
  r.dir_x = dir.x, r.dir_y = dir.y, r.dir_z = dir.z;
  r.tnear = 0.0f;
  r.tfar = tfar;
  r.time = 0.0f;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
  return r;
}

glm::vec3 side(glm::vec3 ng, glm::vec3 dir) { return glm::dot(ng, dir) >= 0.0f ? ng : -ng; }

}  // namespace

EmbreeKernel::EmbreeKernel(std::vector<KernelObject> objects, int threads)
    : objects_(std::move(objects)), errors_(std::make_unique<ErrorSink>()) {
  std::string cfg = threads > 0 ? fmt::format("threads={},verbose=0", threads) : "verbose=0";
  device_ = rtcNewDevice(cfg.c_str());
  if (!device_)
    throw std::runtime_error(fmt::format("cannot create the Embree device (error {})",
                                         int(rtcGetDeviceError(nullptr))));
  rtcSetDeviceErrorFunction(device_, on_embree_error, errors_.get());

  all_ = rtcNewScene(device_);
  rtcSetSceneFlags(all_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(all_, RTC_BUILD_QUALITY_MEDIUM);
  for (size_t i = 0; i < objects_.size(); ++i) {
    const KernelObject& o = objects_[i];
    const bool transparent = o.kt > 0.0f;
    RTCGeometry g = make_geometry(device_, o);
    if (transparent) rtcSetGeometryOccludedFilterFunction(g, transparent_occlusion_filter);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(all_, g, unsigned(i));
    rtcReleaseGeometry(g);
    check(*errors_, "adding a geometry to the Embree scene");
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
  check(*errors_, "building the Embree BVH");
  if (transparent_) rtcCommitScene(transparent_);
  check(*errors_, "building the Embree BVH of transparent objects");
}

EmbreeKernel::~EmbreeKernel() {
  if (transparent_) rtcReleaseScene(transparent_);
  if (all_) rtcReleaseScene(all_);
  if (device_) rtcReleaseDevice(device_);
}

KernelHitPoint EmbreeKernel::hit_point(unsigned object, unsigned prim, float u, float v) const {
  const KernelObject& o = objects_[object];
  const glm::u32vec3 t = o.triangles[prim];
  const glm::vec3 a = o.positions[t[0]], b = o.positions[t[1]], c = o.positions[t[2]];
  KernelHitPoint h;
  double du = u, dv = v, dw = 1.0 - du - dv;
  h.p = glm::vec3(dw * glm::dvec3(a) + du * glm::dvec3(b) + dv * glm::dvec3(c));
  h.ng = glm::normalize(glm::cross(b - a, c - a));
  h.scale = std::max({max_abs(a), max_abs(b), max_abs(c), max_abs(h.p)});
  return h;
}

float EmbreeKernel::transparent_transmittance(glm::vec3 from, glm::vec3 to, uint64_t& walk_rays) const {
  if (!transparent_) return 1.0f;
  glm::vec3 d = to - from;
  float dist = glm::length(d);
  if (!(dist > 0.0f)) return 1.0f;
  d /= dist;
  // One hit at a time; each crossing multiplies its kt, and the walk restarts
  // just past the hit with the same scale-aware offset as any secondary ray.
  float T = 1.0f;
  glm::vec3 o = from;
  for (int step = 0; step < 4096 && T > 0.0f; ++step) {
    RTCRayHit rh;
    rh.ray = make_ray(o, d, shadow_tfar(o, to, glm::length(to - o)));
    rh.hit.geomID = rh.hit.primID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ++walk_rays;
    rtcIntersect1(transparent_, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
    unsigned obj = transparent_ids_[rh.hit.geomID];
    T *= objects_[obj].kt;
    KernelHitPoint h = hit_point(obj, rh.hit.primID, rh.hit.u, rh.hit.v);
    o = offset_origin(h.p, side(h.ng, d), h.scale);
  }
  return T;
}

float EmbreeKernel::transmittance(glm::vec3 from, glm::vec3 to, uint64_t& occlusion_rays,
                                  uint64_t& walk_rays) const {
  glm::vec3 d = to - from;
  float dist = glm::length(d);
  if (!(dist > 0.0f)) return 1.0f;
  KernelContext kc;
  rtcInitIntersectContext(&kc.ctx);
  kc.see_transparent = false;
  RTCRay r = make_ray(from, d / dist, shadow_tfar(from, to, dist));
  ++occlusion_rays;
  rtcOccluded1(all_, &kc.ctx, &r);
  if (r.tfar < 0.0f) return 0.0f;
  return transparent_transmittance(from, to, walk_rays);
}

bool EmbreeKernel::segment_blocked(glm::vec3 from, glm::vec3 to) const {
  glm::vec3 d = to - from;
  float dist = glm::length(d);
  if (!(dist > 0.0f)) return false;
  KernelContext kc;
  rtcInitIntersectContext(&kc.ctx);
  kc.see_transparent = true;
  RTCRay r = make_ray(from, d / dist, dist);
  rtcOccluded1(all_, &kc.ctx, &r);
  return r.tfar < 0.0f;
}

}  // namespace lmm

namespace lmm {

void EmbreeKernel::occluded16(const int* valid, RTCRay16& rays, bool see_transparent,
                              bool coherent) const {
  KernelContext kc;
  rtcInitIntersectContext(&kc.ctx);
  if (coherent) kc.ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  kc.see_transparent = see_transparent;
  rtcOccluded16(valid, all_, &kc.ctx, &rays);
}

}  // namespace lmm
