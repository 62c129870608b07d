// Strict JSON value readers with JSON-path error messages (see json_reader.h).
#include "core/json_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/input_limits.h"

namespace lmm {

void JsonAt::fail(const std::string& what) const {
  throw InputError(fmt::format("{}: {}: {}", *file, path.empty() ? "/" : path, what));
}

std::string json_type_name(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::string:
      return "a string";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::object:
      return "an object";
    default:
      return "a number";
  }
}

double read_number(const Json& v, const JsonAt& at) {
  if (!v.is_number()) at.fail("expected a number, got " + json_type_name(v));
  double d = v.get<double>();
  if (!std::isfinite(d))
    at.fail("the number is not finite (NaN, or beyond 1.8e308); give a finite value");
  return d;
}

int read_int(const Json& v, const JsonAt& at) {
  double d = read_number(v, at);
  if (d != std::floor(d)) at.fail(fmt::format("expected an integer, got {}", d));
  if (d < std::numeric_limits<int>::min() || d > std::numeric_limits<int>::max())
    at.fail(fmt::format("integer {} is out of range (at most {} in magnitude)", d,
                        std::numeric_limits<int>::max()));
  return int(d);
}

bool read_bool(const Json& v, const JsonAt& at) {
  if (!v.is_boolean()) at.fail("expected true or false, got " + json_type_name(v));
  return v.get<bool>();
}

std::string read_string(const Json& v, const JsonAt& at) {
  if (!v.is_string()) at.fail("expected a string, got " + json_type_name(v));
  return v.get<std::string>();
}

std::string read_name(const Json& v, const JsonAt& at, const std::string& advice) {
  std::string s = read_string(v, at);
  if (s.empty()) at.fail("is empty; " + advice);
  return s;
}

const Json& read_array(const Json& v, const JsonAt& at) {
  if (!v.is_array()) at.fail("expected an array, got " + json_type_name(v));
  return v;
}

glm::dvec3 read_vec3(const Json& v, const JsonAt& at) {
  if (!v.is_array() || v.size() != 3)
    at.fail("expected an array of 3 numbers [x, y, z], got " +
            (v.is_array() ? fmt::format("an array of {}", v.size()) : json_type_name(v)));
  return {read_number(v[0], at.child(0)), read_number(v[1], at.child(1)),
          read_number(v[2], at.child(2))};
}

glm::dvec3 read_rgb(const Json& v, const JsonAt& at) {
  if (v.is_number()) {
    double x = read_number(v, at);
    return {x, x, x};
  }
  if (!v.is_array() || v.size() != 3)
    at.fail("expected a colour: one number or [r, g, b], got " + json_type_name(v));
  return read_vec3(v, at);
}

JsonObject::JsonObject(const Json& v, JsonAt at) : v_(v), at_(std::move(at)) {
  if (!v.is_object()) at_.fail("expected an object, got " + json_type_name(v));
}

const Json* JsonObject::find(const std::string& key) {
  known_.push_back(key);
  auto it = v_.find(key);
  return it == v_.end() ? nullptr : &*it;
}

const Json& JsonObject::require(const std::string& key) {
  const Json* v = find(key);
  if (!v) at_.fail(fmt::format("missing required key \"{}\"", key));
  return *v;
}

void JsonObject::finish() const {
  for (auto it = v_.begin(); it != v_.end(); ++it) {
    if (std::find(known_.begin(), known_.end(), it.key()) == known_.end()) {
      std::vector<std::string> sorted = known_;
      std::sort(sorted.begin(), sorted.end());
      at_.child(it.key()).fail(
          fmt::format("unknown key (allowed here: {})", fmt::join(sorted, ", ")));
    }
  }
}

namespace {

// keys_are_names: the object's keys are names that may hold dots (the
// scene's `materials`: "Material.001" is Blender's and glTF exporters' usual
// name). There a key whose value is an object is a name, kept whole; any
// other dotted key is a name and one property, split at its last dot
// ("Material.001.kd", or "red.kd" from a top-level "materials.red.kd").
void expand_dotted(Json& v, const JsonAt& at, int depth, bool keys_are_names = false) {
  // A dotted key adds one level per dot, past the text's own nesting bound.
  if (depth > kMaxJsonDepth && (v.is_array() || v.is_object()))
    at.fail(fmt::format(
        "arrays and objects nested more than {} deep (a dot in a key counts as a level); a "
        "scene needs about 6",
        kMaxJsonDepth));
  if (v.is_array()) {
    for (size_t i = 0; i < v.size(); ++i) expand_dotted(v[i], at.child(i), depth + 1);
    return;
  }
  if (!v.is_object()) return;
  std::vector<std::string> dotted;
  for (auto it = v.begin(); it != v.end(); ++it)
    if (it.key().find('.') != std::string::npos && !(keys_are_names && it->is_object()))
      dotted.push_back(it.key());
  for (const std::string& key : dotted) {
    const size_t dot = keys_are_names ? key.rfind('.') : key.find('.');
    std::string head = key.substr(0, dot), rest = key.substr(dot + 1);
    if (head.empty() || rest.empty())
      at.child(key).fail(
          "malformed dotted key: each dot needs a key name on both sides, e.g. \"render.method\"");
    Json value = std::move(v[key]);
    v.erase(key);
    Json& parent = v[head];
    if (parent.is_null()) parent = Json::object();
    if (!parent.is_object())
      at.child(head).fail(
          fmt::format("\"{}\" is given both as a value and through \"{}\"", head, key));
    if (parent.contains(rest))
      at.child(key).fail(fmt::format("given twice: as \"{}\" and inside \"{}\"", key, head));
    parent[rest] = std::move(value);
  }
  for (auto it = v.begin(); it != v.end(); ++it)
    expand_dotted(*it, at.child(it.key()), depth + 1, depth == 1 && it.key() == "materials");
}

}  // namespace

void expand_dotted_keys(Json& v, const JsonAt& at) {
  expand_dotted(v, at, 1);
}

std::optional<size_t> json_too_deep(std::string_view text) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return i;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return std::nullopt;
}

}  // namespace lmm
