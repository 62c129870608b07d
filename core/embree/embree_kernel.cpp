// Embree BVHs and ray kernels (see embree_kernel.h). Embree reports errors
// through one device callback; the first is kept and turned into an exception
// after each build step, since a C callback cannot throw.
#include "core/embree/embree_kernel.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <glm/geometric.hpp>
#include <mutex>
#include <stdexcept>

#include "core/ray_offset.h"

namespace lmm {

// Errors may be raised on Embree's build threads, hence a lock.
struct ErrorSink {
  std::mutex m;
  std::string first;
};

namespace {

// Our context: Embree hands it back to filter functions unchanged. Lanes are
// found by ray id (the lane index in packets, 0 for single rays).
//
// The transparent triangles a lane's ray crossed are recorded, not
// multiplied in as they come: Embree's packet traversal reports a triangle
// more than once and in an order that follows the packet's other rays
// (tests/test_modules.cpp, "does not depend on the nodes queried beside
// it": twelve panes gave kt^4 per pane in a full packet, kt^2 alone). The
// transmittance is the product over the distinct triangles, in (object,
// triangle) order: the same bits whatever the packet.
struct Crossed {
  uint32_t geom, prim;
  float kt;
  bool operator<(const Crossed& o) const { return geom != o.geom ? geom < o.geom : prim < o.prim; }
};
// The calling thread's record, per lane (a context serves one query on one
// thread and none is nested): cleared, not freed, so that after the first
// queries no call allocates; no bound on the crossings of one segment.
thread_local std::vector<Crossed> t_crossed[16];

struct KernelContext {
  RTCIntersectContext ctx;
  enum Mode { Accumulate, SeeAll } mode;
  std::vector<Crossed>* crossed = t_crossed;
  void reset() {
    for (int i = 0; i < 16; ++i) crossed[i].clear();
  }
  void record(unsigned lane, uint32_t geom, uint32_t prim, float kt) {
    std::vector<Crossed>& c = crossed[lane];
    for (const Crossed& x : c)
      if (x.geom == geom && x.prim == prim) return;  // reported again
    c.push_back({geom, prim, kt});
  }
  float transmittance(int lane) {
    std::vector<Crossed>& c = crossed[lane];
    if (c.empty()) return 1.0f;  // the usual case: no glass on the way
    std::sort(c.begin(), c.end());
    float T = 1.0f;
    for (const Crossed& x : c) T *= x.kt;
    return T;
  }
};

void on_embree_error(void* user, RTCError code, const char* msg) {
  auto* sink = static_cast<ErrorSink*>(user);
  std::lock_guard<std::mutex> lock(sink->m);
  if (sink->first.empty())
    sink->first = fmt::format("Embree error {}: {}", int(code), msg ? msg : "");
}

void check(ErrorSink& sink, const char* step) {
  std::lock_guard<std::mutex> lock(sink.m);
  if (!sink.first.empty()) throw std::runtime_error(fmt::format("{} failed: {}", step, sink.first));
}

// On transparent geometry: in Accumulate mode a hit is recorded for the lane
// (KernelContext::record) and rejected, so the traversal goes on to every
// other surface on the segment; an opaque hit still ends it.
void transparent_occlusion_filter(const RTCFilterFunctionNArguments* args) {
  auto* kc = reinterpret_cast<KernelContext*>(args->context);
  if (kc->mode == KernelContext::SeeAll) return;
  const float kt = *static_cast<const float*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    const unsigned lane = RTCRayN_id(args->ray, args->N, i) & 15u;
    kc->record(lane, RTCHitN_geomID(args->hit, args->N, i), RTCHitN_primID(args->hit, args->N, i),
               kt);
    args->valid[i] = 0;
  }
}

RTCGeometry make_geometry(RTCDevice dev, const KernelObject& o) {
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), o.vertex_count));
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), o.triangle_count));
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

}  // namespace

EmbreeKernel::EmbreeKernel(std::vector<KernelObject> objects, int threads)
    : objects_(std::move(objects)), errors_(std::make_unique<ErrorSink>()) {
  std::string cfg = threads > 0 ? fmt::format("threads={},verbose=0", threads) : "verbose=0";
  // LMM_EMBREE_MAX_ISA (sse2, sse4.2, avx, avx2, avx512): caps Embree's
  // kernels, so that an AVX-512 machine can time an AVX2 machine's
  // (docs/benchmarks.md, "Running it").
  if (const char* max_isa = std::getenv("LMM_EMBREE_MAX_ISA"); max_isa && *max_isa) {
    const std::string isa = max_isa;
    // Embree ignores a name it does not know: refuse it here instead.
    if (isa != "sse2" && isa != "sse4.2" && isa != "avx" && isa != "avx2" && isa != "avx512")
      throw std::runtime_error(fmt::format(
          "LMM_EMBREE_MAX_ISA={} is not an Embree ISA: use sse2, sse4.2, avx, avx2 or avx512, or "
          "unset it",
          isa));
    cfg += ",max_isa=" + isa;
  }
  device_ = rtcNewDevice(cfg.c_str());
  if (!device_)
    throw std::runtime_error(
        fmt::format("cannot create the Embree device (error {})", int(rtcGetDeviceError(nullptr))));
  rtcSetDeviceErrorFunction(device_, on_embree_error, errors_.get());

  all_ = rtcNewScene(device_);
  rtcSetSceneFlags(all_, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(all_, RTC_BUILD_QUALITY_MEDIUM);
  for (size_t i = 0; i < objects_.size(); ++i) {
    const KernelObject& o = objects_[i];
    const bool transparent = o.kt > 0.0f;
    RTCGeometry g = make_geometry(device_, o);
    if (transparent) {
      rtcSetGeometryOccludedFilterFunction(g, transparent_occlusion_filter);
      rtcSetGeometryUserData(g, const_cast<float*>(&objects_[i].kt));
    }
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
      rtcSetGeometryOccludedFilterFunction(gt, transparent_occlusion_filter);
      rtcSetGeometryUserData(gt, const_cast<float*>(&objects_[i].kt));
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
  const glm::vec3 n = glm::cross(b - a, c - a);
  const float n2 = glm::dot(n, n);
  // The float square overflows for edges over ~4e9 and underflows for tiny
  // ones; those triangles are normalized in double.
  h.ng = n2 > 1e-30f && n2 < 1e30f
             ? glm::normalize(n)
             : glm::vec3(glm::normalize(
                   glm::cross(glm::dvec3(b) - glm::dvec3(a), glm::dvec3(c) - glm::dvec3(a))));
  h.scale = std::max({max_abs(a), max_abs(b), max_abs(c), max_abs(h.p)});
  return h;
}

namespace {
thread_local RayLog* t_log = nullptr;
}  // namespace

RayLog::Scope::Scope(RayLog* log) : previous(t_log) {
  t_log = log;
}
RayLog::Scope::~Scope() {
  t_log = previous;
}
size_t RayLog::rays() const {
  size_t n = intersect1.size() + occluded1.size();
  for (const HitPacket& p : intersect16)
    for (int k = 0; k < 16; ++k) n += p.valid[k] != 0;
  for (const Packet& p : occluded16)
    for (int k = 0; k < 16; ++k) n += p.valid[k] != 0;
  for (const std::vector<RTCRay>& s : occluded_streams) n += s.size();
  return n;
}

void EmbreeKernel::intersect1(RTCRayHit& rh) const {
  if (t_log) t_log->intersect1.push_back(rh);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(all_, &ctx, &rh);
}

size_t EmbreeKernel::replay(const RayLog& log) const {
  for (RTCRayHit rh : log.intersect1) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    rtcIntersect1(all_, &ctx, &rh);
  }
  for (const RayLog::HitPacket& p : log.intersect16) {
    RayLog::HitPacket q = p;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect16(q.valid, all_, &ctx, &q.rays);
  }
  for (RTCRay r : log.occluded1) {
    KernelContext kc;
    rtcInitIntersectContext(&kc.ctx);
    kc.mode = KernelContext::Accumulate;
    kc.reset();
    rtcOccluded1(all_, &kc.ctx, &r);
  }
  for (const RayLog::Packet& p : log.occluded16) {
    RayLog::Packet q = p;
    KernelContext kc;
    rtcInitIntersectContext(&kc.ctx);
    if (p.coherent) kc.ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    kc.mode = p.see_transparent ? KernelContext::SeeAll : KernelContext::Accumulate;
    kc.reset();
    rtcOccluded16(q.valid, all_, &kc.ctx, &q.rays);
  }
  for (const std::vector<RTCRay>& s : log.occluded_streams) {
    std::vector<RTCRay> q = s;
    occludedN(q.data(), q.size());
  }
  return log.rays();
}

float EmbreeKernel::occlusion_transmittance(RTCScene scene, glm::vec3 from, glm::vec3 to) const {
  glm::vec3 d = to - from;
  float dist = glm::length(d);
  if (!(dist > 0.0f)) return 1.0f;
  KernelContext kc;
  rtcInitIntersectContext(&kc.ctx);
  kc.mode = KernelContext::Accumulate;
  kc.reset();
  RTCRay r = make_ray(from, d / dist, shadow_tfar(from, to, dist));
  if (t_log && scene == all_) t_log->occluded1.push_back(r);
  rtcOccluded1(scene, &kc.ctx, &r);
  return r.tfar < 0.0f ? 0.0f : kc.transmittance(0);
}

float EmbreeKernel::transparent_transmittance(glm::vec3 from, glm::vec3 to) const {
  return transparent_ ? occlusion_transmittance(transparent_, from, to) : 1.0f;
}

float EmbreeKernel::transmittance(glm::vec3 from, glm::vec3 to) const {
  return occlusion_transmittance(all_, from, to);
}

float EmbreeKernel::opaque_blocker(glm::vec3 from, glm::vec3 to, float tnear) const {
  glm::vec3 d = to - from;
  const float dist = glm::length(d);
  if (!(dist > 0.0f)) return INFINITY;
  d /= dist;
  const float tfar = shadow_tfar(from, to, dist);
  float t0 = std::max(0.0f, tnear);
  // A transparent surface is stepped over; the bound only guards against a
  // pathological stack of coplanar glass (then: no opaque blocker found).
  for (int step = 0; step < 256 && t0 < tfar; ++step) {
    RTCRayHit rh;
    rh.ray = make_ray(from, d, tfar);
    rh.ray.tnear = t0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    intersect1(rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return INFINITY;
    if (!(objects_[rh.hit.geomID].kt > 0.0f)) return rh.ray.tfar;
    t0 = std::nextafter(rh.ray.tfar, INFINITY);
  }
  return INFINITY;
}

void EmbreeKernel::opaque_blockers16(const int* valid, const glm::vec3* from, glm::vec3 to,
                                     float tnear, float* t) const {
  int first = -1;
  for (int k = 0; k < 16 && first < 0; ++k)
    if (valid[k]) first = k;
  std::fill(t, t + 16, INFINITY);
  if (first < 0) return;
  alignas(64) int mask[16];
  alignas(64) RTCRayHit16 rh;
  float tfar[16];
  const float t0 = std::max(0.0f, tnear);
  for (int k = 0; k < 16; ++k) {
    // Masked lanes copy an active one: Debian's Embree asserts on garbage.
    const glm::vec3 o = from[valid[k] ? k : first];
    glm::vec3 d = to - o;
    const float dist = glm::length(d);
    d = dist > 0.0f ? d / dist : glm::vec3(0, 0, 1);
    tfar[k] = dist > 0.0f ? shadow_tfar(o, to, dist) : 0.0f;
    // opaque_blocker's first step, its loop's test (t0 < tfar) included.
    mask[k] = valid[k] && dist > 0.0f && t0 < tfar[k] ? -1 : 0;
    rh.ray.org_x[k] = o.x, rh.ray.org_y[k] = o.y, rh.ray.org_z[k] = o.z;
    rh.ray.dir_x[k] = d.x, rh.ray.dir_y[k] = d.y, rh.ray.dir_z[k] = d.z;
    rh.ray.tnear[k] = mask[k] ? t0 : 0.0f, rh.ray.tfar[k] = mask[k] ? tfar[k] : 1.0f;
    rh.ray.time[k] = 0.0f, rh.ray.mask[k] = 0xFFFFFFFFu, rh.ray.id[k] = unsigned(k);
    rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = rh.hit.primID[k] = rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  if (t_log) {
    t_log->intersect16.emplace_back();
    RayLog::HitPacket& p = t_log->intersect16.back();
    p.rays = rh;
    std::copy(mask, mask + 16, p.valid);
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(mask, all_, &ctx, &rh);
  for (int k = 0; k < 16; ++k) {
    if (!mask[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
    const float hit = rh.ray.tfar[k];
    t[k] = !(objects_[rh.hit.geomID[k]].kt > 0.0f)
               ? hit
               : opaque_blocker(from[k], to, std::nextafter(hit, INFINITY));  // past the glass
  }
}

}  // namespace lmm

namespace lmm {

void EmbreeKernel::occluded16(const int* valid, RTCRay16& rays, bool see_transparent, bool coherent,
                              float* T) const {
  KernelContext kc;
  rtcInitIntersectContext(&kc.ctx);
  if (coherent) kc.ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  kc.mode = see_transparent ? KernelContext::SeeAll : KernelContext::Accumulate;
  kc.reset();
  for (int k = 0; k < 16; ++k) rays.id[k] = unsigned(k);
  if (t_log) {
    t_log->occluded16.emplace_back();
    RayLog::Packet& p = t_log->occluded16.back();
    p.rays = rays, p.see_transparent = see_transparent, p.coherent = coherent;
    std::copy(valid, valid + 16, p.valid);
  }
  rtcOccluded16(valid, all_, &kc.ctx, &rays);
  if (T)
    for (int k = 0; k < 16; ++k) T[k] = rays.tfar[k] < 0.0f ? 0.0f : kc.transmittance(k);
}

void EmbreeKernel::occludedN(RTCRay* rays, size_t n) const {
  if (t_log) t_log->occluded_streams.emplace_back(rays, rays + n);
  KernelContext kc;
  rtcInitIntersectContext(&kc.ctx);  // incoherent
  kc.mode = KernelContext::SeeAll;
  kc.reset();
  for (size_t off = 0; off < n;) {  // M is an unsigned int
    const unsigned m = unsigned(std::min<size_t>(n - off, 1u << 20));
    rtcOccluded1M(all_, &kc.ctx, rays + off, m, sizeof(RTCRay));
    off += m;
  }
}

}  // namespace lmm
