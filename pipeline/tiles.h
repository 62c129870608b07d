// Image tiles: the unit of parallel work. Tiles are fixed by the image size
// alone, never by the thread count, so results cannot depend on scheduling.
#pragma once
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <functional>

namespace lmm {

inline constexpr int kTileSize = 16;

struct Tile {
  int x0, y0, x1, y1;
};

// Runs fn(tile) over every tile; `reverse` visits them in the opposite order.
// `done` (if given) counts finished tiles for progress reports; `cancel` stops
// scheduling new tiles.
template <class Fn>
void for_each_tile(int w, int h, bool reverse, const std::atomic<bool>* cancel,
                   std::atomic<int>* done, Fn&& fn) {
  const int tx = (w + kTileSize - 1) / kTileSize, ty = (h + kTileSize - 1) / kTileSize;
  const int n = tx * ty;
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 1), [&](const tbb::blocked_range<int>& r) {
    for (int k = r.begin(); k != r.end(); ++k) {
      if (cancel && cancel->load(std::memory_order_relaxed)) return;
      int idx = reverse ? n - 1 - k : k;
      int x0 = (idx % tx) * kTileSize, y0 = (idx / tx) * kTileSize;
      fn(Tile{x0, y0, std::min(x0 + kTileSize, w), std::min(y0 + kTileSize, h)});
      if (done) done->fetch_add(1, std::memory_order_relaxed);
    }
  });
}

// The 4x4 pixel blocks of a tile (smaller at its edges), as tiles: the unit
// of the 16-wide ray packets.
template <class Fn>
void for_each_block(const Tile& t, Fn&& fn) {
  for (int by = t.y0; by < t.y1; by += 4)
    for (int bx = t.x0; bx < t.x1; bx += 4)
      fn(Tile{bx, by, std::min(bx + 4, t.x1), std::min(by + 4, t.y1)});
}

inline int tile_count(int w, int h) {
  return ((w + kTileSize - 1) / kTileSize) * ((h + kTileSize - 1) / kTileSize);
}

}  // namespace lmm
