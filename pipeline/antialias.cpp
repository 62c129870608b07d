// See antialias.h.
#include "pipeline/antialias.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "pipeline/shade_points.h"

namespace lmm {

namespace {

float channel_gap(const float* a, const float* b) {
  float g = 0.0f;
  for (int c = 0; c < 3; ++c)
    g = std::max(g, std::fabs(std::clamp(a[c], 0.0f, 1.0f) - std::clamp(b[c], 0.0f, 1.0f)));
  return g;
}

}  // namespace

std::vector<uint32_t> aa_pixels(const Image& img, double threshold) {
  const int W = img.width, H = img.height;
  std::vector<uint8_t> mark(size_t(W) * size_t(H), threshold <= 0.0 ? 1 : 0);
  if (threshold > 0.0) {
    const float t = float(threshold);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const size_t i = size_t(y) * W + x;
        const float* p = &img.rgb[i * 3];
        // Each pair of neighbours once: right and down; both get marked.
        if (x + 1 < W && channel_gap(p, p + 3) > t) mark[i] = mark[i + 1] = 1;
        if (y + 1 < H && channel_gap(p, p + size_t(W) * 3) > t) mark[i] = mark[i + W] = 1;
      }
  }
  std::vector<uint32_t> out;
  for (size_t i = 0; i < mark.size(); ++i)
    if (mark[i]) out.push_back(uint32_t(i));
  return out;
}

uint64_t supersample(const Tracer& shader, const LightMeshMethod* lmm, const CameraRays& cam,
                     const glm::vec3& background, int n, const std::vector<uint32_t>& pixels,
                     Image& img, RayCounters& rc, std::atomic<int>* done,
                     const std::atomic<bool>* cancel) {
  const int W = img.width;
  const size_t nl = shader.scene().lights.size();
  const int per_pixel = n * n;
  tbb::combinable<RayCounters> counters;
  // Pixels of a chunk are rows of neighbours: their sub-samples share
  // node-cube cache entries.
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, pixels.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
        RayCounters& c = counters.local();
        std::vector<uint8_t> need(16 * nl);
        SurfacePoint sp[16];
        glm::vec3 dir[16], color[16];
        int slot[16];
        for (size_t k = r.begin(); k != r.end(); ++k) {
          if (cancel && cancel->load(std::memory_order_relaxed)) return;
          const int x = int(pixels[k] % uint32_t(W)), y = int(pixels[k] / uint32_t(W));
          glm::vec3 sample[16];
          glm::vec3 sum(0.0f);
          // Up to 16 sub-samples at a time (n = 4: all of them in one call).
          for (int s0 = 0; s0 < per_pixel; s0 += 16) {
            const int count = std::min(16, per_pixel - s0);
            int hits = 0;
            for (int s = 0; s < count; ++s) {
              const int a = (s0 + s) % n, b = (s0 + s) / n;
              const glm::vec3 d = cam.direction_at(x + (a + 0.5) / n, y + (b + 0.5) / n);
              const RayHitRecord h = shader.closest_hit(cam.origin(), d);
              if (!h.hit()) {
                sample[s] = background;
                continue;
              }
              sp[hits] = shader.surface_point(h, d);
              dir[hits] = d;
              shader.lights_needed(sp[hits], &need[size_t(hits) * nl]);
              slot[hits++] = s;
            }
            shade_points(shader, lmm, hits, sp, dir, need.data(), color, c);
            for (int j = 0; j < hits; ++j) sample[slot[j]] = color[j];
            for (int s = 0; s < count; ++s) sum += sample[s];  // in sample order
          }
          img.set(x, y, sum / float(per_pixel));
          if (done) done->fetch_add(1, std::memory_order_relaxed);
        }
      });
  counters.combine_each([&](const RayCounters& x) { rc += x; });
  return uint64_t(pixels.size()) * uint64_t(per_pixel);
}

}  // namespace lmm
