// Which node layers to render, and where: the needed nodes grouped by layer
// (along the cheapest axis), each layer cut to the bounding rectangle of its
// needed nodes (split if larger than a page), and the rectangles packed in
// shelves into atlas pages, so one render pass serves many layers.
#pragma once
#include <cstdint>
#include <vector>

namespace lmm::sv {

struct Node {
  int32_t n[3];  // grid index
};

struct Tile {
  int layer = 0;          // index along the axis
  int x0 = 0, y0 = 0;     // first node of the rectangle (axes B, C)
  int w = 0, h = 0;
  int page = 0, px = 0, py = 0;  // position in the atlas
  uint32_t triangles = 0;        // volume triangles to draw (a prefix of the buffer)
};

struct Plan {
  int axis = 2;
  int page_w = 0, page_h = 0, pages = 0;
  std::vector<Tile> tiles;
  std::vector<uint32_t> tile_of;  // per node
  uint64_t pixels = 0;            // sum of tile areas
  int layers = 0;                 // distinct layers
};

// `axis` < 0: the axis with the least cost (tile pixels plus `tile_cost` per
// tile, the price of sending every volume triangle once more).
Plan plan_layers(const std::vector<Node>& nodes, int max_dim, int axis, double tile_cost);

}  // namespace lmm::sv
