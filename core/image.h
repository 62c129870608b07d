// RGB float images and their files: 8-bit PNG (linear or sRGB-encoded), PFM
// and OpenEXR (32-bit float). Every write is atomic: the data goes to a
// temporary file beside the target, is flushed, then renamed over it, so after
// a failure or an interrupt there is never a half-written file at the target.
#pragma once
#include <filesystem>
#include <functional>
#include <glm/vec3.hpp>
#include <string>
#include <vector>

#include "core/huge_alloc.h"

namespace lmm {

enum class Encoding { Linear, Srgb };

struct Image {
  int width = 0, height = 0;
  std::vector<float, UninitHugePageAllocator<float>> rgb;  // 3 floats per pixel, rows top to bottom

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgb(size_t(w) * size_t(h) * 3, 0.0f) {}
  // Pixels not set: for a renderer that writes every one (its first write
  // faults the pages in, in parallel, instead of a serial zeroing pass).
  static Image uninitialized(int w, int h) {
    Image im;
    im.width = w, im.height = h;
    im.rgb.resize(size_t(w) * size_t(h) * 3);
    return im;
  }
  glm::vec3 at(int x, int y) const {
    const float* p = &rgb[(size_t(y) * width + x) * 3];
    return {p[0], p[1], p[2]};
  }
  void set(int x, int y, glm::vec3 c) {
    float* p = &rgb[(size_t(y) * width + x) * 3];
    p[0] = c.x, p[1] = c.y, p[2] = c.z;
  }
};

// 8-bit value of a linear radiance component: linear is round(255*clamp(v,0,1));
// srgb applies the sRGB transfer curve first (scene-format.md, output.encoding).
unsigned char encode_8bit(float v, Encoding enc);

// True if the extension (.png, .pfm, .exr; case-insensitive) is one we write.
bool is_supported_image_extension(const std::filesystem::path& file);

// Writes by extension; `enc` applies to PNG only (float formats store linear
// values). Throws InputError for an unsupported extension and IoError when the
// file cannot be written; in both cases nothing is left at `file`.
void write_image(const Image& img, const std::filesystem::path& file, Encoding enc);

// Reads PNG (8-bit values / 255, no transfer curve undone), PFM or EXR.
// Throws InputError naming the file and the problem.
Image read_image(const std::filesystem::path& file);

// Atomic file write for any content (also used for --stats-json): `writer`
// fills the temporary path it is given; on success it is renamed to `file`.
// While a write is in flight its temporary path is registered so that
// remove_pending_temporaries() (called from a SIGINT/SIGTERM handler) can
// delete it.
// Throws IoError unless `file` can be written by write_file_atomic: its
// directory exists and is writable, and `file` is absent or a writable regular
// file (a device, a FIFO or a directory is never replaced by a file). For
// checking every output before the work that makes it.
void check_output_file(const std::filesystem::path& file);
void write_file_atomic(const std::filesystem::path& file,
                       const std::function<void(const std::filesystem::path& tmp)>& writer);
void remove_pending_temporaries() noexcept;

}  // namespace lmm
