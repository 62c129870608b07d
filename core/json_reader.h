// Strict reading of JSON values for the scene file: every read names its JSON
// path (e.g. /objects/2/transform/0/scale) in the error, and an object reader
// reports any key it was not asked for, so that a typo never passes silently.
#pragma once
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace lmm {

using Json = nlohmann::json;

// Where a value sits: the file (for messages) and its JSON pointer.
struct JsonAt {
  const std::string* file;
  std::string path;  // "" is the document root
  JsonAt child(const std::string& key) const { return {file, path + "/" + key}; }
  JsonAt child(size_t index) const { return {file, path + "/" + std::to_string(index)}; }
  [[noreturn]] void fail(const std::string& what) const;
};

std::string json_type_name(const Json& v);
double read_number(const Json& v, const JsonAt& at);  // finite only
int read_int(const Json& v, const JsonAt& at);        // integral, fits int
bool read_bool(const Json& v, const JsonAt& at);
std::string read_string(const Json& v, const JsonAt& at);
// A string that names something (a module, a file): empty fails with
// "is empty; " + advice, since "" would read as the key left out.
std::string read_name(const Json& v, const JsonAt& at, const std::string& advice);
glm::dvec3 read_vec3(const Json& v, const JsonAt& at);  // [x,y,z]
glm::dvec3 read_rgb(const Json& v, const JsonAt& at);   // [r,g,b] or one number
const Json& read_array(const Json& v, const JsonAt& at);

// Reads the members of one JSON object; finish() fails on the first key that
// was never asked for, listing the keys that are allowed there.
class JsonObject {
 public:
  JsonObject(const Json& v, JsonAt at);
  const Json* find(const std::string& key);  // marks the key as known
  const Json& require(const std::string& key);
  JsonAt at(const std::string& key) const { return at_.child(key); }
  const JsonAt& where() const { return at_; }
  void finish() const;

 private:
  const Json& v_;
  JsonAt at_;
  std::vector<std::string> known_;
};

// Keys written with dots ("output.encoding") mean the nested form
// ({"output": {"encoding": ...}}); both spellings are accepted, a clash is an
// error. Applied recursively to every object.
void expand_dotted_keys(Json& v, const JsonAt& at);

}  // namespace lmm

namespace lmm {

// The byte offset of the first '[' or '{' nested deeper than kMaxJsonDepth
// (core/input_limits.h) in JSON text, or none: checked before parsing, so
// that no reader recurses without bound.
std::optional<size_t> json_too_deep(std::string_view text);

}  // namespace lmm
