// The host's Embree ray kernels, shared by the renderer (camera.depth, shade) and the
// `embree` visibility module: one BVH over every object (geomID = object
// index), robust intersection, and an occlusion filter on transparent objects
// that multiplies their kt into the ray's transmittance and lets the ray go
// on: one occlusion query gives S_l, however many glass surfaces it crosses.
// Transparent objects also get a small BVH of their own, for modules that
// ignore them (only kt is applied then). The kernel keeps pointers to the
// caller's arrays: they must outlive it.
#pragma once
#include <embree3/rtcore.h>

#include <cstdint>
#include <glm/vec3.hpp>
#include <memory>
#include <string>
#include <vector>

namespace lmm {

struct KernelObject {
  const glm::vec3* positions = nullptr;
  size_t vertex_count = 0;
  const glm::u32vec3* triangles = nullptr;
  size_t triangle_count = 0;
  float kt = 0.0f;  // > 0: transparent
};

// A point on a triangle rebuilt from a hit, for shading and ray offsets.
struct KernelHitPoint {
  glm::vec3 p;   // from barycentrics in double: on the plane up to one rounding
  glm::vec3 ng;  // unit geometric normal of the winding, (v1-v0) x (v2-v0)
  float scale;   // largest |coordinate| of the triangle and of p
};

struct ErrorSink;

// Every Embree query a thread makes while a log is installed (RayLog::Scope),
// kept so that a benchmark can replay exactly those queries in a tight loop
// and tell what the code around them costs.
struct RayLog {
  struct Packet {
    alignas(64) RTCRay16 rays;
    int valid[16];
    bool see_transparent;
    bool coherent;
  };
  std::vector<RTCRayHit> intersect1;
  struct HitPacket {
    alignas(64) RTCRayHit16 rays;
    int valid[16];
  };
  std::vector<HitPacket> intersect16;  // opaque_blockers16's first hits
  std::vector<RTCRay> occluded1;       // transmittance (accumulating) queries
  std::vector<Packet> occluded16;
  std::vector<std::vector<RTCRay>> occluded_streams;  // occludedN calls
  size_t rays() const;
  // Installs `log` for the calling thread for the scope's lifetime.
  struct Scope {
    explicit Scope(RayLog* log);
    ~Scope();
    RayLog* previous;
  };
};

class EmbreeKernel {
 public:
  // threads = 0: Embree's default (all cores). Throws std::runtime_error.
  EmbreeKernel(std::vector<KernelObject> objects, int threads);
  ~EmbreeKernel();
  EmbreeKernel(const EmbreeKernel&) = delete;
  EmbreeKernel& operator=(const EmbreeKernel&) = delete;

  RTCScene all() const { return all_; }
  // Closest hit of one ray (rh.hit.geomID is RTC_INVALID_GEOMETRY_ID on a miss).
  void intersect1(RTCRayHit& rh) const;
  // Replays a log's queries (results discarded); returns their count.
  size_t replay(const RayLog& log) const;
  bool has_transparency() const { return transparent_ != nullptr; }

  KernelHitPoint hit_point(unsigned object, unsigned prim, float u, float v) const;

  // Transmittance from `from` to `to`: 0 when an opaque surface lies between,
  // else the product of kt over the transparent surfaces crossed (one ray).
  float transmittance(glm::vec3 from, glm::vec3 to) const;
  // Only the transparent part: the product of kt along the segment, ignoring
  // opaque surfaces (for modules that cannot handle transparency).
  float transparent_transmittance(glm::vec3 from, glm::vec3 to) const;
  // Distance from `from` to the first opaque surface (kt == 0) on the
  // segment to `to`, surfaces closer than `tnear` to `from` not counted;
  // INFINITY where there is none (closest hits, stepping past transparent
  // ones: a few rays where glass lies between).
  float opaque_blocker(glm::vec3 from, glm::vec3 to, float tnear) const;
  // opaque_blocker for the lanes k with valid[k] != 0, from from[k] to
  // `to`, into t[k] (INFINITY elsewhere): the first hits in one 16-wide
  // packet (neighbouring points' rays to one light are coherent); a lane
  // whose first hit is transparent goes on alone. The same distances as
  // opaque_blocker's, lane by lane.
  void opaque_blockers16(const int* valid, const glm::vec3* from, glm::vec3 to, float tnear,
                         float* t) const;
  // 16 occlusion rays at once (tfar < 0 on return where blocked; ray ids are
  // set to the lane). With `see_transparent` every surface blocks; otherwise
  // transparent ones multiply their kt into T[lane] (if T is given; 0 where
  // an opaque surface blocks).
  void occluded16(const int* valid, RTCRay16& rays, bool see_transparent, bool coherent,
                  float* T = nullptr) const;

  // n independent occlusion rays in one call (Embree's stream API, in its
  // incoherent mode: it regroups the rays itself); every surface blocks,
  // tfar < 0 on return where blocked. Faster than 16-wide packets for
  // short rays that start on scattered surfaces (foliage).
  void occludedN(RTCRay* rays, size_t n) const;

  // Light-mesh nodes' transmittance (node_rays.cpp): out[i] for the segment
  // from (points[3i], points[3i+1], points[3i+2]) to `to`, as transmittance()
  // but in 16-wide coherent packets in the order given, surfaces within
  // `tnear` of the node not counted, 1 for a node at `to`. Returns the
  // packets traced. The `embree` module's query over either BVH.
  uint64_t node_transmittance(const float* points, uint32_t count, glm::vec3 to, float tnear,
                              float* out) const;
  // opaque_blocker for each of `count` points (3 floats each), 16 at a time
  // in packets (opaque_blockers16), into dist.
  void node_blockers(const float* points, uint32_t count, glm::vec3 to, float tnear,
                     float* dist) const;

  size_t object_count() const { return objects_.size(); }

 private:
  float occlusion_transmittance(RTCScene scene, glm::vec3 from, glm::vec3 to) const;

 public:
  float kt(unsigned object) const { return objects_[object].kt; }

 private:
  std::vector<KernelObject> objects_;
  std::unique_ptr<ErrorSink> errors_;
  RTCDevice device_ = nullptr;
  RTCScene all_ = nullptr, transparent_ = nullptr;
  std::vector<unsigned> transparent_ids_;  // geomID in transparent_ -> object
};

}  // namespace lmm
