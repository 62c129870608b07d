#include "backends/vk_shadowvolume/layer_plan.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <map>

#include "backends/vk_shadowvolume/sv_geometry.h"

namespace lmm::sv {

namespace {

struct Rect {
  int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;  // inclusive
};

std::map<int, Rect> layer_rects(const std::vector<Node>& nodes, int a) {
  std::map<int, Rect> rects;
  const int b = axis_b(a), c = axis_c(a);
  for (const Node& n : nodes) {
    Rect& r = rects[n.n[a]];
    r.x0 = std::min(r.x0, n.n[b]), r.x1 = std::max(r.x1, n.n[b]);
    r.y0 = std::min(r.y0, n.n[c]), r.y1 = std::max(r.y1, n.n[c]);
  }
  return rects;
}

int pieces(int extent, int max_dim) { return (extent + max_dim - 1) / max_dim; }

}  // namespace

Plan plan_layers(const std::vector<Node>& nodes, int max_dim, int axis, double tile_cost) {
  Plan plan;
  if (nodes.empty()) return plan;
  if (axis < 0) {
    double best = 0;
    for (int a = 0; a < 3; ++a) {
      double cost = 0;
      for (const auto& [k, r] : layer_rects(nodes, a)) {
        const int w = r.x1 - r.x0 + 1, h = r.y1 - r.y0 + 1;
        cost += double(w) * h + tile_cost * pieces(w, max_dim) * pieces(h, max_dim);
      }
      if (axis < 0 || cost < best) axis = a, best = cost;
    }
  }
  plan.axis = axis;
  const int b = axis_b(axis), c = axis_c(axis);
  const auto rects = layer_rects(nodes, axis);
  plan.layers = int(rects.size());
  // First tile of each layer, and its split counts.
  std::map<int, std::pair<uint32_t, int>> first;  // layer -> (tile index, pieces along x)
  for (const auto& [k, r] : rects) {
    const int w = r.x1 - r.x0 + 1, h = r.y1 - r.y0 + 1;
    const int nx = pieces(w, max_dim), ny = pieces(h, max_dim);
    first[k] = {uint32_t(plan.tiles.size()), nx};
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        Tile t;
        t.layer = k;
        t.x0 = r.x0 + i * max_dim, t.y0 = r.y0 + j * max_dim;
        t.w = std::min(max_dim, r.x1 + 1 - t.x0), t.h = std::min(max_dim, r.y1 + 1 - t.y0);
        plan.tiles.push_back(t);
        plan.pixels += uint64_t(t.w) * t.h;
      }
  }
  // Shelves, tallest first: rows of tiles across the page width.
  std::vector<uint32_t> order(plan.tiles.size());
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t x, uint32_t y) { return plan.tiles[x].h > plan.tiles[y].h; });
  int widest = 0;
  for (const Tile& t : plan.tiles) widest = std::max(widest, t.w);
  plan.page_w = widest;
  {  // no wider than needed for a square-ish page, never narrower than a tile
    double area = double(plan.pixels);
    int side = int(std::ceil(std::sqrt(area)));
    plan.page_w = std::min(max_dim, std::max(widest, side));
  }
  int page = 0, x = 0, y = 0, shelf = 0;
  for (uint32_t i : order) {
    Tile& t = plan.tiles[i];
    if (x + t.w > plan.page_w) x = 0, y += shelf, shelf = 0;
    if (y + t.h > max_dim) ++page, x = 0, y = 0, shelf = 0;
    t.page = page, t.px = x, t.py = y;
    x += t.w;
    shelf = std::max(shelf, t.h);
    plan.page_h = std::max(plan.page_h, y + t.h);
  }
  plan.pages = page + 1;
  plan.tile_of.resize(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    const Node& n = nodes[i];
    const auto& [t0, nx] = first[n.n[axis]];
    const Tile& t = plan.tiles[t0];
    const int ix = (n.n[b] - t.x0) / max_dim, iy = (n.n[c] - t.y0) / max_dim;
    plan.tile_of[i] = t0 + uint32_t(iy * nx + ix);
  }
  return plan;
}

}  // namespace lmm::sv
