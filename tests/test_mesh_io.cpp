// Mesh files: each test writes a small file into a fresh temporary directory
// and loads it with lmm::load_mesh. Binary PLY files are assembled byte by byte
// here, so the readers are checked against the format, not against a writer.
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/vec3.hpp>
#include <initializer_list>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/mesh_io.h"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace Catch {
template <>
struct StringMaker<glm::dvec3> {
  static std::string convert(const glm::dvec3& v) {
    return fmt::format("({}, {}, {})", v.x, v.y, v.z);
  }
};
template <>
struct StringMaker<glm::u32vec3> {
  static std::string convert(const glm::u32vec3& v) {
    return fmt::format("({}, {}, {})", v.x, v.y, v.z);
  }
};
}  // namespace Catch

namespace {

class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() / fmt::format("lmm_mesh_io_{:08x}{:08x}", rd(), rd());
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  fs::path write(const std::string& name, const std::string& bytes) const {
    fs::path p = path_ / name;
    std::ofstream out(p, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    REQUIRE(out.good());
    return p;
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// The message of the InputError that loading `file` throws.
std::string error_of(const fs::path& file) {
  try {
    lmm::load_mesh(file);
  } catch (const lmm::InputError& e) {
    return e.what();
  }
  FAIL("no InputError for " << file.string());
  return {};
}

// Appends values in a chosen byte order, for hand-made binary PLY files.
class Bytes {
 public:
  explicit Bytes(std::string header, bool big_endian)
      : data_(std::move(header)), big_(big_endian) {}

  template <class T>
  Bytes& put(T value) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    if (big_ != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
    data_.append(reinterpret_cast<const char*>(b), sizeof(T));
    return *this;
  }
  const std::string& str() const { return data_; }
  std::size_t size() const { return data_.size(); }

 private:
  std::string data_;
  bool big_;
};

// A box whose coordinates are exact in float, so every encoding of it must
// read back identically; six quads, each split into a fan (0,1,2), (0,2,3).
const std::vector<glm::dvec3> kCubePositions = {
    {-1.25, -1, -0.5}, {0.5, -1, -0.5}, {0.5, 2, -0.5}, {-1.25, 2, -0.5},
    {-1.25, -1, 3},    {0.5, -1, 3},    {0.5, 2, 3},    {-1.25, 2, 3},
};
const std::vector<std::vector<int>> kCubeQuads = {
    {0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7},
};
const std::vector<glm::u32vec3> kCubeTriangles = {
    {0, 3, 2}, {0, 2, 1}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
    {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7},
};

std::string cube_ply_ascii() {
  std::string s =
      "ply\n"
      "format ascii 1.0\n"
      "comment made by hand\n"
      "element vertex 8\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property uchar red\n"
      "element material 1\n"
      "property list uchar float coefficients\n"
      "element face 6\n"
      "property list uchar int vertex_indices\n"
      "end_header\n";
  for (const auto& p : kCubePositions) s += fmt::format("{} {} {} 200\n", p.x, p.y, p.z);
  s += "3 0.5 0.25 1\n";
  for (const auto& q : kCubeQuads) s += fmt::format("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
  return s;
}

constexpr std::string_view kCubeLeHeader =
    "ply\n"
    "format binary_little_endian 1.0\n"
    "element vertex 8\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "property uchar red\n"
    "element material 1\n"
    "property list uchar float coefficients\n"
    "property ushort id\n"
    "element face 6\n"
    "property list uchar int vertex_indices\n"
    "end_header\n";

// Binary little endian: float xyz plus an ignored uchar, an ignored element
// with a list in the middle, faces as a uchar/int list.
Bytes cube_ply_le() {
  Bytes b{std::string(kCubeLeHeader), false};
  for (const auto& p : kCubePositions) {
    b.put(static_cast<float>(p.x)).put(static_cast<float>(p.y)).put(static_cast<float>(p.z));
    b.put(std::uint8_t{200});
  }
  b.put(std::uint8_t{2}).put(0.5f).put(0.25f).put(std::uint16_t{7});
  for (const auto& q : kCubeQuads) {
    b.put(std::uint8_t{4});
    for (int i : q) b.put(std::int32_t{i});
  }
  return b;
}

constexpr std::string_view kCubeBeHeader =
    "ply\r\n"  // Windows line ends in the header must not shift the binary data
    "format binary_big_endian 1.0\r\n"
    "obj_info exported by hand\r\n"
    "element vertex 8\r\n"
    "property short id\r\n"
    "property double x\r\n"
    "property double y\r\n"
    "property double z\r\n"
    "element face 6\r\n"
    "property list uchar int vertex_indices\r\n"
    "property uchar flags\r\n"
    "element edge 2\r\n"
    "property int vertex1\r\n"
    "property int vertex2\r\n"
    "end_header\r\n";

// Binary big endian: double xyz after an ignored short, faces followed by an
// ignored uchar, and an ignored element at the end.
Bytes cube_ply_be() {
  Bytes b{std::string(kCubeBeHeader), true};
  for (const auto& p : kCubePositions) b.put(std::int16_t{-3}).put(p.x).put(p.y).put(p.z);
  for (const auto& q : kCubeQuads) {
    b.put(std::uint8_t{4});
    for (int i : q) b.put(std::int32_t{i});
    b.put(std::uint8_t{9});
  }
  b.put(std::int32_t{0}).put(std::int32_t{1}).put(std::int32_t{1}).put(std::int32_t{2});
  return b;
}

std::string cube_off() {
  std::string s = "OFF\n# a box\n8 6 12\n";
  for (const auto& p : kCubePositions) s += fmt::format("{} {} {}\n", p.x, p.y, p.z);
  for (const auto& q : kCubeQuads) s += fmt::format("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
  return s;
}

const char* const kTriangleObj =
    "v 0 0 0\n"
    "v 1 0 0\n"
    "v 0 1 0\n";

}  // namespace

// --- reading valid files ---------------------------------------------------

TEST_CASE("mesh_io: OBJ quad with v/vt/vn corners becomes two fan triangles", "[mesh_io]") {
  TempDir dir;
  const auto file = dir.write("quad.obj",
                              "# quad\n"
                              "v 0 0 0\n"
                              "v 2 0 0\n"
                              "v 2 3 0\n"
                              "v 0 3 0.5\n"
                              "f 1/1/1 2/2/2 3/3/3 4/4/4\n");
  const lmm::MeshData mesh = lmm::load_mesh(file);
  REQUIRE(mesh.positions == std::vector<glm::dvec3>{{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0.5}});
  REQUIRE(mesh.triangles == std::vector<glm::u32vec3>{{0, 1, 2}, {0, 2, 3}});
}

TEST_CASE("mesh_io: OBJ negative indices count back from the latest vertex", "[mesh_io]") {
  TempDir dir;
  const auto file = dir.write("relative.obj",
                              "v 0 0 0\n"
                              "v 1 0 0\n"
                              "v 1 1 0\n"
                              "f -3 -2 -1\n"
                              "v 0 1 0\n"
                              "f -4 -2 -1\n"
                              "f 1 -1 3\n");
  const lmm::MeshData mesh = lmm::load_mesh(file);
  REQUIRE(mesh.positions.size() == 4);
  REQUIRE(mesh.triangles == std::vector<glm::u32vec3>{{0, 1, 2}, {0, 2, 3}, {0, 3, 2}});
}

TEST_CASE("mesh_io: OBJ keeps shared vertices, double precision, and ignores other statements",
          "[mesh_io]") {
  TempDir dir;
  // CRLF line ends, groups, materials, normals, texture coordinates, lines,
  // a missing .mtl and a pentagon (3 fan triangles).
  const auto file = dir.write("mixed.obj",
                              "mtllib missing.mtl\r\n"
                              "o thing\r\n"
                              "v 100000.1 -0.1 1e-3\r\n"
                              "v 1 0 0 1\r\n"
                              "v 1 1 0 0.5 0.5 0.5\r\n"
                              "v 0 1 0   # trailing comment\r\n"
                              "v +2 0.5 -0\r\n"
                              "vn 0 0 1\r\n"
                              "vt 0 0\r\n"
                              "g part\r\n"
                              "usemtl red\r\n"
                              "s 1\r\n"
                              "f 1//1 2//1 3//1\r\n"
                              "l 1 2\r\n"
                              "f 1/1 3/1 4/1\r\n"
                              "\r\n"
                              "\tf 1 2 5 3 4\r\n");
  const lmm::MeshData mesh = lmm::load_mesh(file);
  REQUIRE(mesh.positions.size() == 5);
  CHECK(mesh.positions[0] == glm::dvec3(100000.1, -0.1, 1e-3));  // exact: not rounded to float
  CHECK(mesh.positions[4] == glm::dvec3(2, 0.5, 0));
  REQUIRE(mesh.triangles ==
          std::vector<glm::u32vec3>{{0, 1, 2}, {0, 2, 3}, {0, 1, 4}, {0, 4, 2}, {0, 2, 3}});
}

TEST_CASE("mesh_io: OFF cube with comments and face colours", "[mesh_io]") {
  TempDir dir;
  std::string text = cube_off();
  // A face colour after the indices is ignored.
  text.replace(text.rfind("4 3 0 4 7"), 9, "4 3 0 4 7 255 0 0");
  const lmm::MeshData mesh = lmm::load_mesh(dir.write("cube.off", text));
  REQUIRE(mesh.positions == kCubePositions);
  REQUIRE(mesh.triangles == kCubeTriangles);
}

TEST_CASE("mesh_io: OFF variants: counts on the header line, COFF, triangle and pentagon",
          "[mesh_io]") {
  TempDir dir;
  SECTION("counts on the header line") {
    const auto mesh = lmm::load_mesh(dir.write("inline.off",
                                               "OFF 4 1 0\n"
                                               "0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
                                               "4 0 1 2 3\n"));
    REQUIRE(mesh.triangles == std::vector<glm::u32vec3>{{0, 1, 2}, {0, 2, 3}});
  }
  SECTION("COFF vertex colours are skipped") {
    const auto mesh = lmm::load_mesh(dir.write("colour.off",
                                               "COFF\n"
                                               "3 1 3\n"
                                               "0 0 0 255 0 0 255\n"
                                               "1 0 0 0 255 0\n"
                                               "0 1 2.5 0 0 255 255\n"
                                               "3 2 1 0\n"));
    REQUIRE(mesh.positions == std::vector<glm::dvec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 2.5}});
    REQUIRE(mesh.triangles == std::vector<glm::u32vec3>{{2, 1, 0}});
  }
  SECTION("pentagon") {
    const auto mesh = lmm::load_mesh(dir.write("penta.off",
                                               "OFF\n5 1 5\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 1 0\n"
                                               "5 0 1 2 3 4\n"));
    REQUIRE(mesh.triangles == std::vector<glm::u32vec3>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}});
  }
}

TEST_CASE("mesh_io: PLY ascii, binary little and big endian give the same cube", "[mesh_io]") {
  TempDir dir;
  const lmm::MeshData ascii = lmm::load_mesh(dir.write("cube_ascii.ply", cube_ply_ascii()));
  const lmm::MeshData le = lmm::load_mesh(dir.write("cube_le.ply", cube_ply_le().str()));
  const lmm::MeshData be = lmm::load_mesh(dir.write("cube_be.ply", cube_ply_be().str()));
  REQUIRE(ascii.positions == kCubePositions);
  REQUIRE(ascii.triangles == kCubeTriangles);
  REQUIRE(le.positions == kCubePositions);
  REQUIRE(le.triangles == kCubeTriangles);
  REQUIRE(be.positions == kCubePositions);
  REQUIRE(be.triangles == kCubeTriangles);
}

TEST_CASE("mesh_io: PLY other scalar types, vertex_index, and doubles kept exactly", "[mesh_io]") {
  TempDir dir;
  Bytes b{
      "ply\n"
      "format binary_big_endian 1.0\n"
      "element vertex 3\n"
      "property int16 x\n"
      "property float64 y\n"
      "property uint8 z\n"
      "property list uint16 float32 junk\n"
      "element face 1\n"
      "property list ushort uint vertex_index\n"
      "end_header\n",
      true};
  b.put(std::int16_t{-7}).put(100000.1).put(std::uint8_t{250}).put(std::uint16_t{1}).put(1.5f);
  b.put(std::int16_t{1}).put(0.0).put(std::uint8_t{0}).put(std::uint16_t{0});
  b.put(std::int16_t{0}).put(1.0).put(std::uint8_t{1}).put(std::uint16_t{2}).put(1.f).put(2.f);
  b.put(std::uint16_t{3}).put(std::uint32_t{2}).put(std::uint32_t{0}).put(std::uint32_t{1});
  const lmm::MeshData mesh = lmm::load_mesh(dir.write("types.ply", b.str()));
  REQUIRE(mesh.positions == std::vector<glm::dvec3>{{-7, 100000.1, 250}, {1, 0, 0}, {0, 1, 1}});
  REQUIRE(mesh.triangles == std::vector<glm::u32vec3>{{2, 0, 1}});
}

TEST_CASE("mesh_io: extension is case-insensitive", "[mesh_io]") {
  TempDir dir;
  const std::string obj = std::string(kTriangleObj) + "f 1 2 3\n";
  CHECK(lmm::load_mesh(dir.write("upper.OBJ", obj)).triangles.size() == 1);
  CHECK(lmm::load_mesh(dir.write("mixed.Ply", cube_ply_ascii())).triangles.size() == 12);
  CHECK(lmm::load_mesh(dir.write("cube.oFf", cube_off())).triangles.size() == 12);
}

TEST_CASE("mesh_io: 234k-triangle binary PLY loads completely", "[mesh_io]") {
  TempDir dir;
  // A grid of n x n quads with a float normal per vertex, as scanners write it.
  constexpr std::uint32_t n = 342;  // 2 * 342^2 = 233,928 triangles
  Bytes b{fmt::format("ply\nformat binary_little_endian 1.0\nelement vertex {}\n"
                      "property float x\nproperty float y\nproperty float z\n"
                      "property float nx\nproperty float ny\nproperty float nz\n"
                      "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
                      (n + 1) * (n + 1), 2 * n * n),
          false};
  for (std::uint32_t j = 0; j <= n; ++j) {
    for (std::uint32_t i = 0; i <= n; ++i) {
      b.put(float(i)).put(float(j)).put(0.25f).put(0.f).put(0.f).put(1.f);
    }
  }
  for (std::uint32_t j = 0; j < n; ++j) {
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::int32_t v = static_cast<std::int32_t>(j * (n + 1) + i);
      b.put(std::uint8_t{3}).put(v).put(v + 1).put(v + std::int32_t{n} + 2);
      b.put(std::uint8_t{3}).put(v).put(v + std::int32_t{n} + 2).put(v + std::int32_t{n} + 1);
    }
  }
  const auto file = dir.write("grid.ply", b.str());

  // Its speed (about 0.04 s on the 2-core VM) is a benchmark figure, not
  // checked here: a timed test fails on a loaded CI machine.
  const lmm::MeshData mesh = lmm::load_mesh(file);

  REQUIRE(mesh.triangles.size() == 2 * n * n);
  REQUIRE(mesh.positions.size() == (n + 1) * (n + 1));
  CHECK(mesh.positions.back() == glm::dvec3(n, n, 0.25));
  CHECK(mesh.triangles.back() ==
        glm::u32vec3(n * (n + 1) - 2, (n + 1) * (n + 1) - 1, (n + 1) * (n + 1) - 2));
}

// --- errors common to every format -------------------------------------------

TEST_CASE("mesh_io: unknown extension, missing file, directory", "[mesh_io]") {
  TempDir dir;
  const auto xyz = dir.write("points.xyz", "1 2 3\n");
  CHECK(error_of(xyz) == xyz.string() +
                             ": unknown mesh format '.xyz'; use .obj, .off, .ply, .gltf or .glb "
                             "(or another format Assimp reads, docs/scenes-gltf.md)");
  const auto bare = dir.write("noext", "1 2 3\n");
  CHECK_THAT(error_of(bare), Contains(bare.string() + ": unknown mesh format (no file extension)"));

  const fs::path missing = dir.path() / "missing.obj";
  CHECK_THAT(error_of(missing),
             Contains(missing.string() + ": cannot open mesh file: No such file or directory") &&
                 Contains("check the path"));

  const fs::path folder = dir.path() / "folder.ply";
  fs::create_directory(folder);
  CHECK_THAT(
      error_of(folder),
      Contains(folder.string() + ": cannot read mesh file: it is a directory, not a regular file"));
}

TEST_CASE("mesh_io: a file without faces is an error", "[mesh_io]") {
  TempDir dir;
  const auto obj = dir.write("points.obj", kTriangleObj);
  CHECK_THAT(error_of(obj), Contains(obj.string() + ": the mesh has no faces (3 vertices)"));
  const auto off = dir.write("points.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
  CHECK_THAT(error_of(off), Contains(off.string() + ": the mesh has no faces"));
  const auto ply = dir.write("points.ply",
                             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                             "property float y\nproperty float z\nend_header\n1 2 3\n");
  CHECK_THAT(error_of(ply), Contains(ply.string() + ": the mesh has no faces (1 vertex)"));
}

TEST_CASE("mesh_io: NaN and infinite coordinates name the vertex and line or byte", "[mesh_io]") {
  TempDir dir;
  const auto obj = dir.write("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
  CHECK_THAT(error_of(obj),
             Contains(obj.string() + ":2: vertex 2: non-finite coordinate (1, nan, 0)"));
  const auto huge = dir.write("huge.obj", "v 0 0 0\nv 1 0 0\nv 0 1 -1e400\nf 1 2 3\n");
  CHECK_THAT(error_of(huge),
             Contains(huge.string() + ":3: vertex 3: non-finite coordinate (0, 1, -inf)"));

  const auto off = dir.write("inf.off", "OFF\n3 1 0\n0 0 0\n# c\ninf 0 0\n0 1 0\n3 0 1 2\n");
  CHECK_THAT(error_of(off),
             Contains(off.string() + ":5: vertex 1: non-finite coordinate (inf, 0, 0)"));

  std::string ascii = cube_ply_ascii();
  ascii.replace(ascii.find("-1.25 2 3"), 9, "-1.25 NaN 3");
  const auto ply = dir.write("nan_ascii.ply", ascii);
  CHECK_THAT(error_of(ply),
             Contains(ply.string() + ":21: vertex 7: non-finite coordinate (-1.25, nan, 3)"));

  Bytes b = cube_ply_le();
  std::string bytes = b.str();
  const float inf = INFINITY;
  const std::size_t vertex3 = kCubeLeHeader.size() + 3 * 13;
  std::memcpy(&bytes[vertex3 + 4], &inf, 4);  // y of vertex 3; host is little endian
  REQUIRE(std::endian::native == std::endian::little);
  const auto bin = dir.write("inf_le.ply", bytes);
  CHECK_THAT(error_of(bin), Contains(fmt::format(
                                "{}: vertex 3 (byte {}): non-finite coordinate (-1.25, inf, -0.5)",
                                bin.string(), vertex3)));
}

// --- OBJ errors ----------------------------------------------------------------

TEST_CASE("mesh_io: garbled OBJ vertex lines are errors with the line", "[mesh_io]") {
  TempDir dir;
  const auto abc = dir.write("abc.obj", "v 0 0 0\nv 1 abc 2\nv 0 1 0\nf 1 2 3\n");
  CHECK_THAT(error_of(abc), Contains(abc.string() + ":2: 'abc' is not a number"));
  const auto two = dir.write("two.obj", "v 0 0 0\nv 1 0 0\n\nv 0 1\nf 1 2 3\n");
  CHECK_THAT(error_of(two), Contains(two.string() + ":4: vertex line has 2 values"));
  const auto comma = dir.write("comma.obj", "v 0 0 0\nv 1,5 0 0\nv 0 1 0\nf 1 2 3\n");
  CHECK_THAT(error_of(comma), Contains(comma.string() + ":2: '1,5' is not a number"));
  static const char kNul[] = "v 0 0 0\nv 1 0 0\nv 0 1\0 0\nf 1 2 3\n";
  const auto nul = dir.write("nul.obj", std::string(kNul, sizeof kNul - 1));
  CHECK_THAT(error_of(nul), Contains(nul.string() + ":3: NUL byte"));
}

TEST_CASE("mesh_io: bad OBJ faces are errors with the line", "[mesh_io]") {
  TempDir dir;
  const std::string v = kTriangleObj;  // lines 1-3
  const auto range = dir.write("range.obj", v + "f 1 2 3\nf 1 2 9\n");
  CHECK_THAT(error_of(range),
             Contains(range.string() + ":5: face uses vertex 9 but the file has only 3 vertices"));
  const auto behind = dir.write("behind.obj", v + "f -1 -2 -4\n");
  CHECK_THAT(
      error_of(behind),
      Contains(behind.string() + ":4: relative vertex index -4 points before the first vertex"));
  const auto junk = dir.write("junk.obj", v + "f 1 2 3x\n");
  CHECK_THAT(error_of(junk), Contains(junk.string() + ":4: bad face corner '3x'"));
  const auto zero = dir.write("zero.obj", v + "f 1 2 0\n");
  CHECK_THAT(error_of(zero), Contains(zero.string() + ":4: bad face corner '0'"));
  const auto vt = dir.write("vt.obj", v + "f 1/0 2/1 3/1\n");
  CHECK_THAT(error_of(vt), Contains(vt.string() + ":4: bad face corner '1/0'"));
  const auto slashes = dir.write("slashes.obj", v + "f 1/1/1/1 2 3\n");
  CHECK_THAT(error_of(slashes), Contains(slashes.string() + ":4: bad face corner '1/1/1/1'"));
  const auto small = dir.write("small.obj", v + "f 1 2\n");
  CHECK_THAT(error_of(small),
             Contains(small.string() + ":4: face has 2 vertices; a face needs at least 3"));
  const auto comment = dir.write("comment.obj", v + "f 1 2 3 # first\n");
  CHECK_THAT(error_of(comment), Contains(comment.string() + ":4: comment after the face indices"));

  // Past tinyobjloader's 255 vertices a face is read too (issue 20; its fan
  // is checked in test_gltf.cpp), and its errors keep their line.
  std::string big = v + "f";
  for (int i = 0; i < 256; ++i) big += (i % 3 == 0) ? " 1" : (i % 3 == 1) ? " 2" : " 3";
  const auto huge = dir.write("huge_face.obj", big + "\n");
  CHECK(lmm::load_mesh(huge).triangles.size() == 254);
  const auto huge_bad = dir.write("huge_bad.obj", big + " 9\n");
  CHECK_THAT(error_of(huge_bad), Contains(huge_bad.string() + ":4: face uses vertex 9"));
}

// --- OFF errors ----------------------------------------------------------------

TEST_CASE("mesh_io: bad OFF headers", "[mesh_io]") {
  TempDir dir;
  const auto ply = dir.write("wrong.off", "ply\n3 1 0\n");
  CHECK_THAT(error_of(ply),
             Contains(ply.string() +
                      ":1: not an OFF file: expected 'OFF' on the first line, found 'ply'"));
  const auto binary = dir.write("binary.off", "OFF BINARY\n");
  CHECK_THAT(error_of(binary), Contains(binary.string() + ":1: binary OFF is not supported"));
  const auto fourd = dir.write("fourd.off", "# 4D\n4OFF\n");
  CHECK_THAT(error_of(fourd),
             Contains(fourd.string() +
                      ":2: '4OFF' is a 4D or n-dimensional OFF file; only 3D OFF is supported"));
  const auto counts = dir.write("counts.off", "OFF\n8 x 0\n");
  CHECK_THAT(error_of(counts), Contains(counts.string() + ":2: bad counts line at 'x'"));
  const auto nocounts = dir.write("nocounts.off", "OFF\n# nothing\n");
  CHECK_THAT(error_of(nocounts), Contains(nocounts.string() + ": file ends after the OFF header"));
  const auto empty = dir.write("empty.off", "");
  CHECK_THAT(error_of(empty), Contains(empty.string() + ": empty file"));
}

TEST_CASE("mesh_io: bad OFF data is an error with the line", "[mesh_io]") {
  TempDir dir;
  const std::string head = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";  // vertices on lines 3-5
  const auto few_v = dir.write("few_v.off", "OFF\n8 6 12\n0 0 0\n1 0 0\n0 1 0\n");
  CHECK_THAT(
      error_of(few_v),
      Contains(few_v.string() + ":5: file ends after 3 of the 8 vertices announced on line 2"));
  const auto few_f = dir.write("few_f.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  CHECK_THAT(error_of(few_f),
             Contains(few_f.string() + ":6: file ends after 1 of the 2 faces announced on line 2"));
  const auto text = dir.write("text.off", "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n");
  CHECK_THAT(error_of(text), Contains(text.string() + ":4: 'zero' is not a number (in vertex 1)"));
  const auto values = dir.write("values.off", "OFF\n3 1 0\n0 0 0\n1 0 0 1\n0 1 0\n3 0 1 2\n");
  CHECK_THAT(error_of(values),
             Contains(values.string() + ":4: vertex 1 has 4 values, but OFF vertex lines have 3"));
  const auto small = dir.write("small.off", head + "2 0 1\n");
  CHECK_THAT(error_of(small),
             Contains(small.string() + ":6: face 0 has 2 vertices; a face needs at least 3"));
  const auto range = dir.write("range.off", head + "3 0 1 3\n");
  CHECK_THAT(
      error_of(range),
      Contains(range.string() + ":6: face 0 uses vertex 3, but the file has only 3 vertices"));
  const auto negative = dir.write("negative.off", head + "3 0 -1 2\n");
  CHECK_THAT(error_of(negative),
             Contains(negative.string() + ":6: face 0 uses negative vertex index -1"));
  const auto short_face = dir.write("short_face.off", head + "4 0 1 2\n");
  CHECK_THAT(error_of(short_face),
             Contains(short_face.string() + ":6: face 0 announces 4 vertices but lists 3"));
  const auto count = dir.write("count.off", head + "three 0 1 2\n");
  CHECK_THAT(error_of(count),
             Contains(count.string() + ":6: 'three' is not a vertex count (face 0)"));
  const auto index = dir.write("index.off", head + "3 0 1 2.5\n");
  CHECK_THAT(error_of(index),
             Contains(index.string() + ":6: '2.5' is not a vertex index (face 0)"));
  // A garbled count must end as a truncated file, not as an exhausted memory.
  const auto garbled = dir.write("garbled.off", "OFF\n2000000000 1 0\n0 0 0\n");
  CHECK_THAT(error_of(garbled),
             Contains(garbled.string() +
                      ":3: file ends after 1 of the 2000000000 vertices announced on line 2"));
  const auto colour = dir.write("colour.off", head + "3 0 1 2 red\n");
  CHECK_THAT(
      error_of(colour),
      Contains(colour.string() + ":6: 'red' after the 3 indices of face 0 is not a colour value"));
}

// --- PLY errors ----------------------------------------------------------------

TEST_CASE("mesh_io: bad PLY headers", "[mesh_io]") {
  TempDir dir;
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  const auto magic = dir.write("magic.ply", "PLY\nformat ascii 1.0\nend_header\n");
  CHECK_THAT(error_of(magic),
             Contains(magic.string() + ": not a PLY file: the first line must be 'ply'"));
  const auto no_format =
      dir.write("no_format.ply", "ply\nelement vertex 0\n" + xyz + "end_header\n");
  CHECK_THAT(error_of(no_format),
             Contains(no_format.string() + ":6: the PLY header has no 'format' line"));
  const auto format = dir.write("format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n");
  CHECK_THAT(error_of(format),
             Contains(format.string() + ":2: unknown PLY format 'binary_middle_endian'"));
  const auto version = dir.write("version.ply", "ply\nformat ascii 2.0\nend_header\n");
  CHECK_THAT(error_of(version), Contains(version.string() + ":2: expected 'format ascii 1.0'"));
  const auto no_end = dir.write("no_end.ply", "ply\nformat ascii 1.0\nelement vertex 0\n" + xyz);
  CHECK_THAT(error_of(no_end),
             Contains(no_end.string() + ": the PLY header has no 'end_header' line"));
  const auto type = dir.write("type.ply",
                              "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                              "property real y\nend_header\n");
  CHECK_THAT(error_of(type), Contains(type.string() + ":5: unknown property type 'real'"));
  const auto list_type = dir.write("list_type.ply",
                                   "ply\nformat ascii 1.0\nelement face 0\n"
                                   "property list float int vertex_indices\nend_header\n");
  CHECK_THAT(error_of(list_type),
             Contains(list_type.string() + ":4: list length type 'float' must be an integer type"));
  const auto orphan =
      dir.write("orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n");
  CHECK_THAT(error_of(orphan),
             Contains(orphan.string() + ":3: 'property' before any 'element' line"));
  const auto unknown =
      dir.write("unknown.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nend_header\n");
  CHECK_THAT(error_of(unknown),
             Contains(unknown.string() + ":3: unknown PLY header line starting with 'elemnt'"));
  const auto no_z =
      dir.write("no_z.ply",
                "ply\nformat ascii 1.0\ncomment c\nelement vertex 3\nproperty float x\n"
                "property float y\nend_header\n");
  CHECK_THAT(error_of(no_z), Contains(no_z.string() + ":4: element 'vertex' has no property 'z'"));
  const auto no_vertex = dir.write("no_vertex.ply",
                                   "ply\nformat ascii 1.0\nelement face 0\n"
                                   "property list uchar int vertex_indices\nend_header\n");
  CHECK_THAT(error_of(no_vertex),
             Contains(no_vertex.string() + ": the PLY header declares no 'vertex' element"));
  const auto no_list =
      dir.write("no_list.ply", "ply\nformat ascii 1.0\nelement vertex 0\n" + xyz +
                                   "element face 0\nproperty list uchar int corners\nend_header\n");
  CHECK_THAT(
      error_of(no_list),
      Contains(no_list.string() + ":7: element 'face' has no list property 'vertex_indices'"));
  const auto float_index =
      dir.write("float_index.ply", "ply\nformat ascii 1.0\nelement vertex 0\n" + xyz +
                                       "element face 0\nproperty list uchar float "
                                       "vertex_indices\nend_header\n");
  CHECK_THAT(error_of(float_index),
             Contains(float_index.string() +
                      ":7: face property 'vertex_indices' holds floating-point values"));
  const auto strips = dir.write(
      "strips.ply", "ply\nformat ascii 1.0\nelement vertex 0\n" + xyz +
                        "element tristrips 0\nproperty list int int vertex_indices\nend_header\n");
  CHECK_THAT(
      error_of(strips),
      Contains(strips.string() + ": triangle strips (element 'tristrips') are not supported"));
}

TEST_CASE("mesh_io: bad ascii PLY data is an error with the line", "[mesh_io]") {
  TempDir dir;
  // In cube_ply_ascii() the header has 13 lines: vertices are lines 14-21,
  // the material line 22, faces lines 23-28.
  auto with = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string s = cube_ply_ascii();
    s.replace(s.find(from), from.size(), to);
    return dir.write(name, s);
  };
  const auto text = with("text.ply", "0.5 2 -0.5 200", "0.5 two -0.5 200");
  CHECK_THAT(error_of(text),
             Contains(text.string() + ":16: vertex 2: 'two' is not a number (property 'y')"));
  const auto few = with("few.ply", "0.5 2 -0.5 200", "0.5 2 -0.5");
  CHECK_THAT(error_of(few),
             Contains(few.string() + ":16: vertex 2: the line ends before property 'red'"));
  const auto many = with("many.ply", "0.5 2 -0.5 200", "0.5 2 -0.5 200 7");
  CHECK_THAT(error_of(many),
             Contains(many.string() + ":16: vertex 2: unexpected '7' after the 4 properties"));
  const auto bad_list = with("bad_list.ply", "3 0.5 0.25 1", "3 0.5 x 1");
  CHECK_THAT(error_of(bad_list),
             Contains(bad_list.string() +
                      ":22: material 0: 'x' is not a number (property 'coefficients')"));
  const auto small = with("small.ply", "4 0 1 5 4", "2 0 1");
  CHECK_THAT(error_of(small),
             Contains(small.string() + ":25: face 2: 2 vertices; a face needs at least 3"));
  const auto range = with("range.ply", "4 0 1 5 4", "4 0 1 8 4");
  CHECK_THAT(
      error_of(range),
      Contains(range.string() + ":25: face 2: uses vertex 8, but the file has only 8 vertices"));
  const auto negative = with("negative.ply", "4 0 1 5 4", "4 0 -1 5 4");
  CHECK_THAT(error_of(negative),
             Contains(negative.string() + ":25: face 2: negative vertex index -1"));
  const auto real = with("real.ply", "4 0 1 5 4", "4 0 1 5.0 4");
  CHECK_THAT(
      error_of(real),
      Contains(real.string() + ":25: face 2: '5.0' is not an integer (property 'vertex_indices')"));

  std::string cut = cube_ply_ascii();
  cut.resize(cut.find("4 1 2 6 5"));  // keeps 3 faces
  const auto truncated = dir.write("truncated.ply", cut);
  CHECK_THAT(
      error_of(truncated),
      Contains(truncated.string() +
               ":25: file ends after 3 of the 6 'face' elements announced on header line 11"));
}

TEST_CASE("mesh_io: bad binary PLY data names the element, its number and the byte", "[mesh_io]") {
  TempDir dir;
  const std::size_t header = kCubeLeHeader.size();
  constexpr std::size_t kVertexBytes = 13;               // 3 floats and a uchar
  constexpr std::size_t kMaterialBytes = 1 + 2 * 4 + 2;  // list of 2 floats, ushort
  constexpr std::size_t kFaceBytes = 1 + 4 * 4;          // uchar count, 4 ints
  const std::size_t faces = header + 8 * kVertexBytes + kMaterialBytes;
  const std::string full = cube_ply_le().str();
  REQUIRE(full.size() == faces + 6 * kFaceBytes);

  const auto in_vertex = dir.write("cut_vertex.ply", full.substr(0, header + 5 * kVertexBytes + 6));
  CHECK_THAT(error_of(in_vertex),
             Contains(fmt::format("{}: vertex 5 (byte {}): truncated binary data: the file ends at "
                                  "byte {}, inside property 'y'",
                                  in_vertex.string(), header + 5 * kVertexBytes,
                                  header + 5 * kVertexBytes + 6)));
  const auto in_face = dir.write("cut_face.ply", full.substr(0, faces + 4 * kFaceBytes + 9));
  CHECK_THAT(error_of(in_face), Contains(fmt::format("{}: face 4 (byte {}): truncated binary data",
                                                     in_face.string(), faces + 4 * kFaceBytes)) &&
                                    Contains("announces 6"));
  const auto in_material =
      dir.write("cut_material.ply", full.substr(0, header + 8 * kVertexBytes + 3));
  CHECK_THAT(error_of(in_material),
             Contains(fmt::format("{}: material 0 (byte {}): truncated binary data",
                                  in_material.string(), header + 8 * kVertexBytes)) &&
                 Contains("property 'coefficients'"));

  auto patched = [&](const std::string& name, std::size_t offset, auto value) {
    std::string bytes = full;
    std::memcpy(&bytes[offset], &value, sizeof(value));  // host is little endian, as the file
    return dir.write(name, bytes);
  };
  const std::size_t face3 = faces + 3 * kFaceBytes;
  const auto range = patched("range_le.ply", face3 + 1 + 2 * 4, std::int32_t{8});
  CHECK_THAT(
      error_of(range),
      Contains(fmt::format("{}: face 3 (byte {}): uses vertex 8, but the file has only 8 vertices",
                           range.string(), face3)));
  const auto negative = patched("negative_le.ply", face3 + 1, std::int32_t{-2});
  CHECK_THAT(error_of(negative),
             Contains(fmt::format("{}: face 3 (byte {}): negative vertex index -2",
                                  negative.string(), face3)));

  // A face of two vertices: the count byte says 2, and the rest of the file
  // shifts, so only the first error matters.
  const auto small = patched("small_le.ply", face3, std::uint8_t{2});
  CHECK_THAT(error_of(small),
             Contains(fmt::format("{}: face 3 (byte {}): 2 vertices; a face needs at least 3",
                                  small.string(), face3)));

  // A garbled element count: reported at the first missing vertex.
  std::string garbled = full;
  garbled.replace(garbled.find("vertex 8"), 8, "vertex 900000000");
  const auto many = dir.write("garbled_le.ply", garbled.substr(0, header + 8 + 8 * kVertexBytes));
  CHECK_THAT(error_of(many), Contains(fmt::format("{}: vertex 8 (byte {}): truncated binary data",
                                                  many.string(), header + 8 + 8 * kVertexBytes)) &&
                                 Contains("announces 900000000"));

  // Big endian: a count that runs past the end of the file.
  std::string be = cube_ply_be().str();
  const std::size_t be_faces = kCubeBeHeader.size() + 8 * (2 + 3 * 8);
  be[be_faces + 18] = char(200);  // the count of face 1 (each face: 1 + 16 + 1 bytes)
  const auto huge = dir.write("huge_be.ply", be);
  CHECK_THAT(error_of(huge), Contains(fmt::format("{}: face 1 (byte {}): truncated binary data",
                                                  huge.string(), be_faces + 18)) &&
                                 Contains("inside property 'vertex_indices'"));
}

TEST_CASE("mesh_io: a UTF-8 byte-order mark before an OBJ's first line is skipped", "[mesh_io]") {
  // tinyobjloader read "\xEF\xBB\xBFv" as an unknown keyword: the first
  // vertex was lost and the face used the wrong ones.
  TempDir dir;
  const std::string body = "v 0 0 0\nv 2 0 0\nv 0 2 0\nv 2 2 0\nf 1 2 3\n";
  const lmm::MeshData plain = lmm::load_mesh(dir.write("plain.obj", body));
  const lmm::MeshData bom = lmm::load_mesh(dir.write("bom.obj", "\xEF\xBB\xBF" + body));
  REQUIRE(bom.positions == plain.positions);
  REQUIRE(bom.triangles == plain.triangles);
  REQUIRE(bom.positions.size() == 4);
}

TEST_CASE("mesh_io: OFF and ascii PLY data beyond the header's counts is an error", "[mesh_io]") {
  // The faces after the announced count were dropped without a word.
  TempDir dir;
  const auto off = dir.write("extra.off", "OFF\n3 1 0\n0 0 0\n2 0 0\n0 2 0\n3 0 1 2\n3 0 2 1\n");
  CHECK_THAT(error_of(off), Contains(off.string() + ":7: more data after the 3 vertices and 1 "
                                                    "faces announced on line 2"));
  const auto garbage = dir.write("garbage.off", "OFF\n3 1 0\n0 0 0\n2 0 0\n0 2 0\n3 0 1 2\nxyz\n");
  CHECK_THAT(error_of(garbage), Contains(garbage.string() + ":7: more data after"));
  // Blank lines and comments after the data are fine.
  REQUIRE(lmm::load_mesh(dir.write("ok.off", "OFF\n3 1 0\n0 0 0\n2 0 0\n0 2 0\n3 0 1 2\n\n# end\n"))
              .triangles.size() == 1);
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  const auto extra = dir.write("extra.ply", ply + "3 0 2 1\n");
  CHECK_THAT(error_of(extra),
             Contains(extra.string() + ":14: more data after the elements the header announces"));
  REQUIRE(lmm::load_mesh(dir.write("ok.ply", ply + "\n")).triangles.size() == 1);
}
