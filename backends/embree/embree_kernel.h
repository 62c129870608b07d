// Embree ray kernels shared by the host renderer (camera.depth, shade) and the
// `embree` visibility module: one BVH over every object (geomID = object
// index), robust intersection, and an occlusion filter on transparent objects
// so that an occlusion query sees opaque geometry only unless it asks for
// all. Transparent objects also get a small scene of their own, walked hit by
// hit to multiply their kt. The kernel keeps pointers to the caller's arrays:
// they must outlive it.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/vec3.hpp>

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

class EmbreeKernel {
 public:
  // threads = 0: Embree's default (all cores). Throws std::runtime_error.
  EmbreeKernel(std::vector<KernelObject> objects, int threads);
  ~EmbreeKernel();
  EmbreeKernel(const EmbreeKernel&) = delete;
  EmbreeKernel& operator=(const EmbreeKernel&) = delete;

  RTCScene all() const { return all_; }
  bool has_transparency() const { return transparent_ != nullptr; }

  KernelHitPoint hit_point(unsigned object, unsigned prim, float u, float v) const;

  // Transmittance from `from` to `to`: 0 when an opaque surface lies between,
  // else the product of kt over the transparent surfaces crossed. Counts its
  // occlusion and transparent-walk rays into the two counters.
  float transmittance(glm::vec3 from, glm::vec3 to, uint64_t& occlusion_rays,
                      uint64_t& walk_rays) const;
  // Only the transparent part: the product of kt along the segment, ignoring
  // opaque surfaces (for modules that cannot handle transparency).
  float transparent_transmittance(glm::vec3 from, glm::vec3 to, uint64_t& walk_rays) const;
  // True when any surface, opaque or transparent, cuts the segment from
  // `from` to `to` (the light-mesh segment test V(P, x)).
  bool segment_blocked(glm::vec3 from, glm::vec3 to) const;
  // 16 occlusion rays at once (tfar < 0 on return where blocked); transparent
  // surfaces block only when `see_transparent`.
  void occluded16(const int* valid, RTCRay16& rays, bool see_transparent, bool coherent) const;

  size_t object_count() const { return objects_.size(); }
  float kt(unsigned object) const { return objects_[object].kt; }

 private:
  std::vector<KernelObject> objects_;
  std::unique_ptr<ErrorSink> errors_;
  RTCDevice device_ = nullptr;
  RTCScene all_ = nullptr, transparent_ = nullptr;
  std::vector<unsigned> transparent_ids_;  // geomID in transparent_ -> object
};

}  // namespace lmm
