// Tests for core/image.h: 8-bit encoding, PNG/PFM/EXR round trips and byte
// layouts, read errors, and the atomic-write guarantees (nothing at the
// target or beside it after a failure). Each test works in its own temp dir.
#include <stb/stb_image_write.h>
#include <stdlib.h>
#include <tinyexr.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using lmm::Encoding;
using lmm::Image;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "lmm-test-image-XXXXXX").string();
    REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

std::vector<unsigned char> file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  REQUIRE(in);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void put_bytes(const fs::path& p, const std::vector<unsigned char>& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  REQUIRE(out);
}

void put_text(const fs::path& p, const std::string& s) {
  put_bytes(p, {s.begin(), s.end()});
}

std::vector<unsigned char> bytes_of(const std::string& s) {
  return {s.begin(), s.end()};
}

// 5x3 so that swapped width/height, flipped rows or mirrored columns all
// produce a different image. Values: (x, y, channel) are recoverable.
Image float_test_image() {
  Image img(5, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x)
      img.set(x, y,
              {float(x) + 10.0f * float(y), -0.125f * float(x + 1) - float(y),
               1e6f * float(y + 1) + 0.1f});
  img.set(4, 2, {std::numeric_limits<float>::denorm_min(), 65504.0f * 4.0f, -0.0f});
  return img;
}

std::string pfm_header_of(const std::vector<unsigned char>& b, size_t n) {
  return std::string(b.begin(), b.begin() + long(n));
}

}  // namespace

namespace {
// The pixel buffer uses its own allocator; compare its values as a plain vector.
template <class V>
std::vector<float> as_vector(const V& v) {
  return std::vector<float>(v.begin(), v.end());
}
}  // namespace

TEST_CASE("image: encode_8bit linear") {
  CHECK(lmm::encode_8bit(0.0f, Encoding::Linear) == 0);
  CHECK(lmm::encode_8bit(1.0f, Encoding::Linear) == 255);
  CHECK(lmm::encode_8bit(0.5f, Encoding::Linear) == 128);  // 127.5 rounds up
  CHECK(lmm::encode_8bit(0.25f, Encoding::Linear) == 64);  // 63.75
  CHECK(lmm::encode_8bit(0.002f, Encoding::Linear) == 1);  // 0.51
  CHECK(lmm::encode_8bit(0.001f, Encoding::Linear) == 0);  // 0.255
  CHECK(lmm::encode_8bit(100.0f / 255.0f, Encoding::Linear) == 100);
  CHECK(lmm::encode_8bit(-0.5f, Encoding::Linear) == 0);
  CHECK(lmm::encode_8bit(7.0f, Encoding::Linear) == 255);
  CHECK(lmm::encode_8bit(std::numeric_limits<float>::infinity(), Encoding::Linear) == 255);
  CHECK(lmm::encode_8bit(-std::numeric_limits<float>::infinity(), Encoding::Linear) == 0);
  CHECK(lmm::encode_8bit(std::numeric_limits<float>::quiet_NaN(), Encoding::Linear) == 0);
}

TEST_CASE("image: encode_8bit srgb") {
  CHECK(lmm::encode_8bit(0.0f, Encoding::Srgb) == 0);
  CHECK(lmm::encode_8bit(1.0f, Encoding::Srgb) == 255);
  CHECK(lmm::encode_8bit(0.5f, Encoding::Srgb) == 188);   // 187.52
  CHECK(lmm::encode_8bit(0.18f, Encoding::Srgb) == 118);  // 117.65, mid grey
  CHECK(lmm::encode_8bit(0.01f, Encoding::Srgb) == 25);   // 25.46, curved part
  // Below 0.0031308 the curve is the linear 12.92 segment.
  CHECK(lmm::encode_8bit(0.002f, Encoding::Srgb) == 7);  // 6.59
  CHECK(lmm::encode_8bit(0.001f, Encoding::Srgb) == 3);  // 3.29
  CHECK(lmm::encode_8bit(-1.0f, Encoding::Srgb) == 0);
  CHECK(lmm::encode_8bit(3.0f, Encoding::Srgb) == 255);
  CHECK(lmm::encode_8bit(std::numeric_limits<float>::quiet_NaN(), Encoding::Srgb) == 0);
}

TEST_CASE("image: supported extensions") {
  CHECK(lmm::is_supported_image_extension("a.png"));
  CHECK(lmm::is_supported_image_extension("dir.x/a.PNG"));
  CHECK(lmm::is_supported_image_extension("a.Exr"));
  CHECK(lmm::is_supported_image_extension("a.pfm"));
  CHECK_FALSE(lmm::is_supported_image_extension("a.jpg"));
  CHECK_FALSE(lmm::is_supported_image_extension("png"));
  CHECK_FALSE(lmm::is_supported_image_extension("a.png.bak"));
  CHECK_FALSE(lmm::is_supported_image_extension("a"));
}

TEST_CASE("image: PNG round trip is exact in 8 bits") {
  TempDir dir;
  Image img(5, 3);
  for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = float(i * 17 % 256) / 255.0f;
  const fs::path file = dir.path / "out.png";
  lmm::write_image(img, file, Encoding::Linear);
  const Image back = lmm::read_image(file);
  REQUIRE(back.width == 5);
  REQUIRE(back.height == 3);
  CHECK(back.rgb == img.rgb);
  // Pixel (4,0) is component 12..14 of the top row: 12*17%256 = 204, ...
  CHECK(back.at(4, 0).x == 204.0f / 255.0f);
  CHECK(back.at(0, 2).x == float(30 * 17 % 256) / 255.0f);
  CHECK(dir.entries() == std::vector<std::string>{"out.png"});
}

TEST_CASE("image: PNG stores sRGB-encoded values, clamped") {
  TempDir dir;
  Image img(2, 1);
  img.set(0, 0, {0.5f, 0.002f, 2.0f});
  img.set(1, 0, {-1.0f, std::numeric_limits<float>::quiet_NaN(), 0.18f});
  const fs::path file = dir.path / "srgb.PNG";
  lmm::write_image(img, file, Encoding::Srgb);
  const Image back = lmm::read_image(file);
  REQUIRE(back.width == 2);
  REQUIRE(back.height == 1);
  const std::vector<float> expected = {188 / 255.0f, 7 / 255.0f, 1.0f, 0.0f, 0.0f, 118 / 255.0f};
  CHECK(std::vector<float>(back.rgb.begin(), back.rgb.end()) == expected);
}

TEST_CASE("image: PNG grey and RGBA files are read as RGB") {
  TempDir dir;
  const unsigned char grey[3] = {0, 51, 255};  // 3x1
  REQUIRE(stbi_write_png((dir.path / "grey.png").c_str(), 3, 1, 1, grey, 3));
  Image g = lmm::read_image(dir.path / "grey.png");
  REQUIRE(g.width == 3);
  REQUIRE(g.height == 1);
  CHECK(as_vector(g.rgb) == std::vector<float>{0, 0, 0, 0.2f, 0.2f, 0.2f, 1, 1, 1});

  const unsigned char rgba[8] = {255, 0, 51, 7, 0, 255, 0, 255};  // 1x2, alpha ignored
  REQUIRE(stbi_write_png((dir.path / "rgba.png").c_str(), 1, 2, 4, rgba, 4));
  Image c = lmm::read_image(dir.path / "rgba.png");
  REQUIRE(c.width == 1);
  REQUIRE(c.height == 2);
  CHECK(as_vector(c.rgb) == std::vector<float>{1, 0, 0.2f, 0, 1, 0});
}

TEST_CASE("image: PFM round trip is exact") {
  TempDir dir;
  const Image img = float_test_image();
  const fs::path file = dir.path / "out.pfm";
  lmm::write_image(img, file, Encoding::Srgb);  // encoding must not touch float formats
  const Image back = lmm::read_image(file);
  REQUIRE(back.width == 5);
  REQUIRE(back.height == 3);
  CHECK(std::memcmp(back.rgb.data(), img.rgb.data(), img.rgb.size() * 4) == 0);
  CHECK(back.at(3, 1).x == 13.0f);
  CHECK(back.at(3, 1).y == -1.5f);
  CHECK(back.at(0, 2).z == 3e6f + 0.1f);
  CHECK(std::signbit(back.at(4, 2).z));
  CHECK(dir.entries() == std::vector<std::string>{"out.pfm"});
}

TEST_CASE("image: EXR round trip is exact") {
  TempDir dir;
  const Image img = float_test_image();
  const fs::path file = dir.path / "out.exr";
  lmm::write_image(img, file, Encoding::Srgb);
  const Image back = lmm::read_image(file);
  REQUIRE(back.width == 5);
  REQUIRE(back.height == 3);
  CHECK(std::memcmp(back.rgb.data(), img.rgb.data(), img.rgb.size() * 4) == 0);
  CHECK(back.at(3, 1).x == 13.0f);
  CHECK(back.at(3, 1).y == -1.5f);
  CHECK(back.at(4, 2).y == 262016.0f);  // above the half-float range: proves 32-bit storage
  CHECK(back.at(4, 2).x == std::numeric_limits<float>::denorm_min());
  CHECK(dir.entries() == std::vector<std::string>{"out.exr"});
}

TEST_CASE("image: EXR channels are B, G, R as 32-bit float") {
  TempDir dir;
  const fs::path file = dir.path / "c.exr";
  lmm::write_image(float_test_image(), file, Encoding::Linear);
  const std::vector<unsigned char> b = file_bytes(file);
  REQUIRE(b.size() > 8);
  CHECK(std::vector<unsigned char>(b.begin(), b.begin() + 4) ==
        std::vector<unsigned char>{0x76, 0x2f, 0x31, 0x01});
  // Attribute "channels" of type "chlist": int32 size, then per channel
  // name\0, int32 pixel type, uint8 pLinear, 3 reserved, int32 xs, int32 ys.
  const std::string key("channels\0chlist\0", 16);
  const auto it = std::search(b.begin(), b.end(), key.begin(), key.end());
  REQUIRE(it != b.end());
  size_t p = size_t(it - b.begin()) + key.size() + 4;
  const auto le32 = [&](size_t at) {
    return int32_t(uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16 |
                   uint32_t(b[at + 3]) << 24);
  };
  std::vector<std::string> names;
  std::vector<int> types;
  while (b.at(p) != 0) {
    std::string name(reinterpret_cast<const char*>(&b[p]));
    p += name.size() + 1;
    names.push_back(name);
    types.push_back(le32(p));
    CHECK(le32(p + 8) == 1);  // x sampling
    CHECK(le32(p + 12) == 1);
    p += 16;
  }
  CHECK(names == std::vector<std::string>{"B", "G", "R"});
  CHECK(types == std::vector<int>{2, 2, 2});  // 2 = FLOAT, 1 would be HALF
}

TEST_CASE("image: EXR half-float, RGBA and single-channel files are read as float RGB") {
  TempDir dir;
  const char* err = nullptr;
  // 2x1 RGB; every value is exact in half precision.
  const float rgb[6] = {0.5f, 2.0f, -1.0f, 1024.0f, 0.25f, 0.0f};
  REQUIRE(SaveEXR(rgb, 2, 1, 3, 1, (dir.path / "half.exr").c_str(), &err) == TINYEXR_SUCCESS);
  const Image h = lmm::read_image(dir.path / "half.exr");
  REQUIRE(h.width == 2);
  REQUIRE(h.height == 1);
  CHECK(as_vector(h.rgb) == std::vector<float>(rgb, rgb + 6));

  const float rgba[8] = {1.0f, 2.0f, 3.0f, 0.5f, 4.0f, 5.0f, 6.0f, 0.0f};  // 1x2, alpha dropped
  REQUIRE(SaveEXR(rgba, 1, 2, 4, 0, (dir.path / "rgba.exr").c_str(), &err) == TINYEXR_SUCCESS);
  CHECK(as_vector(lmm::read_image(dir.path / "rgba.exr").rgb) ==
        std::vector<float>{1, 2, 3, 4, 5, 6});

  const float grey[3] = {0.125f, 7.0f, -3.0f};  // 3x1, one channel
  REQUIRE(SaveEXR(grey, 3, 1, 1, 0, (dir.path / "grey.exr").c_str(), &err) == TINYEXR_SUCCESS);
  CHECK(as_vector(lmm::read_image(dir.path / "grey.exr").rgb) ==
        std::vector<float>{0.125f, 0.125f, 0.125f, 7, 7, 7, -3, -3, -3});
}

TEST_CASE("image: PFM byte layout is header then rows bottom to top") {
  TempDir dir;
  Image img(1, 2);
  img.set(0, 0, {1.0f, 0.5f, 2.0f});    // top
  img.set(0, 1, {0.25f, -1.0f, 0.0f});  // bottom
  const fs::path file = dir.path / "l.pfm";
  lmm::write_image(img, file, Encoding::Linear);
  std::vector<unsigned char> expected = bytes_of("PF\n1 2\n-1.0\n");
  const std::vector<unsigned char> data = {
      0x00, 0x00, 0x80, 0x3e, 0x00, 0x00, 0x80, 0xbf, 0x00, 0x00, 0x00, 0x00,  // 0.25 -1 0
      0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0x3f, 0x00, 0x00, 0x00, 0x40,  // 1 0.5 2
  };
  expected.insert(expected.end(), data.begin(), data.end());
  const std::vector<unsigned char> got = file_bytes(file);
  CHECK(pfm_header_of(got, 12) == "PF\n1 2\n-1.0\n");
  CHECK(got == expected);
}

TEST_CASE("image: PFM reads big-endian greyscale and little-endian colour") {
  TempDir dir;
  std::vector<unsigned char> grey = bytes_of("Pf\n2 1\n1.0\n");
  const std::vector<unsigned char> be = {0x3f, 0x80, 0x00, 0x00,
                                         0xc0, 0x20, 0x00, 0x00};  // 1, -2.5
  grey.insert(grey.end(), be.begin(), be.end());
  put_bytes(dir.path / "g.pfm", grey);
  const Image g = lmm::read_image(dir.path / "g.pfm");
  REQUIRE(g.width == 2);
  REQUIRE(g.height == 1);
  CHECK(as_vector(g.rgb) == std::vector<float>{1, 1, 1, -2.5f, -2.5f, -2.5f});

  // Other writers use spaces and a larger scale magnitude; rows stay bottom-up.
  std::vector<unsigned char> colour = bytes_of("PF 1 2 -4.0\n");
  const std::vector<unsigned char> le = {
      0, 0, 0x80, 0x3f, 0, 0, 0, 0,    0, 0, 0, 0,  // bottom: 1 0 0
      0, 0, 0,    0,    0, 0, 0, 0x40, 0, 0, 0, 0,  // top: 0 2 0
  };
  colour.insert(colour.end(), le.begin(), le.end());
  put_bytes(dir.path / "c.PFM", colour);
  const Image c = lmm::read_image(dir.path / "c.PFM");
  REQUIRE(c.width == 1);
  REQUIRE(c.height == 2);
  CHECK(as_vector(c.rgb) == std::vector<float>{0, 2, 0, 1, 0, 0});
}

TEST_CASE("image: unsupported output extension throws and leaves nothing") {
  TempDir dir;
  const fs::path file = dir.path / "out.xyz";
  REQUIRE_THROWS_MATCHES(
      lmm::write_image(Image(2, 2), file, Encoding::Linear), lmm::InputError,
      Catch::Matchers::Message(file.string() +
                               ": unsupported output format '.xyz'; use .png, .pfm or .exr"));
  CHECK_THROWS_AS(lmm::write_image(Image(2, 2), dir.path / "noext", Encoding::Linear),
                  lmm::InputError);
  CHECK(dir.entries().empty());
}

TEST_CASE("image: missing output directory throws IoError and leaves nothing") {
  TempDir dir;
  const fs::path missing = dir.path / "nope";
  const fs::path file = missing / "out.png";
  REQUIRE_THROWS_MATCHES(lmm::write_image(Image(2, 2), file, Encoding::Linear), lmm::IoError,
                         Catch::Matchers::Message("cannot write " + file.string() + ": directory " +
                                                  missing.string() + " does not exist"));
  CHECK_FALSE(fs::exists(missing));
  CHECK(dir.entries().empty());
}

TEST_CASE("image: unwritable directory throws IoError and leaves nothing") {
  if (::geteuid() == 0) LMM_SKIP_TEST("root ignores directory permissions");
  TempDir dir;
  const fs::path locked = dir.path / "locked";
  fs::create_directory(locked);
  fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
  const fs::path file = locked / "out.exr";
  CHECK_THROWS_MATCHES(
      lmm::write_image(Image(2, 2), file, Encoding::Linear), lmm::IoError,
      Catch::Matchers::Message("cannot write " + file.string() + ": Permission denied"));
  fs::permissions(locked, fs::perms::owner_all);
  CHECK(fs::is_empty(locked));
}

TEST_CASE("image: a target that cannot be replaced throws IoError and leaves no temporary") {
  TempDir dir;
  const fs::path file = dir.path / "out.png";  // a directory in the way: rename fails even for root
  fs::create_directory(file);
  put_text(file / "keep", "x");
  CHECK_THROWS_MATCHES(
      lmm::write_image(Image(2, 2), file, Encoding::Linear), lmm::IoError,
      Catch::Matchers::Message("cannot write " + file.string() +
                               ": it exists and is a directory, not a regular file; give the "
                               "path of a file"));
  CHECK(dir.entries() == std::vector<std::string>{"out.png"});
  CHECK(file_bytes(file / "keep") == bytes_of("x"));

  const fs::path plain = dir.path / "plain";
  put_text(plain, "x");
  CHECK_THROWS_MATCHES(lmm::write_image(Image(2, 2), plain / "out.pfm", Encoding::Linear),
                       lmm::IoError,
                       Catch::Matchers::Message("cannot write " + (plain / "out.pfm").string() +
                                                ": " + plain.string() + " is not a directory"));
  CHECK(dir.entries() == std::vector<std::string>{"out.png", "plain"});
}

TEST_CASE("image: a throwing writer leaves the existing target untouched") {
  TempDir dir;
  const fs::path file = dir.path / "stats.json";
  put_text(file, "old");
  fs::path seen_tmp;
  CHECK_THROWS_MATCHES(lmm::write_file_atomic(file,
                                              [&](const fs::path& tmp) {
                                                seen_tmp = tmp;
                                                std::ofstream(tmp) << "new but incomplete";
                                                throw std::runtime_error("writer failed");
                                              }),
                       std::runtime_error, Catch::Matchers::Message("writer failed"));
  CHECK(file_bytes(file) == bytes_of("old"));
  CHECK_FALSE(fs::exists(seen_tmp));
  CHECK(dir.entries() == std::vector<std::string>{"stats.json"});
}

TEST_CASE("image: write_file_atomic replaces the target via a temporary beside it") {
  TempDir dir;
  const fs::path file = dir.path / "stats.json";
  put_text(file, "old");
  fs::path seen_tmp;
  lmm::write_file_atomic(file, [&](const fs::path& tmp) {
    seen_tmp = tmp;
    CHECK(file_bytes(file) == bytes_of("old"));  // target untouched while writing
    std::ofstream(tmp) << "new";
  });
  CHECK(file_bytes(file) == bytes_of("new"));
  CHECK(seen_tmp.parent_path() == dir.path);
  const std::string prefix = ".stats.json.tmp-" + std::to_string(::getpid()) + "-";
  CHECK(seen_tmp.filename().string().rfind(prefix, 0) == 0);
  CHECK(dir.entries() == std::vector<std::string>{"stats.json"});

  // A writer that produces no file is an error, not an empty target.
  CHECK_THROWS_AS(lmm::write_file_atomic(file, [](const fs::path&) {}), lmm::IoError);
  CHECK(file_bytes(file) == bytes_of("new"));
}

TEST_CASE("image: remove_pending_temporaries deletes in-flight temporaries") {
  TempDir dir;
  const fs::path file = dir.path / "out.pfm";
  fs::path seen_tmp;
  CHECK_THROWS_MATCHES(
      lmm::write_file_atomic(file,
                             [&](const fs::path& tmp) {
                               seen_tmp = tmp;
                               std::ofstream(tmp) << "partial";
                               REQUIRE(fs::exists(tmp));
                               lmm::remove_pending_temporaries();  // as the SIGINT handler does
                               CHECK_FALSE(fs::exists(tmp));
                             }),
      lmm::IoError, Catch::Matchers::Message("cannot write " + file.string() + ": interrupted"));
  CHECK(dir.entries().empty());
  // Finished writes are unregistered, so a later cleanup leaves them alone.
  lmm::write_image(Image(1, 1), file, Encoding::Linear);
  lmm::remove_pending_temporaries();
  CHECK(dir.entries() == std::vector<std::string>{"out.pfm"});
}

TEST_CASE("image: truncated PFM throws InputError naming the file") {
  TempDir dir;
  const fs::path file = dir.path / "short.pfm";
  std::vector<unsigned char> bytes = bytes_of("PF\n5 3\n-1.0\n");
  bytes.resize(bytes.size() + 10, 0);
  put_bytes(file, bytes);
  CHECK_THROWS_MATCHES(
      lmm::read_image(file), lmm::InputError,
      Catch::Matchers::Message(file.string() +
                               ": truncated PFM: 5x3 needs 180 bytes of pixel data, found 10"));
  put_text(file, "PF\n2147483647 2147483647\n-1.0\n0000");  // byte count overflows 64 bits
  CHECK_THROWS_MATCHES(
      lmm::read_image(file), lmm::InputError,
      Catch::Matchers::Message(
          file.string() + ": truncated PFM: 2147483647x2147483647 is far larger than the file"));
  put_text(file, "PF\n5");
  CHECK_THROWS_WITH(lmm::read_image(file), Contains(file.string()) && Contains("PFM header"));
  put_text(file, "P6\n5 3\n255\n");
  CHECK_THROWS_WITH(lmm::read_image(file), Contains(file.string()) && Contains("not a PFM file"));
}

TEST_CASE("image: garbage and missing files throw InputError naming the file") {
  TempDir dir;
  const fs::path png = dir.path / "garbage.png";
  put_text(png, "this is not a png at all");
  CHECK_THROWS_MATCHES(lmm::read_image(png), lmm::InputError,
                       Catch::Matchers::Message(png.string() + ": not a PNG file (bad signature)"));

  // Right signature, cut-off body: the decoder's complaint is passed on.
  lmm::write_image(Image(4, 4), png, Encoding::Linear);
  std::vector<unsigned char> cut = file_bytes(png);
  cut.resize(20);
  put_bytes(png, cut);
  CHECK_THROWS_WITH(lmm::read_image(png), Contains(png.string() + ": invalid PNG"));

  const fs::path exr = dir.path / "garbage.exr";
  put_text(exr, "PF\n1 1\n-1.0\n0000");
  CHECK_THROWS_MATCHES(
      lmm::read_image(exr), lmm::InputError,
      Catch::Matchers::Message(exr.string() + ": not an OpenEXR file (bad magic number)"));

  const fs::path missing = dir.path / "missing.exr";
  CHECK_THROWS_MATCHES(
      lmm::read_image(missing), lmm::InputError,
      Catch::Matchers::Message(missing.string() +
                               ": cannot open image: No such file or directory; check the path"));
  CHECK_THROWS_WITH(lmm::read_image(dir.path / "a.tiff"),
                    Contains("unsupported image format '.tiff'"));
}

TEST_CASE("image: corrupt EXR pixel data throws InputError, never a crash", "[image][errors]") {
  // tinyexr frees a half-decoded image itself when a chunk fails; freeing it
  // again was a double free (abort) for a cut or flipped compressed chunk.
  TempDir dir;
  Image img(64, 64);
  for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = float((i * 7919) % 1000) / 999.0f;
  const fs::path good = dir.path / "good.exr";
  lmm::write_image(img, good, Encoding::Linear);
  const std::vector<unsigned char> bytes = file_bytes(good);
  REQUIRE(bytes.size() > 4000);
  const fs::path bad = dir.path / "bad.exr";
  int refused = 0, read = 0;
  auto attempt = [&](const std::vector<unsigned char>& b) {
    put_bytes(bad, b);
    try {
      const Image r = lmm::read_image(bad);
      CHECK(r.width == 64);
      ++read;
    } catch (const lmm::InputError& e) {
      CHECK_THAT(e.what(), Contains(bad.string()));
      ++refused;
    }
  };
  for (size_t cut = bytes.size() / 2; cut < bytes.size(); cut += bytes.size() / 40)
    attempt(std::vector<unsigned char>(bytes.begin(), bytes.begin() + std::ptrdiff_t(cut)));
  for (size_t at = bytes.size() / 2; at < bytes.size(); at += bytes.size() / 60) {
    std::vector<unsigned char> b = bytes;
    b[at] ^= 0x5a;
    attempt(b);
  }
  INFO("refused " << refused << ", read " << read);
  CHECK(refused >= 40);  // every cut file, and most flips
}
