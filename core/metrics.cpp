// Image error metrics and heat maps (see metrics.h).
#include "core/metrics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace lmm {

namespace {

void check_sizes(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    throw InputError(
        fmt::format("the images differ in size: {}x{} and {}x{}; compare renders of "
                    "the same size",
                    a.width, a.height, b.width, b.height));
}

double pixel_error(const Image& a, const Image& b, size_t p) {
  double m = 0;
  for (int c = 0; c < 3; ++c)
    m = std::max(m, std::fabs(double(a.rgb[3 * p + c]) - b.rgb[3 * p + c]));
  return m;
}

// NaN compares false with everything: it would be skipped by max and pass
// every threshold, so an all-NaN image would "match" any other.
void check_finite(const Image& img, const char* which) {
  for (size_t i = 0; i < img.rgb.size(); ++i)
    if (!std::isfinite(img.rgb[i])) {
      size_t bad = 0;
      for (float v : img.rgb) bad += !std::isfinite(v);
      throw InputError(fmt::format(
          "the {} image has {} values that are NaN or infinite (the first at pixel ({}, {})); "
          "errors are defined between finite images only",
          which, bad, i / 3 % size_t(img.width), i / 3 / size_t(img.width)));
    }
}

}  // namespace

ImageErrors compare_images(const Image& a, const Image& b) {
  check_sizes(a, b);
  check_finite(a, "first");
  check_finite(b, "second");
  ImageErrors e;
  const size_t n = size_t(a.width) * a.height;
  double sum2 = 0;
  size_t over = 0;
  for (size_t p = 0; p < n; ++p) {
    for (int c = 0; c < 3; ++c) {
      const double d = double(a.rgb[3 * p + c]) - b.rgb[3 * p + c];
      sum2 += d * d;
      e.max_abs = std::max(e.max_abs, std::fabs(d));
    }
    if (pixel_error(a, b, p) > 1.0 / 255.0) ++over;
  }
  e.rmse = n ? std::sqrt(sum2 / double(3 * n)) : 0.0;
  e.psnr = e.rmse > 0 ? 20.0 * std::log10(1.0 / e.rmse) : std::numeric_limits<double>::infinity();
  e.frac_over_1_255 = n ? double(over) / double(n) : 0.0;
  return e;
}

Image error_heatmap(const Image& a, const Image& b, double scale) {
  check_sizes(a, b);
  check_finite(a, "first");
  check_finite(b, "second");
  const size_t n = size_t(a.width) * a.height;
  if (scale <= 0) {
    for (size_t p = 0; p < n; ++p) scale = std::max(scale, pixel_error(a, b, p));
    if (scale <= 0) scale = 1.0;
  }
  Image out(a.width, a.height);
  for (size_t p = 0; p < n; ++p) {
    // Black -> red -> yellow -> white: each third of the range raises one channel.
    const double t = std::clamp(pixel_error(a, b, p) / scale, 0.0, 1.0) * 3.0;
    out.rgb[3 * p + 0] = float(std::clamp(t, 0.0, 1.0));
    out.rgb[3 * p + 1] = float(std::clamp(t - 1.0, 0.0, 1.0));
    out.rgb[3 * p + 2] = float(std::clamp(t - 2.0, 0.0, 1.0));
  }
  return out;
}

}  // namespace lmm
