// See antialias.h.
#include "pipeline/antialias.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "pipeline/shade_points.h"
#include "pipeline/tiles.h"

namespace lmm {

namespace {

float channel_gap(const float* a, const float* b) {
  float g = 0.0f;
  for (int c = 0; c < 3; ++c)
    g = std::max(g, std::fabs(std::clamp(a[c], 0.0f, 1.0f) - std::clamp(b[c], 0.0f, 1.0f)));
  return g;
}

constexpr size_t kChunk = 16;

// Sorts `list` (ascending pixel indices) tile by tile, keeping each tile's
// pixels in order, and cuts it into chunks of up to kChunk pixels that never
// span two tiles: [begin, end) into `list`. A chunk's points share packets,
// and --penumbra light's blocker searches and segment rays, so its make-up
// is part of the image; tiles are what the processes of an MPI render own,
// so each of them forms exactly the chunks one process does.
std::vector<std::pair<size_t, size_t>> aa_chunks(std::vector<uint32_t>& list, int W) {
  const int tx = (W + kTileSize - 1) / kTileSize;
  auto tile_of = [&](uint32_t p) {
    return (int(p / uint32_t(W)) / kTileSize) * tx + int(p % uint32_t(W)) / kTileSize;
  };
  std::stable_sort(list.begin(), list.end(),
                   [&](uint32_t a, uint32_t b) { return tile_of(a) < tile_of(b); });
  std::vector<std::pair<size_t, size_t>> out;
  size_t begin = 0;
  for (size_t i = 1; i <= list.size(); ++i)
    if (i == list.size() || i - begin == kChunk || tile_of(list[i]) != tile_of(list[i - 1])) {
      out.emplace_back(begin, i);
      begin = i;
    }
  return out;
}

}  // namespace

bool aa_refines(const glm::vec3 corners[4], const glm::vec3& centre, double threshold) {
  float gap = 0.0f;
  for (int a = 0; a < 4; ++a) {
    for (int b = a + 1; b < 4; ++b) gap = std::max(gap, channel_gap(&corners[a].x, &corners[b].x));
    gap = std::max(gap, channel_gap(&corners[a].x, &centre.x));
  }
  return gap > float(kAaRefineGap * threshold);
}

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
  // A chunk is up to 16 pixels of one image tile (aa_chunks); its
  // sub-samples are traced 16 to a packet whichever pixel they belong to, so
  // that the packets (primary rays, then rule (2)'s segment rays or the
  // shadow rays) are full: the corners of four pixels, or the rest of one
  // and a part of the next. simple_partitioner: the same chunks for any
  // thread count.
  std::vector<uint32_t> list(pixels);
  const std::vector<std::pair<size_t, size_t>> chunks = aa_chunks(list, W);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, chunks.size(), 1),
      [&](const tbb::blocked_range<size_t>& cr) {
        const tbb::blocked_range<size_t> r(chunks[cr.begin()].first, chunks[cr.begin()].second);
        RayCounters& c = counters.local();
        std::vector<uint8_t> need(16 * nl);
        // sample[i * per_pixel + s]: sub-sample s of the chunk's pixel i.
        std::vector<glm::vec3> sample(kChunk * size_t(per_pixel));
        std::vector<std::pair<int, int>> jobs;  // (chunk pixel, sub-sample)
        SurfacePoint sp[16];
        glm::vec3 dir[16], color[16];
        int slot[16];
        uint64_t my_traced = 0, my_full = 0;
        // The chunk's pixels and their one-sample (centre) values, read
        // before any of them is replaced.
        const int np = int(r.size());
        int px[kChunk], py[kChunk];
        glm::vec3 centre[kChunk];
        for (int i = 0; i < np; ++i) {
          const uint32_t p = list[r.begin() + size_t(i)];
          px[i] = int(p % uint32_t(W)), py[i] = int(p / uint32_t(W));
          centre[i] = img.at(px[i], py[i]);
        }
        auto trace = [&] {
          for (size_t s0 = 0; s0 < jobs.size(); s0 += 16) {
            const size_t count = std::min<size_t>(16, jobs.size() - s0);
            // One packet of primary rays; unused lanes repeat lane 0's ray.
            glm::vec3 dirs[16];
            int valid[16];
            RayHitRecord h[16];
            for (size_t s = 0; s < 16; ++s) {
              const auto [i, o] = jobs[s0 + (s < count ? s : 0)];
              dirs[s] = cam.direction_at(px[i] + (o % n + 0.5) / n, py[i] + (o / n + 0.5) / n);
              valid[s] = s < count ? -1 : 0;
            }
            shader.closest_hits16(cam.origin(), dirs, valid, h);
            int hits = 0;
            for (size_t s = 0; s < count; ++s) {
              const auto [i, o] = jobs[s0 + s];
              const size_t at = size_t(i) * size_t(per_pixel) + size_t(o);
              if (!h[s].hit()) {
                sample[at] = background;
                continue;
              }
              sp[hits] = shader.surface_point(h[s], dirs[s]);
              dir[hits] = dirs[s];
              shader.lights_needed(sp[hits], &need[size_t(hits) * nl]);
              slot[hits++] = int(at);
            }
            shade_points(shader, lmm, hits, sp, dir, need.data(), color, c);
            for (int j = 0; j < hits; ++j) sample[size_t(slot[j])] = color[j];
          }
          my_traced += jobs.size();
          jobs.clear();
        };
        if (cancel && cancel->load(std::memory_order_relaxed)) return;
        // Step 1 (two steps only): every pixel's corners. A pixel flagged
        // only because its neighbour differs is often uniform inside: when
        // its corners and its one-sample (centre) value agree to T, the
        // five's mean is its value.
        std::vector<uint8_t> uniform(size_t(np), 0);
        if (two_steps) {
          for (int i = 0; i < np; ++i)
            for (int s = 0; s < 4; ++s) jobs.emplace_back(i, order[size_t(s)]);
          trace();
          for (int i = 0; i < np; ++i) {
            const glm::vec3* v = &sample[size_t(i) * size_t(per_pixel)];
            const glm::vec3 corners[4] = {v[order[0]], v[order[1]], v[order[2]], v[order[3]]};
            uniform[size_t(i)] = !aa_refines(corners, centre[i], threshold);
          }
        }
        // Step 2: the other sub-samples of the pixels that are not uniform.
        for (int i = 0; i < np; ++i)
          if (!uniform[size_t(i)])
            for (int s = two_steps ? 4 : 0; s < per_pixel; ++s)
              jobs.emplace_back(i, order[size_t(s)]);
        if (cancel && cancel->load(std::memory_order_relaxed)) return;
        trace();
        for (int i = 0; i < np; ++i) {
          const glm::vec3* v = &sample[size_t(i) * size_t(per_pixel)];
          glm::vec3 sum(0.0f);
          if (uniform[size_t(i)]) {
            sum = centre[i];
            for (int s = 0; s < 4; ++s) sum += v[order[size_t(s)]];
            img.set(px[i], py[i], sum / 5.0f);
          } else {
            ++my_full;
            for (int s = 0; s < per_pixel; ++s) sum += v[s];  // in sample order
            img.set(px[i], py[i], sum / float(per_pixel));
          }
        }
        if (done) done->fetch_add(np, std::memory_order_relaxed);
        traced += my_traced, full += my_full;
      },
      tbb::simple_partitioner());
  counters.combine_each([&](const RayCounters& x) { rc += x; });
  if (refined) *refined = full.load();
  return traced.load();
}

}  // namespace lmm
