// The report's pictures: renders and error heat maps as PNG under
// <out>/images, shrunk to at most `thumb` pixels on the longest side by an
// integer factor (renders: box average; heat maps: the largest error of each
// block, so that a one-pixel error still shows).
#pragma once
#include <filesystem>
#include <string>

#include "core/image.h"

namespace lmm::bench {

struct PictureOptions {
  std::filesystem::path out;
  int thumb = 512;  // 0: full size
  double heat_scale = 32.0 / 255.0;
};

// Both return the path relative to `out` (images/STEM.png).
std::string write_render(const PictureOptions& o, const Image& img, const std::string& stem,
                         Encoding enc);
std::string write_heatmap(const PictureOptions& o, const Image& ref, const Image& img,
                          const std::string& stem);

}  // namespace lmm::bench
