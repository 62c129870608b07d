// The report's pictures: renders and error heat maps as PNG under
// <out>/images, shrunk to at most `thumb` pixels on the longest side by an
// integer factor (renders: box average; heat maps: the largest error of each
// block, so that a one-pixel error still shows).
#pragma once
#include <filesystem>
#include <string>
#include <vector>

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

// Where the leak is (image-space definition, core/metrics_leak.h): red =
// leak pixels (off by > 1/255 and farther than r from every RT shadow edge),
// yellow = off by > 1/255 within r (the band LMM is meant to soften), grey =
// RT shadow-edge pixels, black = the rest. Shrunk keeping the worst class.
std::string write_leak_map(const PictureOptions& o, const Image& rt, const Image& img,
                           const std::vector<float>& edge_distance,
                           const std::vector<float>& radius_px, const std::string& stem);

}  // namespace lmm::bench
