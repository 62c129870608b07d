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
                     const glm::vec3& background, int n, double threshold,
                     const std::vector<uint32_t>& pixels, Image& img, RayCounters& rc,
                     std::atomic<int>* done, const std::atomic<bool>* cancel, uint64_t* refined) {
  const int W = img.width;
  const size_t nl = shader.scene().lights.size();
  const int per_pixel = n * n;
  // The sub-samples in tracing order: the four corner cells first, then the
  // rest row by row (n = 2: the corners are all of them).
  std::vector<int> order{0, n - 1, n * (n - 1), n * n - 1};
  for (int s = 0; s < per_pixel; ++s)
    if (std::find(order.begin(), order.end(), s) == order.end()) order.push_back(s);
  const bool two_steps = per_pixel > 4 && threshold > 0.0;
  std::atomic<uint64_t> traced{0}, full{0};
  tbb::combinable<RayCounters> counters;
  // Pixels of a chunk are rows of neighbours: their sub-samples share
  // node-cube cache entries.
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, pixels.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
        RayCounters& c = counters.local();
        std::vector<uint8_t> need(16 * nl);
        std::vector<glm::vec3> sample(static_cast<size_t>(per_pixel));
        SurfacePoint sp[16];
        glm::vec3 dir[16], color[16];
        int slot[16];
        uint64_t my_traced = 0, my_full = 0;
        // Traces sub-samples order[i0 .. i1) of pixel (x, y) into `sample`,
        // up to 16 at a time (one packet of primary rays each).
        auto trace = [&](int x, int y, int i0, int i1) {
          for (int s0 = i0; s0 < i1; s0 += 16) {
            const int count = std::min(16, i1 - s0);
            // One packet of primary rays; unused lanes repeat lane 0's ray.
            glm::vec3 dirs[16];
            int valid[16];
            RayHitRecord h[16];
            for (int s = 0; s < 16; ++s) {
              const int o = order[size_t(s0 + (s < count ? s : 0))];
              dirs[s] = cam.direction_at(x + (o % n + 0.5) / n, y + (o / n + 0.5) / n);
              valid[s] = s < count ? -1 : 0;
            }
            shader.closest_hits16(cam.origin(), dirs, valid, h);
            int hits = 0;
            for (int s = 0; s < count; ++s) {
              const glm::vec3 d = dirs[s];
              if (!h[s].hit()) {
                sample[size_t(order[size_t(s0 + s)])] = background;
                continue;
              }
              sp[hits] = shader.surface_point(h[s], d);
              dir[hits] = d;
              shader.lights_needed(sp[hits], &need[size_t(hits) * nl]);
              slot[hits++] = order[size_t(s0 + s)];
            }
            shade_points(shader, lmm, hits, sp, dir, need.data(), color, c);
            for (int j = 0; j < hits; ++j) sample[size_t(slot[j])] = color[j];
          }
          my_traced += uint64_t(i1 - i0);
        };
        for (size_t k = r.begin(); k != r.end(); ++k) {
          if (cancel && cancel->load(std::memory_order_relaxed)) return;
          const int x = int(pixels[k] % uint32_t(W)), y = int(pixels[k] / uint32_t(W));
          glm::vec3 sum(0.0f);
          if (two_steps) {
            // Step 1: the corners. A pixel flagged only because its
            // neighbour differs is often uniform inside: when its corners and
            // its one-sample (centre) value agree to T, the five's mean is its
            // value.
            trace(x, y, 0, 4);
            float gap = 0.0f;
            for (int i = 0; i < 4; ++i)
              for (int j = i + 1; j < 4; ++j)
                gap = std::max(gap, channel_gap(&sample[size_t(order[size_t(i)])].x,
                                                &sample[size_t(order[size_t(j)])].x));
            const glm::vec3 centre = img.at(x, y);
            for (int i = 0; i < 4; ++i)
              gap = std::max(gap, channel_gap(&sample[size_t(order[size_t(i)])].x, &centre.x));
            if (gap <= float(threshold)) {
              sum = centre;
              for (int i = 0; i < 4; ++i) sum += sample[size_t(order[size_t(i)])];
              img.set(x, y, sum / 5.0f);
              if (done) done->fetch_add(1, std::memory_order_relaxed);
              continue;
            }
            trace(x, y, 4, per_pixel);
          } else {
            trace(x, y, 0, per_pixel);
          }
          ++my_full;
          for (int s = 0; s < per_pixel; ++s) sum += sample[size_t(s)];  // in sample order
          img.set(x, y, sum / float(per_pixel));
          if (done) done->fetch_add(1, std::memory_order_relaxed);
        }
        traced += my_traced, full += my_full;
      });
  counters.combine_each([&](const RayCounters& x) { rc += x; });
  if (refined) *refined = full.load();
  return traced.load();
}

}  // namespace lmm
