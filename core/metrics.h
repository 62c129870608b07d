// Image error metrics for comparing renders (lmm compare, benchmarks). All on
// the 0-1 scale of linear radiance, over the three channels of every pixel.
#pragma once
#include "core/image.h"

namespace lmm {

struct ImageErrors {
  double rmse = 0;             // sqrt(mean over channel values of (a - b)^2)
  double psnr = 0;             // 20 log10(1 / rmse) dB; +inf for identical images
  double max_abs = 0;          // largest |a - b| over channel values
  double frac_over_1_255 = 0;  // share of pixels with some channel off by more than 1/255
};

// Throws InputError when the sizes differ (naming both), since a metric over
// mismatched images means nothing.
ImageErrors compare_images(const Image& a, const Image& b);

// Per-pixel error as a picture: the largest channel error of each pixel, from
// black (0) through red and yellow to white (at `scale`, or at the largest
// error when scale <= 0).
Image error_heatmap(const Image& a, const Image& b, double scale = 0.0);

}  // namespace lmm
