// Vector local terms (see local_terms.h). Built with -fno-math-errno (see
// CMakeLists.txt) so that sqrt can be a vector instruction.
#include "pipeline/local_terms.h"

#include <cmath>
#include <vector>

namespace lmm {

void local_terms_soa(const Tracer& tracer, const BlockPoints& pts, const uint16_t* need,
                     const float* S, glm::vec3* color) {
  const Scene& scene = tracer.scene();
  const ObjectShading* table = tracer.shading();
  const size_t nl = scene.lights.size();
  const int n = pts.n;
  alignas(64) float kr[16], kg[16], kb[16], cr[16], cg[16], cb[16];
  bool one_object = true;  // usually: a block on one object, one material
  for (int k = 1; k < n; ++k) one_object &= pts.object[k] == pts.object[0];
  if (one_object) {
    const ObjectShading& o = table[pts.object[0]];
    for (int k = 0; k < 16; ++k)
      kr[k] = o.kd.x, kg[k] = o.kd.y, kb[k] = o.kd.z, cr[k] = o.ambient.x, cg[k] = o.ambient.y,
      cb[k] = o.ambient.z;
  } else
    for (int k = 0; k < 16; ++k) {
      if (k < n) {
        const ObjectShading& o = table[pts.object[k]];
        kr[k] = o.kd.x, kg[k] = o.kd.y, kb[k] = o.kd.z;
        cr[k] = o.ambient.x, cg[k] = o.ambient.y, cb[k] = o.ambient.z;
      } else {
        kr[k] = kg[k] = kb[k] = cr[k] = cg[k] = cb[k] = 0.0f;
      }
    }
  for (size_t l = 0; l < nl; ++l) {
    if (!need[l]) continue;
    const PointLight& light = scene.lights[l];
    const float Lx = light.position.x, Ly = light.position.y, Lz = light.position.z;
    const float Ir = light.intensity.x, Ig = light.intensity.y, Ib = light.intensity.z;
    // S_l where the lane has the term (needed, S_l > 0), else 0: those
    // lanes are left as they are.
    alignas(64) float s[16];
    for (int k = 0; k < 16; ++k) {
      const float v = S[l * 16 + size_t(k)];
      s[k] = ((need[l] >> k) & 1u) && v > 0.0f ? v : 0.0f;
    }
    for (int k = 0; k < 16; ++k) {
      const bool on = s[k] > 0.0f;
      const float dx = Lx - pts.px[k], dy = Ly - pts.py[k], dz = Lz - pts.pz[k];
      const float inv = 1.0f / std::sqrt((dx * dx + dy * dy) + dz * dz);
      const float cosine =
          (pts.nx[k] * (dx * inv) + pts.ny[k] * (dy * inv)) + pts.nz[k] * (dz * inv);
      const float w = cosine * s[k];
      cr[k] = on ? cr[k] + (kr[k] * Ir) * w : cr[k];
      cg[k] = on ? cg[k] + (kg[k] * Ig) * w : cg[k];
      cb[k] = on ? cb[k] + (kb[k] * Ib) * w : cb[k];
    }
  }
  for (int k = 0; k < n; ++k) color[k] = glm::vec3(cr[k], cg[k], cb[k]);
}

void local_terms16(const Tracer& tracer, const SurfacePoint* sp, int n, const uint8_t* need,
                   const float* S, glm::vec3* color) {
  const size_t nl = tracer.scene().lights.size();
  BlockPoints pts;
  pts.n = n;
  for (int k = 0; k < 16; ++k) {
    const bool in = k < n;
    pts.px[k] = in ? sp[k].p.x : 0.0f, pts.py[k] = in ? sp[k].p.y : 0.0f;
    pts.pz[k] = in ? sp[k].p.z : 0.0f, pts.nx[k] = in ? sp[k].n.x : 0.0f;
    pts.ny[k] = in ? sp[k].n.y : 0.0f, pts.nz[k] = in ? sp[k].n.z : 0.0f;
    pts.object[k] = in ? sp[k].object : 0;
  }
  thread_local std::vector<uint16_t> lanes;
  thread_local std::vector<float> soa;
  lanes.assign(nl, 0);
  soa.assign(nl * 16, 0.0f);
  for (int k = 0; k < n; ++k)
    for (size_t l = 0; l < nl; ++l)
      if (need[size_t(k) * nl + l]) {
        lanes[l] |= uint16_t(1u << k);
        soa[l * 16 + size_t(k)] = S[size_t(k) * nl + l];
      }
  local_terms_soa(tracer, pts, lanes.data(), soa.data(), color);
}

void lights_needed_soa(const Tracer& tracer, const BlockPoints& pts, uint16_t lanes,
                       uint16_t* need) {
  const Scene& scene = tracer.scene();
  const size_t nl = scene.lights.size();
  for (size_t l = 0; l < nl; ++l) {
    const glm::vec3 P = scene.lights[l].position;
    alignas(64) int front[16];
    for (int k = 0; k < 16; ++k) {
      // glm::dot(n, P - p) > 0, as Tracer::lights_needed.
      const float dx = P.x - pts.px[k], dy = P.y - pts.py[k], dz = P.z - pts.pz[k];
      front[k] = (pts.nx[k] * dx + pts.ny[k] * dy) + pts.nz[k] * dz > 0.0f;
    }
    unsigned bits = 0;
    for (int k = 0; k < 16; ++k) bits |= unsigned(front[k]) << k;
    need[l] = uint16_t(bits & lanes);
  }
}

}  // namespace lmm
