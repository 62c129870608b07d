// Internal to the mesh readers (mesh_io.cpp, mesh_obj.cpp, mesh_off.cpp,
// mesh_ply.cpp): the per-format entry points, what they hand back to
// load_mesh for its final checks, and the text-scanning helpers they share.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/mesh_io.h"

namespace lmm::mesh_detail {

// A parsed mesh plus where each vertex came from, so that load_mesh can point
// at the offending vertex when its checks (finite coordinates) fail.
struct ParsedMesh {
  MeshData mesh;
  // Per vertex: its line (text formats) or the byte offset of its record
  // (binary PLY). Same length as mesh.positions.
  std::vector<std::uint64_t> vertex_origin;
  bool origin_is_byte_offset = false;
  // Vertex numbers in messages follow the format's own convention, so the
  // user can match them with the face indices in the file: OBJ counts from 1.
  std::uint32_t first_vertex_number = 0;
};

// `data` is the whole file; `file` is only used in messages. Each reader
// checks what it can locate best itself (syntax, face sizes, index ranges).
ParsedMesh parse_obj(const std::filesystem::path& file, std::string_view data);
ParsedMesh parse_off(const std::filesystem::path& file, std::string_view data);
ParsedMesh parse_ply(const std::filesystem::path& file, std::string_view data);

// Throw InputError as "PATH:LINE: what" and "PATH: what".
[[noreturn]] void fail_at_line(const std::filesystem::path& file, std::uint64_t line,
                               std::string_view what);
[[noreturn]] void fail(const std::filesystem::path& file, std::string_view what);

// Whole-token number parsing; false when the token is not entirely a number.
// Doubles accept a leading '+', "nan" and "inf"; values beyond the double
// range become +-inf (load_mesh then reports them as non-finite) and values
// below it become 0 or subnormal, as strtod does.
bool parse_double(std::string_view token, double& out);
bool parse_int(std::string_view token, std::int64_t& out);

// Quotes a token for a message, shortened so that a binary file opened as
// text does not flood the terminal.
std::string quoted(std::string_view token);

// Splits text into lines at "\n", "\r\n" or a lone "\r" (the same rule as
// tinyobjloader, so OBJ line numbers agree with its messages).
class LineReader {
 public:
  explicit LineReader(std::string_view text, std::uint64_t lines_before = 0)
      : rest_(text), line_(lines_before) {}

  bool next(std::string_view& line) {
    if (rest_.empty()) return false;
    // A hand-written scan: find_first_of calls memchr once per character.
    std::size_t end = 0;
    while (end < rest_.size() && rest_[end] != '\n' && rest_[end] != '\r') ++end;
    line = rest_.substr(0, end);
    std::size_t skip = 0;
    if (end < rest_.size())
      skip = (rest_[end] == '\r' && end + 1 < rest_.size() && rest_[end + 1] == '\n') ? 2 : 1;
    rest_.remove_prefix(end + skip);
    ++line_;
    return true;
  }
  // The number (from 1) of the line last returned by next().
  std::uint64_t number() const { return line_; }

 private:
  std::string_view rest_;
  std::uint64_t line_;
};

// Blank-separated tokens of one line.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : rest_(line) {}

  bool next(std::string_view& token) {
    std::size_t begin = 0;
    while (begin < rest_.size() && is_blank(rest_[begin])) ++begin;
    std::size_t end = begin;
    while (end < rest_.size() && !is_blank(rest_[end])) ++end;
    token = rest_.substr(begin, end - begin);
    rest_.remove_prefix(end);
    return !token.empty();
  }
  bool at_end() const {
    for (char c : rest_) {
      if (!is_blank(c)) return false;
    }
    return true;
  }

 private:
  static bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }
  std::string_view rest_;
};

// "1 vertex", "2 vertices": counts in messages come straight from the file.
inline std::string count_of(std::int64_t n, std::string_view one, std::string_view many) {
  return std::to_string(n) + " " + std::string(n == 1 ? one : many);
}

// Drops a '#' comment and everything after it.
inline std::string_view strip_comment(std::string_view line) {
  return line.substr(0, line.find('#'));
}

}  // namespace lmm::mesh_detail
