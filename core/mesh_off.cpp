// OFF (ascii, Geomview style): header `OFF` (or COFF/NOFF/STOFF and their
// combinations, whose extra per-vertex values are skipped), counts, one vertex
// per line, one face per line `n i0 ... i(n-1)` with optional colour values.
// Limits: binary OFF and the 4D/nD variants are rejected; '#' starts a comment.
#include <fmt/format.h>

#include <algorithm>
#include <string>

#include "core/mesh_io_detail.h"

namespace lmm::mesh_detail {
namespace {

struct Header {
  std::string keyword = "OFF";
  int min_vertex_values = 3;
  int max_vertex_values = 3;
};

// Returns false when `token` is not an OFF keyword at all.
bool parse_keyword(const std::filesystem::path& file, std::uint64_t line, std::string_view token,
                   Header& header) {
  if (token.size() < 3 || token.substr(token.size() - 3) != "OFF") return false;
  std::string_view prefix = token.substr(0, token.size() - 3);
  int extra = 0;
  bool colour = false;
  if (prefix.starts_with("ST")) {
    extra += 2;
    prefix.remove_prefix(2);
  }
  if (prefix.starts_with("C")) {
    colour = true;
    prefix.remove_prefix(1);
  }
  if (prefix.starts_with("N")) {
    extra += 3;
    prefix.remove_prefix(1);
  }
  if (prefix.starts_with("4") || prefix.starts_with("n")) {
    fail_at_line(file, line,
                 fmt::format("{} is a 4D or n-dimensional OFF file; only 3D OFF is supported",
                             quoted(token)));
  }
  if (!prefix.empty()) return false;
  header.keyword = std::string(token);
  // Vertex colours are RGB or RGBA.
  header.min_vertex_values = 3 + extra + (colour ? 3 : 0);
  header.max_vertex_values = 3 + extra + (colour ? 4 : 0);
  return true;
}

// The counts line; the edge count is read but not needed.
struct Counts {
  std::int64_t vertices = 0;
  std::int64_t faces = 0;
  std::uint64_t line = 0;
};

Counts parse_counts(const std::filesystem::path& file, std::uint64_t line, Tokens tokens) {
  Counts counts;
  counts.line = line;
  std::string_view token;
  std::int64_t values[3] = {0, 0, 0};
  int n = 0;
  while (tokens.next(token)) {
    if (n == 3 || !parse_int(token, values[n]) || values[n] < 0) {
      fail_at_line(file, line,
                   fmt::format("bad counts line at {}; expected 'vertices faces edges' as three "
                               "non-negative integers",
                               quoted(token)));
    }
    ++n;
  }
  if (n < 2) {
    fail_at_line(file, line,
                 "expected the counts line 'vertices faces edges' after the OFF header");
  }
  if (values[0] > std::int64_t{UINT32_MAX}) {
    fail_at_line(
        file, line,
        fmt::format("{} vertices is more than this reader supports (at most {} per mesh); split "
                    "the mesh into several objects",
                    values[0], UINT32_MAX));
  }
  counts.vertices = values[0];
  counts.faces = values[1];
  return counts;
}

// Next line with something on it besides blanks and comments.
bool next_content(LineReader& lines, Tokens& tokens) {
  std::string_view line;
  while (lines.next(line)) {
    tokens = Tokens(strip_comment(line));
    if (!tokens.at_end()) return true;
  }
  return false;
}

void read_vertex(const std::filesystem::path& file, std::uint64_t line, Tokens tokens,
                 const Header& header, ParsedMesh& out) {
  double xyz[3] = {0, 0, 0};
  int n = 0;
  std::string_view token;
  while (tokens.next(token)) {
    double value;
    if (!parse_double(token, value)) {
      fail_at_line(file, line,
                   fmt::format("{} is not a number (in vertex {})", quoted(token),
                               out.mesh.positions.size()));
    }
    if (n < 3) xyz[n] = value;
    ++n;
  }
  if (n < header.min_vertex_values || n > header.max_vertex_values) {
    const std::string expected =
        header.min_vertex_values == header.max_vertex_values
            ? fmt::format("{}", header.min_vertex_values)
            : fmt::format("{} or {}", header.min_vertex_values, header.max_vertex_values);
    fail_at_line(file, line,
                 fmt::format("vertex {} has {}, but {} vertex lines have {} (one vertex per line)",
                             out.mesh.positions.size(), count_of(n, "value", "values"),
                             header.keyword, expected));
  }
  out.mesh.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
  out.vertex_origin.push_back(line);
}

void read_face(const std::filesystem::path& file, std::uint64_t line, Tokens tokens,
               std::int64_t face, std::int64_t vertex_count, std::vector<std::uint32_t>& corners,
               MeshData& mesh) {
  std::string_view token;
  std::int64_t n = 0;
  tokens.next(token);
  if (!parse_int(token, n)) {
    fail_at_line(file, line,
                 fmt::format("{} is not a vertex count (face {}); a face line is 'n i0 i1 ...'",
                             quoted(token), face));
  }
  if (n < 3) {
    fail_at_line(file, line,
                 fmt::format("face {} has {}; a face needs at least 3", face,
                             count_of(n, "vertex", "vertices")));
  }
  corners.clear();
  for (std::int64_t k = 0; k < n; ++k) {
    std::int64_t index = 0;
    if (!tokens.next(token)) {
      fail_at_line(file, line,
                   fmt::format("face {} announces {} vertices but lists {}", face, n, k));
    }
    if (!parse_int(token, index)) {
      fail_at_line(file, line,
                   fmt::format("{} is not a vertex index (face {})", quoted(token), face));
    }
    if (index < 0) {
      fail_at_line(file, line,
                   fmt::format("face {} uses negative vertex index {}; OFF indices count from 0",
                               face, index));
    }
    if (index >= vertex_count) {
      fail_at_line(file, line,
                   fmt::format("face {} uses vertex {}, but the file has only {} (numbered from 0)",
                               face, index, count_of(vertex_count, "vertex", "vertices")));
    }
    corners.push_back(static_cast<std::uint32_t>(index));
  }
  // What follows the indices is an optional face colour, ignored; it still has
  // to be numeric so that a wrong vertex count does not go unnoticed.
  while (tokens.next(token)) {
    double ignored;
    if (!parse_double(token, ignored)) {
      fail_at_line(file, line,
                   fmt::format("{} after the {} indices of face {} is not a colour value",
                               quoted(token), n, face));
    }
  }
  for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
    mesh.triangles.emplace_back(corners[0], corners[k], corners[k + 1]);
  }
}

}  // namespace

ParsedMesh parse_off(const std::filesystem::path& file, std::string_view data) {
  LineReader lines(data);
  Tokens tokens{std::string_view{}};
  if (!next_content(lines, tokens)) fail(file, "empty file; an OFF file starts with 'OFF'");

  Header header;
  Tokens counts_tokens = tokens;
  std::string_view first;
  counts_tokens.next(first);
  std::int64_t ignored;
  if (parse_int(first, ignored)) {
    // The header keyword is optional; this line already holds the counts.
    counts_tokens = tokens;
  } else {
    if (!parse_keyword(file, lines.number(), first, header)) {
      fail_at_line(file, lines.number(),
                   fmt::format("not an OFF file: expected 'OFF' on the first line, found {}",
                               quoted(first)));
    }
    std::string_view after;
    if (Tokens peek = counts_tokens; peek.next(after) && after == "BINARY") {
      fail_at_line(file, lines.number(),
                   "binary OFF is not supported; convert the file to ascii OFF or to PLY");
    }
    // Some writers put the counts on the header line.
    if (counts_tokens.at_end() && !next_content(lines, counts_tokens)) {
      fail(file, "file ends after the OFF header; expected the counts line 'vertices faces edges'");
    }
  }
  const Counts counts = parse_counts(file, lines.number(), counts_tokens);

  ParsedMesh out;
  // Bounded by what the file can hold ("0 0 0\n"), so that a garbled count
  // is reported as a truncated file instead of exhausting memory.
  out.mesh.positions.reserve(
      static_cast<std::size_t>(std::min<std::int64_t>(counts.vertices, data.size() / 6)));
  out.vertex_origin.reserve(out.mesh.positions.capacity());
  for (std::int64_t v = 0; v < counts.vertices; ++v) {
    if (!next_content(lines, tokens)) {
      fail_at_line(file, lines.number(),
                   fmt::format("file ends after {} of the {} vertices announced on line {}", v,
                               counts.vertices, counts.line));
    }
    read_vertex(file, lines.number(), tokens, header, out);
  }
  std::vector<std::uint32_t> corners;
  for (std::int64_t f = 0; f < counts.faces; ++f) {
    if (!next_content(lines, tokens)) {
      fail_at_line(file, lines.number(),
                   fmt::format("file ends after {} of the {} faces announced on line {}", f,
                               counts.faces, counts.line));
    }
    read_face(file, lines.number(), tokens, f, counts.vertices, corners, out.mesh);
  }
  // Anything after the announced faces means the counts are not the file's:
  // faces beyond them were dropped without a word.
  if (next_content(lines, tokens))
    fail_at_line(file, lines.number(),
                 fmt::format("more data after the {} vertices and {} faces announced on line {}; "
                             "make the header's counts match the file",
                             counts.vertices, counts.faces, counts.line));
  return out;
}

}  // namespace lmm::mesh_detail
