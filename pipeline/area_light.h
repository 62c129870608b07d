// Method `area`: every point light replaced by a spherical light of its
// scene `radius` (or --light-radius), sampled with Embree shadow rays. This is
// the usual "area light" of other renderers, and the reference that the soft
// shadows of `lmm` are judged against.
//
// Parameters
//   samples  N >= 1 points per light and shading point (--light-samples,
//            default 64). N = 1 samples the light's centre: the point light,
//            exactly rt's image.
//   radius   per light, >= 0 (scene key lights[].radius). 0: the light is a
//            point, and its term is exactly `rt`'s (one shadow ray).
//
// What it computes, per shading point p (primary and secondary hits alike)
// and light of centre c and radius R > 0: the mean over N points q_i of the
// disk of radius R through c facing p (the sphere's outline as p sees it) of
// formula (1)'s factor for a point light at q_i,
//     [n.(q_i - p) > 0] * cos(n, q_i - p) * T(p, q_i),
// T being the transmittance through kt surfaces, as `rt`'s shadow ray. The
// q_i are the first N points of the R2 sequence (a rank-1 lattice with the
// plastic number's generators: low discrepancy for any N, not only squares),
// shifted per point and light by a hash of the point's coordinates
// (Cranley-Patterson rotation: neighbouring pixels decorrelated, the same bits
// for any thread count) and mapped onto the disk by Shirley and Chiu's
// concentric map, which keeps their strata compact. The sample rays of a
// pixel block's points go 16 to an Embree packet, whichever point they
// belong to (for N = 4, four points share a packet).
//
// Limits: uniform in the disk's area, not in the sphere's solid angle: the
// two differ by O((R/d)^2) at distance d (under 1% for d > 10 R). A shading
// point inside a light's sphere sees the same disk.
#pragma once
#include <cstdint>
#include <glm/vec2.hpp>
#include <vector>

#include "core/scene.h"
#include "pipeline/tracer.h"

namespace lmm {

inline constexpr int kMaxLightSamples = 16384;

// The i-th of the N points in the unit disk for shift (s0, s1) in [0, 1)^2.
glm::vec2 area_disk_sample(int i, int n, float s0, float s1);

// The per-point shift of the sample set for light `light` at p (in [0, 1)^2).
glm::vec2 area_sample_shift(glm::vec3 p, int light);

class AreaLights final : public LightVisibility {
 public:
  // samples in [1, kMaxLightSamples]; each light's radius is scene's.
  AreaLights(const Scene& scene, int samples);

  // S[l] = the mean above (the cosine included: see includes_cosine()).
  void visibility(const Tracer& tracer, const SurfacePoint& sp, int depth, const uint8_t* need,
                  float* S, RayCounters& rc) const override;
  void visibility16(const Tracer& tracer, const SurfacePoint* sp, int n, const uint8_t* need,
                    float* S, RayCounters& rc) const override;
  bool includes_cosine() const override { return true; }
  float front_margin(int light) const override { return radius_[size_t(light)]; }

  int samples() const { return samples_; }

 private:
  // The mean for one point and one light of radius > 0.
  float sampled(const Tracer& tracer, const SurfacePoint& sp, int light, RayCounters& rc) const;

  int samples_;
  std::vector<float> radius_;
  std::vector<float> r2u_, r2v_;  // the R2 points before their shift, padded to 16
};

}  // namespace lmm
