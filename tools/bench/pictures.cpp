// Pictures of the bench report (see pictures.h).
#include "tools/bench/pictures.h"

#include <algorithm>
#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include "core/metrics.h"

namespace lmm::bench {

namespace {

int factor(const PictureOptions& o, const Image& img) {
  const int side = std::max(img.width, img.height);
  return o.thumb > 0 && side > o.thumb ? (side + o.thumb - 1) / o.thumb : 1;
}

Image shrink(const Image& img, int k, bool take_max) {
  if (k <= 1) return img;
  Image out((img.width + k - 1) / k, (img.height + k - 1) / k);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      glm::vec3 acc(0.0f);
      int n = 0;
      for (int j = y * k; j < std::min(img.height, (y + 1) * k); ++j)
        for (int i = x * k; i < std::min(img.width, (x + 1) * k); ++i, ++n)
          acc = take_max ? glm::max(acc, img.at(i, j)) : acc + img.at(i, j);
      out.set(x, y, take_max ? acc : acc / float(n));
    }
  return out;
}

std::string write(const PictureOptions& o, const Image& img, const std::string& stem, Encoding enc,
                  bool take_max) {
  const std::string rel = "images/" + stem + ".png";
  write_image(shrink(img, factor(o, img), take_max), o.out / rel, enc);
  return rel;
}

}  // namespace

std::string write_leak_map(const PictureOptions& o, const Image& rt, const Image& img,
                           const std::vector<float>& edge_distance,
                           const std::vector<float>& radius_px, const std::string& stem) {
  Image m(rt.width, rt.height);
  for (int y = 0; y < rt.height; ++y)
    for (int x = 0; x < rt.width; ++x) {
      const size_t p = size_t(y) * rt.width + x;
      const glm::vec3 d = glm::abs(rt.at(x, y) - img.at(x, y));
      const bool off = std::max({d.x, d.y, d.z}) > 1.0f / 255.0f;
      glm::vec3 c(0.0f);
      if (edge_distance[p] == 0.0f) c = glm::vec3(0.35f);
      if (off) {
        const bool leak = radius_px[p] >= 0.0f && edge_distance[p] > radius_px[p];
        c = leak ? glm::vec3(1.0f, 0.0f, 0.0f) : glm::vec3(0.55f, 0.45f, 0.0f);
      }
      m.set(x, y, c);
    }
  // Channel-wise maximum keeps red over yellow over grey over black.
  return write(o, m, stem, Encoding::Linear, true);
}

std::string write_render(const PictureOptions& o, const Image& img, const std::string& stem,
                         Encoding enc) {
  return write(o, img, stem, enc, false);
}

std::string write_heatmap(const PictureOptions& o, const Image& ref, const Image& img,
                          const std::string& stem) {
  // The colour ramp rises with the error channel by channel, so the
  // channel-wise maximum of a block is the colour of its largest error.
  return write(o, error_heatmap(ref, img, o.heat_scale), stem, Encoding::Linear, true);
}

}  // namespace lmm::bench
