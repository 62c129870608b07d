// Scene transforms (see transform.h).
#include "core/transform.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <glm/common.hpp>
#include <limits>

namespace lmm {

namespace {

// sin and cos of an angle in degrees, exact at multiples of 90.
void sincos_deg(double deg, double& s, double& c) {
  double q = deg / 90.0;
  if (q == std::floor(q)) {
    static const double S[4] = {0, 1, 0, -1}, C[4] = {1, 0, -1, 0};
    long k = long(std::fmod(q, 4.0));
    if (k < 0) k += 4;
    s = S[k], c = C[k];
    return;
  }
  double r = deg * (M_PI / 180.0);
  s = std::sin(r), c = std::cos(r);
}

}  // namespace

glm::dvec3 rotate_xyz_deg(glm::dvec3 p, glm::dvec3 deg) {
  double s, c;
  sincos_deg(deg.x, s, c);
  p = {p.x, c * p.y - s * p.z, s * p.y + c * p.z};
  sincos_deg(deg.y, s, c);
  p = {c * p.x + s * p.z, p.y, -s * p.x + c * p.z};
  sincos_deg(deg.z, s, c);
  p = {c * p.x - s * p.y, s * p.x + c * p.y, p.z};
  return p;
}

std::vector<TransformOp> read_transform(const Json& v, const JsonAt& at) {
  read_array(v, at);
  std::vector<TransformOp> ops;
  for (size_t i = 0; i < v.size(); ++i) {
    JsonAt ai = at.child(i);
    if (!v[i].is_object() || v[i].size() != 1)
      ai.fail(
          "each transform step is an object with exactly one key: scale, rotate_deg, "
          "translate or fit");
    const std::string key = v[i].begin().key();
    const Json& arg = v[i].begin().value();
    JsonAt aa = ai.child(key);
    TransformOp op;
    op.kind = TransformOp::Scale;
    if (key == "scale") {
      op.v = arg.is_number() ? glm::dvec3(read_number(arg, aa)) : read_vec3(arg, aa);
      for (int k = 0; k < 3; ++k)
        if (op.v[k] == 0) aa.fail("a scale factor of 0 flattens the object; use a non-zero factor");
    } else if (key == "rotate_deg") {
      op.kind = TransformOp::Rotate;
      op.v = read_vec3(arg, aa);
    } else if (key == "translate") {
      op.kind = TransformOp::Translate;
      op.v = read_vec3(arg, aa);
    } else if (key == "fit") {
      op.kind = TransformOp::Fit;
      JsonObject f(arg, aa);
      const Json* h = f.find("height");
      const Json* s = f.find("size");
      if (bool(h) == bool(s)) aa.fail("fit takes exactly one of \"height\" or \"size\"");
      if (h) op.fit_height = read_number(*h, f.at("height"));
      if (s) op.fit_size = read_number(*s, f.at("size"));
      if (!(op.fit_height.value_or(op.fit_size.value_or(0)) > 0))
        aa.fail("the fit height or size must be > 0");
      op.base_center = read_vec3(f.require("base_center"), f.at("base_center"));
      f.finish();
    } else {
      ai.child(key).fail("unknown transform; use scale, rotate_deg, translate or fit");
    }
    ops.push_back(op);
  }
  return ops;
}

void apply_transform(const std::vector<TransformOp>& ops, std::vector<glm::dvec3>& pos,
                     const JsonAt& at) {
  for (size_t i = 0; i < ops.size(); ++i) {
    const TransformOp& op = ops[i];
    switch (op.kind) {
      case TransformOp::Scale:
        for (auto& p : pos) p *= op.v;
        break;
      case TransformOp::Rotate:
        for (auto& p : pos) p = rotate_xyz_deg(p, op.v);
        break;
      case TransformOp::Translate:
        for (auto& p : pos) p += op.v;
        break;
      case TransformOp::Fit: {
        glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
        for (const auto& p : pos) lo = glm::min(lo, p), hi = glm::max(hi, p);
        glm::dvec3 ext = hi - lo;
        double extent = op.fit_height ? ext.y : std::max({ext.x, ext.y, ext.z});
        if (!(extent > 0))
          at.child(i).fail(fmt::format("cannot fit: the object's {} is 0",
                                       op.fit_height ? "height (y extent)" : "size"));
        double s = op.fit_height ? *op.fit_height / extent : *op.fit_size / extent;
        glm::dvec3 base{(lo.x + hi.x) * 0.5, lo.y, (lo.z + hi.z) * 0.5};
        for (auto& p : pos) p = (p - base) * s + op.base_center;
        break;
      }
    }
  }
}

}  // namespace lmm
