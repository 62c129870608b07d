// Processes that share one render or one bench (MPI ranks; the MPI side is
// tools/mpi/, built only where CMake finds MPI). This header holds no MPI
// type: the pipeline sees collectives over byte strings and a deal counter.
//
// A distributed render (RenderOptions::peers, pipeline/render.cpp):
//   * the image's 16x16 tiles, in Morton order (tile_deal_order), are dealt in
//     runs of `tile_deal_chunk` to whichever process asks first (a slow one
//     takes fewer); each process runs camera.depth and the sets of rule (2)
//     (or, for rt and area, shade) on the runs it got;
//   * method lmm: the nodes every process claimed are gathered on every
//     process, their union sorted as one process sorts its own (brick order),
//     cut into the same batches as one process would, and each batch is
//     computed by one process (batch g by process g mod size) and its values
//     sent to all: every node gets the value, bit for bit, that it gets in a
//     one-process render (the embree module's packet traversal gives a node
//     bits that depend on its packet-mates, so a node's batch must be the
//     same, not only the node);
//   * shade (lmm) and anti-aliasing run on each process's own tiles; process
//     0 gathers the pixels. Statistics are merged (merge_stats).
// Every collective is called by every process in the same order.
#pragma once
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "pipeline/tiles.h"

namespace lmm {

class Peers {
 public:
  virtual ~Peers() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Collective: starts a new deal of positions 0, 1, ... (a shared counter at 0).
  virtual void start_deal() = 0;
  // The next `chunk` positions [*begin, *end) of 0..total not dealt yet,
  // first come first served; false when all are.
  virtual bool next(int64_t total, int64_t chunk, int64_t* begin, int64_t* end) = 0;
  // Collective: every process's `mine`, in rank order, on every process.
  virtual std::vector<std::string> all_gather(const std::string& mine) = 0;
  // Collective: every process's `mine` on process 0 (the others get nothing).
  virtual std::vector<std::string> gather(const std::string& mine) = 0;
  // Collective: rank 0's `data` on every process.
  virtual std::string broadcast(const std::string& data) = 0;
  // Collective barrier.
  virtual void barrier() = 0;
  // This process's host, for messages.
  virtual std::string host() const = 0;
  // Stops every process of the job at once, exit status `code` (a process
  // that fails prints its message first: the others may be waiting for it
  // in a collective).
  [[noreturn]] virtual void abort_job(int code) = 0;
};

// LightMeshMethod::fill's part in a distributed render (see above).
struct FillShare {
  Peers* peers = nullptr;
  // Calls fn(tile) for every tile dealt to this process, camera.depth done.
  std::function<void(const std::function<void(const Tile&)>&)> tiles;
  // Counted by fill, summed over lights: nodes this process's sets claimed,
  // the same summed over processes, the distinct ones (the union), and the
  // nodes of the batches this process computed.
  uint64_t claimed = 0, claimed_all = 0, distinct = 0, computed = 0;
  int64_t next_batch = 0;  // batches are numbered over all lights
};

// The tiles of a w x h image (tiles.h numbering: row by row) in Morton order
// of their (column, row): runs of it are squares of 4, 16, 64 tiles, so the
// nodes a run's sets need are mostly its own.
std::vector<int> tile_deal_order(int w, int h);
// Tiles per run of the deal: a power of 4 with about 8 runs per process, 1 to 64.
int tile_deal_chunk(int ntiles, int processes);
inline Tile tile_at(int index, int w, int h) {
  const int tx = (w + kTileSize - 1) / kTileSize;
  const int x0 = (index % tx) * kTileSize, y0 = (index / tx) * kTileSize;
  return Tile{x0, y0, std::min(x0 + kTileSize, w), std::min(y0 + kTileSize, h)};
}

// The pixels of the listed tiles of img as bytes, and back into an image of
// the same size (every other pixel left as it is).
std::string pack_tiles(const Image& img, const std::vector<int>& tiles);
void unpack_tiles(const std::string& bytes, Image& img);

// Collective: the render statistics of every process (as RenderStats::to_json)
// merged on process 0: rays and light-mesh counters summed, stage times the
// maximum over processes with per-process values and sums under "mpi".
nlohmann::json merge_stats(Peers& peers, const nlohmann::json& mine, const nlohmann::json& extra);

}  // namespace lmm
