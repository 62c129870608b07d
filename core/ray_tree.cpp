// Worst-case size of a pixel's ray tree (see ray_tree.h).
#include "core/ray_tree.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "core/input_limits.h"

namespace lmm {

namespace {

struct Branching {
  float ks, kt;  // ks by its largest channel
};

// T(depth, weight) = 1 + the most any material's children can add; weight
// is kept as ceil(16 log2 w), so that equal keys share their answer and a
// rounded weight is never below the true one (T grows with the weight).
class TreeBound {
 public:
  TreeBound(std::vector<Branching> kinds, int max_depth)
      : kinds_(std::move(kinds)), max_depth_(max_depth) {}
  double at(int depth, int q) {
    if (depth >= max_depth_) return 1.0;
    // A backstop for scenes with very many distinct coefficients: the bound
    // is then unknown, and infinity refuses it.
    if (memo_.size() > kMaxStates) return INFINITY;
    const auto key = std::make_pair(depth, q);
    if (auto it = memo_.find(key); it != memo_.end()) return it->second;
    const double w = std::exp2(q / 16.0);
    double best = 0;
    for (const Branching& b : kinds_) {
      double c = 0;
      for (float k : {b.ks, b.kt})
        if (k > 0 && float(w * k) >= kMinRayWeight)
          c += at(depth + 1, int(std::ceil(16.0 * std::log2(w * k))));
      best = std::max(best, c);
    }
    return memo_[key] = 1.0 + best;
  }

 private:
  static constexpr size_t kMaxStates = 1 << 20;
  std::vector<Branching> kinds_;
  int max_depth_;
  std::map<std::pair<int, int>, double> memo_;
};

}  // namespace

double worst_ray_tree(const std::vector<Material>& materials, int max_depth) {
  std::vector<Branching> kinds;
  for (const Material& m : materials) {
    if (!m.spawns_rays()) continue;
    const Branching b{std::max({m.ks.x, m.ks.y, m.ks.z}), m.kt};
    // A material whose ks and kt are both no larger than another's adds nothing.
    const auto covers = [](const Branching& x, const Branching& y) {
      return x.ks >= y.ks && x.kt >= y.kt;
    };
    if (std::any_of(kinds.begin(), kinds.end(), [&](const Branching& k) { return covers(k, b); }))
      continue;
    kinds.erase(std::remove_if(kinds.begin(), kinds.end(),
                               [&](const Branching& k) { return covers(b, k); }),
                kinds.end());
    kinds.push_back(b);
  }
  return TreeBound(std::move(kinds), max_depth).at(0, 0);
}

}  // namespace lmm
