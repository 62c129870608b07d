// Image encoding and files: 8-bit PNG (stb), PFM (by hand), 32-bit float EXR
// (tinyexr), built in memory and written with write_file_atomic. Limits: EXR
// input must be single-part scanline without subsampling; PNG alpha is dropped;
// of the PFM scale only the sign (byte order) is used.
#include "core/image.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>
#include <tinyexr.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <system_error>

#include "core/error.h"
#include "core/input_file.h"

namespace lmm {
namespace fs = std::filesystem;

namespace {

enum class Format { Png, Pfm, Exr, Unknown };

std::string lower_extension(const fs::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

Format format_of(const fs::path& file) {
  const std::string ext = lower_extension(file);
  if (ext == ".png") return Format::Png;
  if (ext == ".pfm") return Format::Pfm;
  if (ext == ".exr") return Format::Exr;
  return Format::Unknown;
}

std::string os_reason(int err) {
  return std::error_code(err, std::generic_category()).message();
}

std::string quoted_extension(const fs::path& file) {
  const std::string ext = file.extension().string();
  return ext.empty() ? std::string("(no extension)") : fmt::format("'{}'", ext);
}

void write_bytes(const fs::path& file, const unsigned char* data, size_t size) {
  write_file_atomic(file, [&](const fs::path& tmp) {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) throw IoError(fmt::format("cannot write {}: {}", file.string(), os_reason(errno)));
    size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd, data + done, size - done);
      if (n < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        ::close(fd);
        throw IoError(fmt::format("cannot write {}: {}", file.string(), os_reason(err)));
      }
      done += size_t(n);
    }
    // close() can report a deferred write error (NFS, quota); losing it would
    // publish a short file.
    if (::close(fd) != 0)
      throw IoError(fmt::format("cannot write {}: {}", file.string(), os_reason(errno)));
  });
}

void append_le_float(std::vector<unsigned char>& out, float v) {
  uint32_t bits = std::bit_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<unsigned char>(bits >> (8 * i)));
}

std::vector<unsigned char> encode_png(const Image& img, Encoding enc, const fs::path& file) {
  std::vector<unsigned char> pixels(img.rgb.size());
  for (size_t i = 0; i < img.rgb.size(); ++i) pixels[i] = encode_8bit(img.rgb[i], enc);
  std::vector<unsigned char> out;
  const auto sink = [](void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<unsigned char>*>(ctx);
    const auto* bytes = static_cast<const unsigned char*>(data);
    v->insert(v->end(), bytes, bytes + size);
  };
  if (!stbi_write_png_to_func(sink, &out, img.width, img.height, 3, pixels.data(), img.width * 3))
    throw IoError(fmt::format("cannot write {}: PNG encoding failed", file.string()));
  return out;
}

std::vector<unsigned char> encode_pfm(const Image& img) {
  const std::string header = fmt::format("PF\n{} {}\n-1.0\n", img.width, img.height);
  std::vector<unsigned char> out(header.begin(), header.end());
  out.reserve(header.size() + img.rgb.size() * 4);
  // PFM stores the bottom row first.
  for (int y = img.height - 1; y >= 0; --y)
    for (size_t i = 0; i < size_t(img.width) * 3; ++i)
      append_le_float(out, img.rgb[size_t(y) * img.width * 3 + i]);
  return out;
}

struct MallocFree {
  void operator()(void* p) const { std::free(p); }
};

std::unique_ptr<unsigned char, MallocFree> encode_exr(const Image& img, const fs::path& file,
                                                      size_t* size) {
  const size_t n = size_t(img.width) * size_t(img.height);
  // EXR tools expect channels sorted by name, hence B, G, R.
  std::vector<float> planes[3];
  for (int c = 0; c < 3; ++c) {
    planes[c].resize(n);
    for (size_t i = 0; i < n; ++i) planes[c][i] = img.rgb[i * 3 + size_t(2 - c)];
  }
  float* plane_ptrs[3] = {planes[0].data(), planes[1].data(), planes[2].data()};

  EXRChannelInfo channels[3];
  std::memset(channels, 0, sizeof(channels));
  channels[0].name[0] = 'B';
  channels[1].name[0] = 'G';
  channels[2].name[0] = 'R';
  int pixel_types[3] = {TINYEXR_PIXELTYPE_FLOAT, TINYEXR_PIXELTYPE_FLOAT, TINYEXR_PIXELTYPE_FLOAT};
  int requested_types[3] = {TINYEXR_PIXELTYPE_FLOAT, TINYEXR_PIXELTYPE_FLOAT,
                            TINYEXR_PIXELTYPE_FLOAT};

  EXRHeader header;
  InitEXRHeader(&header);
  header.num_channels = 3;
  header.channels = channels;
  header.pixel_types = pixel_types;
  header.requested_pixel_types = requested_types;
  header.compression_type = TINYEXR_COMPRESSIONTYPE_ZIP;  // lossless, and read by every EXR tool

  EXRImage image;
  InitEXRImage(&image);
  image.num_channels = 3;
  image.width = img.width;
  image.height = img.height;
  image.images = reinterpret_cast<unsigned char**>(plane_ptrs);

  unsigned char* memory = nullptr;
  const char* err = nullptr;
  *size = SaveEXRImageToMemory(&image, &header, &memory, &err);
  std::unique_ptr<unsigned char, MallocFree> owned(memory);
  if (*size == 0) {
    const std::string reason = err ? err : "unknown error";
    FreeEXRErrorMessage(err);
    throw IoError(fmt::format("cannot write {}: EXR encoding failed: {}", file.string(), reason));
  }
  return owned;
}

std::vector<unsigned char> read_all(const fs::path& file) {
  const std::string d = read_input_file(file, "image", usable_memory_bytes() / 2);
  return std::vector<unsigned char>(d.begin(), d.end());
}

Image decode_png(const std::vector<unsigned char>& data, const fs::path& file) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (data.size() < 8 || std::memcmp(data.data(), kSignature, 8) != 0)
    throw InputError(fmt::format("{}: not a PNG file (bad signature)", file.string()));
  if (data.size() > size_t(INT_MAX))
    throw InputError(fmt::format("{}: PNG file too large", file.string()));
  const int len = int(data.size());
  int w = 0, h = 0, comp = 0;
  // 16-bit files keep their precision; stbi_load would cut them to 8 bits.
  const bool wide = stbi_is_16_bit_from_memory(data.data(), len);
  void* pixels =
      wide ? static_cast<void*>(stbi_load_16_from_memory(data.data(), len, &w, &h, &comp, 3))
           : static_cast<void*>(stbi_load_from_memory(data.data(), len, &w, &h, &comp, 3));
  if (!pixels) {
    const char* why = stbi_failure_reason();
    throw InputError(
        fmt::format("{}: invalid PNG: {}", file.string(), why ? why : "decoding failed"));
  }
  struct StbFree {
    void operator()(void* q) const { stbi_image_free(q); }
  };
  std::unique_ptr<void, StbFree> owned(pixels);
  Image img(w, h);
  if (wide) {
    const auto* p = static_cast<const uint16_t*>(pixels);
    for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = float(p[i]) / 65535.0f;
  } else {
    const auto* p = static_cast<const unsigned char*>(pixels);
    for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = float(p[i]) / 255.0f;
  }
  return img;
}

bool is_pfm_space(unsigned char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

Image decode_pfm(const std::vector<unsigned char>& data, const fs::path& file) {
  const auto bad = [&](const std::string& what) {
    return InputError(fmt::format("{}: {}", file.string(), what));
  };
  if (data.size() < 2 || data[0] != 'P' || (data[1] != 'F' && data[1] != 'f'))
    throw bad("not a PFM file (expected 'PF' or 'Pf' at the start)");
  const int channels = data[1] == 'F' ? 3 : 1;
  const char* const begin = reinterpret_cast<const char*>(data.data());
  const char* const end = begin + data.size();
  const char* p = begin + 2;

  const auto next_token = [&](const char* what) {
    if (p == end || !is_pfm_space(static_cast<unsigned char>(*p)))
      throw bad(fmt::format("malformed PFM header (expected whitespace before the {})", what));
    while (p != end && is_pfm_space(static_cast<unsigned char>(*p))) ++p;
    if (p == end) throw bad(fmt::format("truncated PFM header (missing the {})", what));
  };
  int dims[2] = {0, 0};
  const char* dim_names[2] = {"width", "height"};
  for (int i = 0; i < 2; ++i) {
    next_token(dim_names[i]);
    const auto [q, ec] = std::from_chars(p, end, dims[i]);
    if (ec != std::errc() || dims[i] <= 0) throw bad(fmt::format("invalid PFM {}", dim_names[i]));
    p = q;
  }
  next_token("scale");
  double scale = 0.0;
  {
    const auto [q, ec] = std::from_chars(p, end, scale);
    if (ec != std::errc() || scale == 0.0 || !std::isfinite(scale))
      throw bad("invalid PFM scale (must be a non-zero number)");
    p = q;
  }
  // Exactly one whitespace byte ends the header: the data may start with a
  // byte that looks like whitespace.
  if (p == end || !is_pfm_space(static_cast<unsigned char>(*p)))
    throw bad("malformed PFM header after the scale");
  ++p;

  const int w = dims[0], h = dims[1];
  // Cannot overflow: w*h < 2^62 and channels <= 3. The byte count could.
  const uint64_t values = uint64_t(w) * uint64_t(h) * uint64_t(channels);
  const uint64_t found = uint64_t(end - p);
  if (values > found / 4) {
    if (values > UINT64_MAX / 4)
      throw bad(fmt::format("truncated PFM: {}x{} is far larger than the file", w, h));
    throw bad(fmt::format("truncated PFM: {}x{} needs {} bytes of pixel data, found {}", w, h,
                          values * 4, found));
  }

  const bool file_le = scale < 0.0;
  const bool swap = file_le != (std::endian::native == std::endian::little);
  const auto* src = reinterpret_cast<const unsigned char*>(p);
  const auto value = [&](size_t index) {
    uint32_t bits;
    std::memcpy(&bits, src + index * 4, 4);
    if (swap) bits = __builtin_bswap32(bits);
    return std::bit_cast<float>(bits);
  };
  Image img(w, h);
  for (int y = 0; y < h; ++y) {
    const size_t file_row = size_t(h - 1 - y);  // bottom row first in the file
    for (int x = 0; x < w; ++x) {
      float* dst = &img.rgb[(size_t(y) * w + x) * 3];
      const size_t i = (file_row * w + x) * channels;
      if (channels == 3) {
        dst[0] = value(i), dst[1] = value(i + 1), dst[2] = value(i + 2);
      } else {
        dst[0] = dst[1] = dst[2] = value(i);
      }
    }
  }
  return img;
}

struct ExrHeaderGuard {
  EXRHeader h;
  ExrHeaderGuard() { InitEXRHeader(&h); }
  ~ExrHeaderGuard() { FreeEXRHeader(&h); }
};
struct ExrImageGuard {
  EXRImage im;
  ExrImageGuard() { InitEXRImage(&im); }
  ~ExrImageGuard() { FreeEXRImage(&im); }
};

std::string take_exr_error(const char* err) {
  std::string s = err ? err : "unknown error";
  FreeEXRErrorMessage(err);
  return s;
}

Image decode_exr(const std::vector<unsigned char>& data, const fs::path& file) {
  const auto bad = [&](const std::string& what) {
    return InputError(fmt::format("{}: {}", file.string(), what));
  };
  static const unsigned char kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
  if (data.size() < 4 || std::memcmp(data.data(), kMagic, 4) != 0)
    throw bad("not an OpenEXR file (bad magic number)");
  EXRVersion version;
  if (ParseEXRVersionFromMemory(&version, data.data(), data.size()) != TINYEXR_SUCCESS)
    throw bad("unsupported or corrupt OpenEXR version field");
  if (version.multipart || version.non_image)
    throw bad("multi-part and deep OpenEXR files are not supported");
  if (version.tiled) throw bad("tiled OpenEXR files are not supported");

  ExrHeaderGuard header;
  const char* err = nullptr;
  if (ParseEXRHeaderFromMemory(&header.h, &version, data.data(), data.size(), &err) !=
      TINYEXR_SUCCESS)
    throw bad("invalid OpenEXR header: " + take_exr_error(err));
  if (header.h.tiled) throw bad("tiled OpenEXR files are not supported");

  std::vector<int> stored_types(size_t(header.h.num_channels));
  int idx_r = -1, idx_g = -1, idx_b = -1, idx_y = -1;
  std::string names;
  for (int c = 0; c < header.h.num_channels; ++c) {
    const EXRChannelInfo& ch = header.h.channels[c];
    if (ch.x_sampling != 1 || ch.y_sampling != 1)
      throw bad("subsampled OpenEXR channels are not supported");
    stored_types[size_t(c)] = header.h.pixel_types[c];
    if (header.h.pixel_types[c] == TINYEXR_PIXELTYPE_HALF)
      header.h.requested_pixel_types[c] = TINYEXR_PIXELTYPE_FLOAT;
    const std::string name = ch.name;
    if (name == "R") idx_r = c;
    if (name == "G") idx_g = c;
    if (name == "B") idx_b = c;
    if (name == "Y") idx_y = c;
    names += (names.empty() ? "" : ", ") + name;
  }
  const bool rgb = idx_r >= 0 && idx_g >= 0 && idx_b >= 0;
  if (!rgb && idx_y < 0) {
    if (header.h.num_channels == 1)
      idx_y = 0;
    else
      throw bad(fmt::format("OpenEXR file has no R, G, B or Y channels (found: {})", names));
  }

  ExrImageGuard image;
  if (LoadEXRImageFromMemory(&image.im, &header.h, data.data(), data.size(), &err) !=
      TINYEXR_SUCCESS) {
    // tinyexr has freed what it decoded (FreeEXRImage) without clearing the
    // pointers: cleared here, or the guard frees them a second time. (Its
    // channel buffers leak on that path: tests/asan/lsan.supp says why.)
    InitEXRImage(&image.im);
    throw bad("invalid OpenEXR data: " + take_exr_error(err));
  }
  if (!image.im.images || image.im.width <= 0 || image.im.height <= 0)
    throw bad("OpenEXR file has no pixels");

  const size_t n = size_t(image.im.width) * size_t(image.im.height);
  const auto sample = [&](int c, size_t i) {
    if (stored_types[size_t(c)] == TINYEXR_PIXELTYPE_UINT)
      return float(reinterpret_cast<const uint32_t*>(image.im.images[c])[i]);
    return reinterpret_cast<const float*>(image.im.images[c])[i];
  };
  Image img(image.im.width, image.im.height);
  for (size_t i = 0; i < n; ++i) {
    if (rgb) {
      img.rgb[i * 3 + 0] = sample(idx_r, i);
      img.rgb[i * 3 + 1] = sample(idx_g, i);
      img.rgb[i * 3 + 2] = sample(idx_b, i);
    } else {
      img.rgb[i * 3 + 0] = img.rgb[i * 3 + 1] = img.rgb[i * 3 + 2] = sample(idx_y, i);
    }
  }
  return img;
}

}  // namespace

unsigned char encode_8bit(float v, Encoding enc) {
  if (std::isnan(v)) return 0;
  double x = std::clamp(double(v), 0.0, 1.0);
  if (enc == Encoding::Srgb) x = x < 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
  return static_cast<unsigned char>(std::lround(255.0 * x));
}

bool is_supported_image_extension(const fs::path& file) {
  return format_of(file) != Format::Unknown;
}

void write_image(const Image& img, const fs::path& file, Encoding enc) {
  const Format format = format_of(file);
  if (format == Format::Unknown)
    throw InputError(fmt::format("{}: unsupported output format {}; use .png, .pfm or .exr",
                                 file.string(), quoted_extension(file)));
  if (img.width <= 0 || img.height <= 0 ||
      img.rgb.size() != size_t(img.width) * size_t(img.height) * 3)
    throw InputError(fmt::format("{}: cannot write an image of {}x{} pixels with {} values",
                                 file.string(), img.width, img.height, img.rgb.size()));
  switch (format) {
    case Format::Png: {
      const std::vector<unsigned char> bytes = encode_png(img, enc, file);
      write_bytes(file, bytes.data(), bytes.size());
      break;
    }
    case Format::Pfm: {
      const std::vector<unsigned char> bytes = encode_pfm(img);
      write_bytes(file, bytes.data(), bytes.size());
      break;
    }
    case Format::Exr: {
      size_t size = 0;
      const auto bytes = encode_exr(img, file, &size);
      write_bytes(file, bytes.get(), size);
      break;
    }
    case Format::Unknown:
      break;
  }
}

Image read_image(const fs::path& file) {
  const Format format = format_of(file);
  if (format == Format::Unknown)
    throw InputError(fmt::format("{}: unsupported image format {}; use .png, .pfm or .exr",
                                 file.string(), quoted_extension(file)));
  const std::vector<unsigned char> data = read_all(file);
  switch (format) {
    case Format::Png:
      return decode_png(data, file);
    case Format::Pfm:
      return decode_pfm(data, file);
    case Format::Exr:
      return decode_exr(data, file);
    case Format::Unknown:
      break;
  }
  return {};
}

}  // namespace lmm
