// OBJ through tinyobjloader: only `v` and `f` are used; groups, materials,
// normals, texture coordinates, lines and points are ignored. A face of more
// than 255 vertices (tinyobjloader stores the count in a byte) is handed to it
// as several fans that share its first vertex, which are the same triangles
// as its own fan (0,k,k+1). Limit: a face line may not end in a '#' comment
// (tinyobjloader rejects it).
#include <fmt/format.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <istream>
#include <streambuf>
#include <string>
#include <utility>
#include <vector>

#include "core/mesh_io_detail.h"

namespace lmm::mesh_detail {
namespace {

constexpr std::size_t kMaxFaceVertices = 255;

// tinyobjloader reads garbage such as `v 1 abc 2` or `f 1 2 3x` as numbers,
// keeps out-of-range and too-negative indices with at most a warning that names
// the last line, and drops short faces. So every `v` and `f` line is checked
// here first, with its line number. The positions are taken from here too:
// the tinyobjloader that the build links stores them in float.
struct Prescan {
  std::vector<glm::dvec3> positions;
  std::vector<std::uint64_t> vertex_lines;
  std::size_t faces = 0;  // as tinyobjloader will count them (long ones split)
  std::size_t face_corners = 0;
  // Face lines of more than kMaxFaceVertices corners: [offset, size) in the data.
  std::vector<std::pair<std::size_t, std::size_t>> long_faces;
};

// Sub-faces of a face of `n` corners: corner 0 and a run of at most
// kMaxFaceVertices - 1 further corners, each run starting at the previous
// one's last corner, so that the fans together are the face's own fan.
template <class Emit>
void split_face(std::size_t n, Emit emit) {
  for (std::size_t s = 1; s + 1 < n;) {
    const std::size_t e = std::min(n, s + kMaxFaceVertices - 1);
    emit(s, e);  // the sub-face is corner 0 and corners [s, e)
    s = e - 1;
  }
}

void scan_vertex(const std::filesystem::path& file, std::uint64_t line, Tokens& tokens,
                 Prescan& scan) {
  double values[7];
  int n = 0;
  std::string_view token;
  while (tokens.next(token)) {
    double value;
    if (!parse_double(token, value)) {
      fail_at_line(file, line,
                   fmt::format("{} is not a number; a vertex line is 'v x y z'", quoted(token)));
    }
    if (n < 7) values[n] = value;
    ++n;
  }
  // x y z, optionally w, or the r g b colour extension tinyobjloader also reads.
  if (n != 3 && n != 4 && n != 6 && n != 7) {
    fail_at_line(file, line,
                 fmt::format("vertex line has {}; expected 'v x y z' (optionally followed by w, "
                             "or by r g b)",
                             count_of(n, "value", "values")));
  }
  scan.positions.emplace_back(values[0], values[1], values[2]);
  scan.vertex_lines.push_back(line);
}

bool is_nonzero_int(std::string_view s) {
  std::int64_t v;
  return parse_int(s, v) && v != 0;
}

// Returns the vertex index (as written, non-zero) of one `v`, `v/vt`, `v//vn`
// or `v/vt/vn` corner.
std::int64_t scan_corner(const std::filesystem::path& file, std::uint64_t line,
                         std::string_view corner) {
  const std::size_t s1 = corner.find('/');
  const std::size_t s2 = s1 == std::string_view::npos ? s1 : corner.find('/', s1 + 1);
  const bool extra_slash =
      s2 != std::string_view::npos && corner.find('/', s2 + 1) != std::string_view::npos;
  std::int64_t index = 0;
  bool ok = !extra_slash && parse_int(corner.substr(0, s1), index) && index != 0;
  if (ok && s1 != std::string_view::npos) {
    std::string_view vt = corner.substr(s1 + 1, s2 == std::string_view::npos ? s2 : s2 - s1 - 1);
    // The texture and normal indices are not used, but tinyobjloader fails on
    // zero or empty ones, so they are checked here to report the line clearly.
    if (s2 == std::string_view::npos) {
      ok = is_nonzero_int(vt);
    } else {
      ok = (vt.empty() || is_nonzero_int(vt)) && is_nonzero_int(corner.substr(s2 + 1));
    }
  }
  if (!ok) {
    fail_at_line(file, line,
                 fmt::format("bad face corner {}; expected v, v/vt, v//vn or v/vt/vn with non-zero "
                             "integer indices (1 is the first vertex, -1 the latest one)",
                             quoted(corner)));
  }
  return index;
}

Prescan prescan(const std::filesystem::path& file, std::string_view data) {
  Prescan scan;
  // Positive indices may refer to vertices defined further down, so they are
  // checked against the final count: the largest one and its line.
  std::int64_t max_index = 0;
  std::uint64_t max_index_line = 0;

  LineReader lines(data);
  std::string_view line;
  while (lines.next(line)) {
    if (line.find('\0') != std::string_view::npos) {
      fail_at_line(file, lines.number(), "NUL byte in the file; this is not a text OBJ file");
    }
    std::string_view code_part = strip_comment(line);
    Tokens tokens(code_part);
    std::string_view keyword;
    if (!tokens.next(keyword)) continue;
    if (keyword == "v") {
      scan_vertex(file, lines.number(), tokens, scan);
    } else if (keyword == "f") {
      if (code_part.size() != line.size()) {
        fail_at_line(
            file, lines.number(),
            "comment after the face indices, which tinyobjloader cannot read; move it to a "
            "line of its own");
      }
      std::size_t corners = 0;
      std::string_view corner;
      while (tokens.next(corner)) {
        std::int64_t index = scan_corner(file, lines.number(), corner);
        const auto known = static_cast<std::int64_t>(scan.positions.size());
        if (index < 0 && known + index < 0) {
          fail_at_line(
              file, lines.number(),
              fmt::format("relative vertex index {} points before the first vertex: only {} "
                          "defined above this line",
                          index, count_of(known, "vertex is", "vertices are")));
        }
        if (index > max_index && index > known) {
          max_index = index;
          max_index_line = lines.number();
        }
        ++corners;
      }
      if (corners < 3) {
        fail_at_line(
            file, lines.number(),
            fmt::format("face has {}; a face needs at least 3",
                        count_of(static_cast<std::int64_t>(corners), "vertex", "vertices")));
      }
      if (corners > kMaxFaceVertices) {
        scan.long_faces.emplace_back(std::size_t(line.data() - data.data()), line.size());
        split_face(corners, [&](std::size_t s, std::size_t e) {
          ++scan.faces;
          scan.face_corners += 1 + (e - s);
        });
      } else {
        ++scan.faces;
        scan.face_corners += corners;
      }
    }
  }
  if (max_index > static_cast<std::int64_t>(scan.positions.size())) {
    fail_at_line(file, max_index_line,
                 fmt::format("face uses vertex {} but the file has only {}", max_index,
                             count_of(static_cast<std::int64_t>(scan.positions.size()), "vertex",
                                      "vertices")));
  }
  return scan;
}

// Lets tinyobjloader read the buffer already in memory without a copy.
class ViewStreamBuf : public std::streambuf {
 public:
  explicit ViewStreamBuf(std::string_view data) {
    char* p = const_cast<char*>(data.data());  // the get area is only read
    setg(p, p, p + data.size());
  }
};

// The data with each long face line replaced by its sub-faces (split_face),
// one per line. Only the long lines change; a later line's number in a
// tinyobjloader message may then be off, which the pre-scan's checks (with
// the right numbers) make rare.
std::string split_long_faces(std::string_view data, const Prescan& scan) {
  std::string out;
  out.reserve(data.size() + data.size() / 8);
  std::size_t done = 0;
  for (const auto& [offset, size] : scan.long_faces) {
    out.append(data.substr(done, offset - done));
    std::vector<std::string_view> corners;
    Tokens tokens(data.substr(offset, size));
    std::string_view token;
    tokens.next(token);  // "f"
    while (tokens.next(token)) corners.push_back(token);
    std::string lines;
    split_face(corners.size(), [&](std::size_t s, std::size_t e) {
      if (!lines.empty()) lines += '\n';
      lines += "f ";
      lines += corners[0];
      for (std::size_t k = s; k < e; ++k) {
        lines += ' ';
        lines += corners[k];
      }
    });
    out += lines;
    done = offset + size;
  }
  out.append(data.substr(done));
  return out;
}

std::string first_line(std::string_view text) {
  text = text.substr(0, text.find('\n'));
  return std::string(text);
}

}  // namespace

ParsedMesh parse_obj(const std::filesystem::path& file, std::string_view data) {
  // A UTF-8 byte-order mark (Windows editors write one) would make the first
  // line's keyword "\xEF\xBB\xBFv", which tinyobjloader skips as unknown: the
  // first vertex was silently lost and every index shifted.
  if (data.substr(0, 3) == "\xEF\xBB\xBF") data.remove_prefix(3);
  Prescan scan = prescan(file, data);
  std::string split;
  if (!scan.long_faces.empty()) split = split_long_faces(data, scan);

  ViewStreamBuf buf(split.empty() ? data : std::string_view(split));
  std::istream in(&buf);
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn;
  std::string err;
  // No material reader: materials are not used, and a missing .mtl file must
  // not matter. No triangulation: it would pick its own split of quads, and
  // the fan (0,k,k+1) is the documented rule.
  const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in,
                                   /*readMatFn=*/nullptr, /*triangulate=*/false,
                                   /*default_vcols_fallback=*/false);
  if (!ok || !err.empty()) fail(file, "tinyobjloader: " + first_line(err));
  // The pre-scan should have caught these; they are the warnings that mean the
  // geometry is wrong (the others are about texture coordinates and materials).
  for (std::string_view bad : {"Vertex indices out of bounds", "Degenerated face"}) {
    if (std::size_t at = warn.find(bad); at != std::string::npos) {
      fail(file, "tinyobjloader: " + first_line(std::string_view(warn).substr(at)));
    }
  }

  std::size_t faces = 0;
  std::size_t corners = 0;
  for (const tinyobj::shape_t& shape : shapes) {
    faces += shape.mesh.num_face_vertices.size();
    corners += shape.mesh.indices.size();
  }
  if (attrib.vertices.size() != 3 * scan.positions.size() || faces != scan.faces ||
      corners != scan.face_corners) {
    fail(file, fmt::format("tinyobjloader read {} vertices and {} faces, but the file has {} 'v' "
                           "lines and {} 'f' lines; the file has a construct this reader does not "
                           "expect, please report it with the file",
                           attrib.vertices.size() / 3, faces, scan.positions.size(), scan.faces));
  }

  ParsedMesh parsed;
  parsed.mesh.positions = std::move(scan.positions);
  parsed.vertex_origin = std::move(scan.vertex_lines);
  parsed.first_vertex_number = 1;
  parsed.mesh.triangles.reserve(corners - 2 * faces);
  const auto vertex_count = static_cast<int>(parsed.mesh.positions.size());
  for (const tinyobj::shape_t& shape : shapes) {
    const std::vector<tinyobj::index_t>& idx = shape.mesh.indices;
    std::size_t first = 0;
    for (unsigned char n : shape.mesh.num_face_vertices) {
      for (std::size_t k = first; k < first + n; ++k) {
        if (idx[k].vertex_index < 0 || idx[k].vertex_index >= vertex_count) {
          fail(file,
               fmt::format("tinyobjloader returned vertex index {} for a file with {} vertices",
                           idx[k].vertex_index, vertex_count));
        }
      }
      const auto v0 = static_cast<std::uint32_t>(idx[first].vertex_index);
      for (std::size_t k = 1; k + 1 < n; ++k) {
        parsed.mesh.triangles.emplace_back(
            v0, static_cast<std::uint32_t>(idx[first + k].vertex_index),
            static_cast<std::uint32_t>(idx[first + k + 1].vertex_index));
      }
      first += n;
    }
  }
  return parsed;
}

}  // namespace lmm::mesh_detail
