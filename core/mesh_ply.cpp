// PLY 1.0: ascii, binary_little_endian and binary_big_endian, any element and
// property layout. Uses `x,y,z` of element `vertex` and the list `vertex_indices`
// (or `vertex_index`) of element `face`; everything else is skipped. A header
// line that is not a PLY keyword is read as a comment before the first
// `element` line (with a note), an error after it.
// Limits: ascii data must hold one element per line; triangle strips are rejected.
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh_io_detail.h"

namespace lmm::mesh_detail {
namespace {

using Path = std::filesystem::path;

enum class Scalar : std::uint8_t { i8, u8, i16, u16, i32, u32, f32, f64 };

struct ScalarName {
  std::string_view name;
  Scalar type;
};
constexpr ScalarName kScalarNames[] = {
    {"char", Scalar::i8},     {"int8", Scalar::i8},     {"uchar", Scalar::u8},
    {"uint8", Scalar::u8},    {"short", Scalar::i16},   {"int16", Scalar::i16},
    {"ushort", Scalar::u16},  {"uint16", Scalar::u16},  {"int", Scalar::i32},
    {"int32", Scalar::i32},   {"uint", Scalar::u32},    {"uint32", Scalar::u32},
    {"float", Scalar::f32},   {"float32", Scalar::f32}, {"double", Scalar::f64},
    {"float64", Scalar::f64},
};

std::optional<Scalar> scalar_named(std::string_view name) {
  for (const ScalarName& s : kScalarNames) {
    if (s.name == name) return s.type;
  }
  return std::nullopt;
}

std::size_t size_of(Scalar t) {
  switch (t) {
    case Scalar::i8:
    case Scalar::u8:
      return 1;
    case Scalar::i16:
    case Scalar::u16:
      return 2;
    case Scalar::i32:
    case Scalar::u32:
    case Scalar::f32:
      return 4;
    case Scalar::f64:
      return 8;
  }
  return 1;
}

bool is_integer(Scalar t) {
  return t != Scalar::f32 && t != Scalar::f64;
}

// What a property is used for; everything but these is skipped.
enum class Role : std::uint8_t { skip, x, y, z, indices };

struct Property {
  std::string name;
  Scalar type = Scalar::f32;  // of the value, or of the list items
  bool is_list = false;
  Scalar count_type = Scalar::u8;
  Role role = Role::skip;
};

enum class Kind : std::uint8_t { other, vertex, face };

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::uint64_t line = 0;  // of its `element` header line
  Kind kind = Kind::other;
  std::vector<Property> properties;
};

enum class Format : std::uint8_t { ascii, binary_le, binary_be };

struct Header {
  Format format = Format::ascii;
  std::vector<Element> elements;
  std::size_t data_offset = 0;  // first byte after the end_header line
  std::uint64_t lines = 0;      // header lines, so ascii data lines keep their file numbers
  std::uint64_t vertex_count = 0;
  std::vector<std::string> notes;  // what was read leniently, said once
  // The first header line read as a comment (0: none) and its first word: when
  // the header then lacks its vertex element, that line was a typo of one.
  std::uint64_t free_text_line = 0;
  std::string free_text_word;
};

[[noreturn]] void fail_unknown_header_line(const Path& file, std::uint64_t line,
                                           std::string_view keyword) {
  fail_at_line(file, line,
               fmt::format("unknown PLY header line starting with {}; a header line is one of "
                           "format, element, property, comment, obj_info or end_header",
                           quoted(keyword)));
}

// --- header ---------------------------------------------------------------

void parse_property(const Path& file, std::uint64_t line, Tokens tokens, Element& element) {
  std::string_view a, b, c, extra;
  tokens.next(a);
  Property p;
  if (a == "list") {
    if (!tokens.next(a) || !tokens.next(b) || !tokens.next(c) || tokens.next(extra)) {
      fail_at_line(file, line, "expected 'property list COUNT_TYPE ITEM_TYPE NAME'");
    }
    auto count_type = scalar_named(a);
    auto item_type = scalar_named(b);
    if (!count_type || !item_type) {
      fail_at_line(file, line,
                   fmt::format("unknown property type {}; use char, uchar, short, ushort, "
                               "int, uint, float or double",
                               quoted(count_type ? b : a)));
    }
    if (!is_integer(*count_type)) {
      fail_at_line(file, line,
                   fmt::format("list length type {} must be an integer type", quoted(a)));
    }
    p.is_list = true;
    p.count_type = *count_type;
    p.type = *item_type;
    p.name = std::string(c);
  } else {
    if (!tokens.next(b) || tokens.next(extra))
      fail_at_line(file, line, "expected 'property TYPE NAME'");
    auto type = scalar_named(a);
    if (!type) {
      fail_at_line(file, line,
                   fmt::format("unknown property type {}; use char, uchar, short, ushort, "
                               "int, uint, float or double",
                               quoted(a)));
    }
    p.type = *type;
    p.name = std::string(b);
  }
  element.properties.push_back(std::move(p));
}

// Finds the used properties of `vertex` and `face` and checks their types.
void assign_roles(const Path& file, Header& header) {
  bool have_vertex = false;
  bool have_face = false;
  bool have_strips = false;
  const Element* vertex_element = nullptr;
  for (Element& e : header.elements) {
    if (e.name == "vertex" && !have_vertex) {
      have_vertex = true;
      e.kind = Kind::vertex;
      header.vertex_count = e.count;
      for (const auto& wanted : {std::pair{Role::x, "x"}, {Role::y, "y"}, {Role::z, "z"}}) {
        const Role role = wanted.first;
        const std::string_view name = wanted.second;
        auto it = std::find_if(e.properties.begin(), e.properties.end(),
                               [name](const Property& p) { return p.name == name; });
        if (it == e.properties.end()) {
          fail_at_line(file, e.line, fmt::format("element 'vertex' has no property '{}'", name));
        }
        if (it->is_list) {
          fail_at_line(file, e.line,
                       fmt::format("vertex property '{}' is a list; it must be a number", name));
        }
        it->role = role;
      }
      vertex_element = &e;
    } else if (e.name == "face" && !have_face) {
      have_face = true;
      e.kind = Kind::face;
      auto it = std::find_if(e.properties.begin(), e.properties.end(), [](const Property& p) {
        return p.name == "vertex_indices" || p.name == "vertex_index";
      });
      if (it == e.properties.end() || !it->is_list) {
        fail_at_line(file, e.line,
                     "element 'face' has no list property 'vertex_indices' (or 'vertex_index')");
      }
      if (!is_integer(it->type)) {
        fail_at_line(file, e.line,
                     fmt::format("face property '{}' holds floating-point values; vertex "
                                 "indices must be an integer type",
                                 it->name));
      }
      it->role = Role::indices;
    } else if (e.name == "tristrips") {
      have_strips = true;
    }
  }
  if (!have_vertex) {
    if (header.free_text_line)
      fail_unknown_header_line(file, header.free_text_line, header.free_text_word);
    fail(file, "the PLY header declares no 'vertex' element");
  }
  if (!have_face) {
    // issue623.ply (from Assimp's test models): the face list was declared
    // under 'vertex' and the 'face' element is missing, so no faces exist; the
    // vertex lines hold no list either. Said as such, not as a short line.
    for (const Property& p : vertex_element->properties)
      if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
        fail_at_line(file, vertex_element->line,
                     fmt::format("the face list '{}' is declared as a property of element "
                                 "'vertex', and the header has no 'face' element: the file "
                                 "holds {} and no faces (other readers load it as a point "
                                 "cloud); export the mesh again with 'element face N'",
                                 p.name,
                                 count_of(static_cast<std::int64_t>(vertex_element->count),
                                          "vertex", "vertices")));
  }
  if (!have_face && have_strips) {
    fail(file,
         "triangle strips (element 'tristrips') are not supported; export the mesh with a "
         "'face' element");
  }
  if (header.vertex_count > UINT32_MAX) {
    fail(file, fmt::format("{} vertices is more than this reader supports (at most {} per mesh); "
                           "split the mesh into several objects",
                           header.vertex_count, UINT32_MAX));
  }
}

Header parse_header(const Path& file, std::string_view data) {
  Header header;
  bool have_format = false;
  std::size_t pos = 0;
  for (std::uint64_t line_no = 1;; ++line_no) {
    const std::size_t nl = data.find('\n', pos);
    if (nl == std::string_view::npos) {
      fail(file, line_no == 1 ? "not a PLY file: the first line must be 'ply'"
                              : "the PLY header has no 'end_header' line; the file is truncated");
    }
    std::string_view line = data.substr(pos, nl - pos);
    if (line.ends_with('\r')) line.remove_suffix(1);
    pos = nl + 1;

    if (line_no == 1) {
      std::string_view magic;
      Tokens tokens(line);
      if (!tokens.next(magic) || magic != "ply" || !tokens.at_end()) {
        fail(file, "not a PLY file: the first line must be 'ply'");
      }
      continue;
    }
    Tokens tokens(line);
    std::string_view keyword;
    if (!tokens.next(keyword) || keyword == "comment" || keyword == "obj_info") continue;

    if (keyword == "end_header") {
      if (!have_format)
        fail_at_line(file, line_no,
                     "the PLY header has no 'format' line; add 'format ascii 1.0' (or "
                     "binary_little_endian / binary_big_endian) after 'ply'");
      header.data_offset = pos;
      header.lines = line_no;
      assign_roles(file, header);
      return header;
    }
    if (keyword == "format") {
      std::string_view name, version, extra;
      double v = 0;
      if (!tokens.next(name) || !tokens.next(version) || tokens.next(extra) ||
          !parse_double(version, v) || v != 1.0) {
        fail_at_line(file, line_no,
                     "expected 'format ascii 1.0' (or binary_little_endian or "
                     "binary_big_endian)");
      }
      if (name == "ascii") {
        header.format = Format::ascii;
      } else if (name == "binary_little_endian") {
        header.format = Format::binary_le;
      } else if (name == "binary_big_endian") {
        header.format = Format::binary_be;
      } else {
        fail_at_line(file, line_no,
                     fmt::format("unknown PLY format {}; expected ascii, "
                                 "binary_little_endian or binary_big_endian",
                                 quoted(name)));
      }
      have_format = true;
    } else if (keyword == "element") {
      std::string_view name, count, extra;
      std::int64_t n = 0;
      if (!tokens.next(name) || !tokens.next(count) || tokens.next(extra) || !parse_int(count, n) ||
          n < 0) {
        fail_at_line(file, line_no, "expected 'element NAME COUNT' with a non-negative COUNT");
      }
      header.elements.push_back(
          {std::string(name), static_cast<std::uint64_t>(n), line_no, Kind::other, {}});
    } else if (keyword == "property") {
      if (header.elements.empty())
        fail_at_line(file, line_no,
                     "'property' before any 'element' line; declare the element (e.g. "
                     "'element vertex 8') first");
      parse_property(file, line_no, tokens, header.elements.back());
    } else if (header.elements.empty()) {
      // Before the first element nothing can be misread by skipping a line:
      // Blender 2.47 wrote its "Created by Blender3D ..." line there without
      // 'comment'. A typo further down still fails (it would shift the data),
      // and so does one here if the header then has no vertex element.
      if (!header.free_text_line) {
        header.free_text_line = line_no;
        header.free_text_word = std::string(keyword);
      }
      header.notes.push_back(
          fmt::format("header line {} starts with {}, not a PLY keyword; read as a comment",
                      line_no, quoted(keyword)));
    } else {
      fail_unknown_header_line(file, line_no, keyword);
    }
  }
}

// --- shared by both data readers ------------------------------------------

// Builds the fan (0,k,k+1) as the corners arrive.
class FanBuilder {
 public:
  explicit FanBuilder(std::vector<glm::u32vec3>& out) : out_(out) {}
  void start() { corners_ = 0; }
  void add(std::uint32_t v) {
    if (corners_ == 0) {
      first_ = v;
    } else if (corners_ >= 2) {
      out_.emplace_back(first_, previous_, v);
    }
    previous_ = v;
    ++corners_;
  }

 private:
  std::vector<glm::u32vec3>& out_;
  std::uint32_t first_ = 0;
  std::uint32_t previous_ = 0;
  std::size_t corners_ = 0;
};

// How many records of `e` to reserve: its count, but never more than the
// rest of the file can hold, so a garbled count cannot exhaust memory before
// the truncation is noticed. An ascii value takes at least 2 bytes ("0 ").
std::size_t safe_reserve(const Element& e, std::size_t bytes_left, bool binary) {
  std::size_t min_bytes = 0;
  for (const Property& p : e.properties) {
    min_bytes += binary ? size_of(p.is_list ? p.count_type : p.type) : 2;
  }
  return static_cast<std::size_t>(std::min<std::uint64_t>(e.count, bytes_left / min_bytes));
}

// --- binary ---------------------------------------------------------------

template <class T>
T load(const char* p, bool swap) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (swap) std::reverse(bytes, bytes + sizeof(T));
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

double load_double(const char* p, Scalar t, bool swap) {
  switch (t) {
    case Scalar::i8:
      return load<std::int8_t>(p, swap);
    case Scalar::u8:
      return load<std::uint8_t>(p, swap);
    case Scalar::i16:
      return load<std::int16_t>(p, swap);
    case Scalar::u16:
      return load<std::uint16_t>(p, swap);
    case Scalar::i32:
      return load<std::int32_t>(p, swap);
    case Scalar::u32:
      return load<std::uint32_t>(p, swap);
    case Scalar::f32:
      return load<float>(p, swap);
    case Scalar::f64:
      return load<double>(p, swap);
  }
  return 0;
}

// Only for integer types (the header check ensures it).
std::int64_t load_int(const char* p, Scalar t, bool swap) {
  switch (t) {
    case Scalar::i8:
      return load<std::int8_t>(p, swap);
    case Scalar::u8:
      return load<std::uint8_t>(p, swap);
    case Scalar::i16:
      return load<std::int16_t>(p, swap);
    case Scalar::u16:
      return load<std::uint16_t>(p, swap);
    case Scalar::i32:
      return load<std::int32_t>(p, swap);
    case Scalar::u32:
      return load<std::uint32_t>(p, swap);
    case Scalar::f32:
    case Scalar::f64:
      break;
  }
  return 0;
}

class BinaryReader {
 public:
  BinaryReader(const Path& file, std::string_view data, const Header& header, ParsedMesh& out)
      : file_(file),
        data_(data),
        header_(header),
        out_(out),
        fan_(out.mesh.triangles),
        swap_((header.format == Format::binary_be) != (std::endian::native == std::endian::big)),
        pos_(header.data_offset) {}

  void read() {
    out_.origin_is_byte_offset = true;
    for (const Element& e : header_.elements) {
      if (e.properties.empty()) continue;
      if (e.kind == Kind::vertex) {
        out_.mesh.positions.reserve(safe_reserve(e, data_.size() - pos_, true));
        out_.vertex_origin.reserve(out_.mesh.positions.capacity());
      } else if (e.kind == Kind::face) {
        out_.mesh.triangles.reserve(safe_reserve(e, data_.size() - pos_, true));
      }
      for (std::uint64_t i = 0; i < e.count; ++i) read_record(e, i);
    }
  }

 private:
  std::string where(const Element& e, std::uint64_t i, std::size_t start) const {
    return fmt::format("{} {} (byte {})", e.name, i, start);
  }

  // Makes sure `bytes` more bytes are there; `items` allows a list length
  // read from the file without overflowing the product.
  void need(const Element& e, std::uint64_t i, std::size_t start, const Property& p,
            std::uint64_t items, std::size_t item_size) {
    const std::size_t left = data_.size() - pos_;
    if (items <= left / item_size) return;
    fail(file_,
         fmt::format("{}: truncated binary data: the file ends at byte {}, inside property '{}' "
                     "of this {} (the header, line {}, announces {}); the file is incomplete, "
                     "export it again",
                     where(e, i, start), data_.size(), p.name, e.name, e.line, e.count));
  }

  void read_record(const Element& e, std::uint64_t i) {
    const std::size_t start = pos_;
    glm::dvec3 xyz(0.0);
    for (const Property& p : e.properties) {
      const std::size_t size = size_of(p.type);
      if (!p.is_list) {
        need(e, i, start, p, 1, size);
        switch (p.role) {
          case Role::x:
            xyz.x = load_double(data_.data() + pos_, p.type, swap_);
            break;
          case Role::y:
            xyz.y = load_double(data_.data() + pos_, p.type, swap_);
            break;
          case Role::z:
            xyz.z = load_double(data_.data() + pos_, p.type, swap_);
            break;
          default:
            break;
        }
        pos_ += size;
        continue;
      }
      need(e, i, start, p, 1, size_of(p.count_type));
      const std::int64_t n = load_int(data_.data() + pos_, p.count_type, swap_);
      pos_ += size_of(p.count_type);
      if (n < 0)
        fail(file_,
             fmt::format("{}: negative list length {} for '{}'", where(e, i, start), n, p.name));
      need(e, i, start, p, static_cast<std::uint64_t>(n), size);
      if (p.role == Role::indices) {
        // Messages are only formatted on failure: this loop runs per corner.
        if (n < 3)
          fail(file_, fmt::format("{}: {}; a face needs at least 3", where(e, i, start),
                                  count_of(n, "vertex", "vertices")));
        fan_.start();
        for (std::int64_t k = 0; k < n; ++k) {
          const std::int64_t index = load_int(data_.data() + pos_ + k * size, p.type, swap_);
          if (index < 0) {
            fail(file_, fmt::format("{}: negative vertex index {}", where(e, i, start), index));
          }
          if (static_cast<std::uint64_t>(index) >= header_.vertex_count) {
            fail(file_,
                 fmt::format("{}: uses vertex {}, but the file has only {} (numbered from 0)",
                             where(e, i, start), index,
                             count_of(static_cast<std::int64_t>(header_.vertex_count), "vertex",
                                      "vertices")));
          }
          fan_.add(static_cast<std::uint32_t>(index));
        }
      }
      pos_ += static_cast<std::size_t>(n) * size;
    }
    if (e.kind == Kind::vertex) {
      out_.mesh.positions.push_back(xyz);
      out_.vertex_origin.push_back(start);
    }
  }

  const Path& file_;
  std::string_view data_;
  const Header& header_;
  ParsedMesh& out_;
  FanBuilder fan_;
  bool swap_;
  std::size_t pos_;
};

// --- ascii ----------------------------------------------------------------

class AsciiReader {
 public:
  AsciiReader(const Path& file, std::string_view data, const Header& header, ParsedMesh& out)
      : file_(file),
        header_(header),
        out_(out),
        fan_(out.mesh.triangles),
        lines_(data.substr(header.data_offset), header.lines),
        bytes_(data.size()) {}

  void read() {
    for (const Element& e : header_.elements) {
      if (e.properties.empty()) continue;
      if (e.kind == Kind::vertex) {
        out_.mesh.positions.reserve(safe_reserve(e, bytes_, false));
        out_.vertex_origin.reserve(out_.mesh.positions.capacity());
      } else if (e.kind == Kind::face) {
        out_.mesh.triangles.reserve(safe_reserve(e, bytes_, false));
      }
      for (std::uint64_t i = 0; i < e.count; ++i) read_line(e, i);
    }
    // Data after the announced elements means the counts are not the
    // file's: the elements beyond them were dropped without a word.
    for (std::string_view line; lines_.next(line);)
      if (!Tokens(line).at_end())
        fail_at_line(file_, lines_.number(),
                     "more data after the elements the header announces; make the header's "
                     "element counts match the file");
  }

 private:
  [[noreturn]] void fail_here(const Element& e, std::uint64_t i, std::string_view what) const {
    fail_at_line(file_, lines_.number(), fmt::format("{} {}: {}", e.name, i, what));
  }

  std::string_view token(const Element& e, std::uint64_t i, Tokens& tokens,
                         const Property& p) const {
    std::string_view t;
    if (!tokens.next(t)) {
      fail_here(e, i,
                fmt::format("the line ends before property '{}'; ascii PLY needs one {} per line "
                            "with all the properties of the header",
                            p.name, e.name));
    }
    return t;
  }

  double number(const Element& e, std::uint64_t i, std::string_view t, const Property& p) const {
    double v = 0;
    if (!parse_double(t, v))
      fail_here(e, i, fmt::format("{} is not a number (property '{}')", quoted(t), p.name));
    return v;
  }

  std::int64_t integer(const Element& e, std::uint64_t i, std::string_view t,
                       const Property& p) const {
    std::int64_t v = 0;
    if (!parse_int(t, v))
      fail_here(e, i, fmt::format("{} is not an integer (property '{}')", quoted(t), p.name));
    return v;
  }

  void read_line(const Element& e, std::uint64_t i) {
    std::string_view line;
    do {
      if (!lines_.next(line)) {
        fail_at_line(
            file_, lines_.number(),
            fmt::format("file ends after {} of the {} '{}' elements announced on header line {}", i,
                        e.count, e.name, e.line));
      }
    } while (Tokens(line).at_end());

    Tokens tokens(line);
    glm::dvec3 xyz(0.0);
    for (const Property& p : e.properties) {
      if (!p.is_list) {
        const double v = number(e, i, token(e, i, tokens, p), p);
        if (p.role == Role::x) xyz.x = v;
        if (p.role == Role::y) xyz.y = v;
        if (p.role == Role::z) xyz.z = v;
        continue;
      }
      const std::int64_t n = integer(e, i, token(e, i, tokens, p), p);
      if (n < 0) fail_here(e, i, fmt::format("negative list length {} for '{}'", n, p.name));
      if (p.role == Role::indices) {
        if (n < 3)
          fail_here(e, i,
                    fmt::format("{}; a face needs at least 3", count_of(n, "vertex", "vertices")));
        fan_.start();
        for (std::int64_t k = 0; k < n; ++k) {
          const std::int64_t index = integer(e, i, token(e, i, tokens, p), p);
          if (index < 0) fail_here(e, i, fmt::format("negative vertex index {}", index));
          if (static_cast<std::uint64_t>(index) >= header_.vertex_count) {
            fail_here(
                e, i,
                fmt::format("uses vertex {}, but the file has only {} (numbered from 0)", index,
                            count_of(static_cast<std::int64_t>(header_.vertex_count), "vertex",
                                     "vertices")));
          }
          fan_.add(static_cast<std::uint32_t>(index));
        }
      } else {
        for (std::int64_t k = 0; k < n; ++k) number(e, i, token(e, i, tokens, p), p);
      }
    }
    std::string_view extra;
    if (tokens.next(extra)) {
      fail_here(e, i,
                fmt::format("unexpected {} after the {} properties the header declares; ascii PLY "
                            "needs one {} per line",
                            quoted(extra), e.properties.size(), e.name));
    }
    if (e.kind == Kind::vertex) {
      out_.mesh.positions.push_back(xyz);
      out_.vertex_origin.push_back(lines_.number());
    }
  }

  const Path& file_;
  const Header& header_;
  ParsedMesh& out_;
  FanBuilder fan_;
  LineReader lines_;
  std::size_t bytes_;
};

}  // namespace

ParsedMesh parse_ply(const Path& file, std::string_view data) {
  const Header header = parse_header(file, data);
  ParsedMesh out;
  out.mesh.notes = header.notes;
  if (header.format == Format::ascii) {
    AsciiReader(file, data, header, out).read();
  } else {
    BinaryReader(file, data, header, out).read();
  }
  return out;
}

}  // namespace lmm::mesh_detail
