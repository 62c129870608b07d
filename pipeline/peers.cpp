// The MPI-free half of distributed renders (see peers.h): the tile order of
// the deal and the merging of the processes' statistics.
#include "pipeline/peers.h"

#include <algorithm>
#include <cstring>

namespace lmm {

namespace {

// Interleaves the bits of x and y (x in the even bits): the Morton code.
uint64_t morton(uint32_t x, uint32_t y) {
  uint64_t m = 0;
  for (int b = 0; b < 32; ++b)
    m |= (uint64_t((x >> b) & 1u) << (2 * b)) | (uint64_t((y >> b) & 1u) << (2 * b + 1));
  return m;
}

// Adds the numbers of `from` into `to`, key by key, recursively.
void add_numbers(nlohmann::json& to, const nlohmann::json& from) {
  if (to.is_object() && from.is_object()) {
    for (auto it = from.begin(); it != from.end(); ++it)
      if (to.contains(it.key())) add_numbers(to[it.key()], it.value());
  } else if (to.is_number_integer() && from.is_number_integer()) {
    to = to.get<int64_t>() + from.get<int64_t>();
  } else if (to.is_number() && from.is_number()) {
    to = to.get<double>() + from.get<double>();
  }
}

}  // namespace

std::vector<int> tile_deal_order(int w, int h) {
  const int tx = (w + kTileSize - 1) / kTileSize, ty = (h + kTileSize - 1) / kTileSize;
  std::vector<std::pair<uint64_t, int>> keyed;
  keyed.reserve(size_t(tx) * size_t(ty));
  for (int y = 0; y < ty; ++y)
    for (int x = 0; x < tx; ++x) keyed.emplace_back(morton(uint32_t(x), uint32_t(y)), y * tx + x);
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> order;
  order.reserve(keyed.size());
  for (const auto& k : keyed) order.push_back(k.second);
  return order;
}

int tile_deal_chunk(int ntiles, int processes) {
  int chunk = 1;
  while (chunk < 64 && int64_t(chunk) * 4 * 8 * processes <= ntiles) chunk *= 4;
  return chunk;
}

std::string pack_tiles(const Image& img, const std::vector<int>& tiles) {
  std::string out;
  const uint64_t n = tiles.size();
  out.append(reinterpret_cast<const char*>(&n), sizeof n);
  out.append(reinterpret_cast<const char*>(tiles.data()), tiles.size() * sizeof(int));
  for (int t : tiles) {
    const Tile tl = tile_at(t, img.width, img.height);
    for (int y = tl.y0; y < tl.y1; ++y)
      out.append(reinterpret_cast<const char*>(&img.rgb[(size_t(y) * img.width + tl.x0) * 3]),
                 size_t(tl.x1 - tl.x0) * 3 * sizeof(float));
  }
  return out;
}

void unpack_tiles(const std::string& bytes, Image& img) {
  const char* p = bytes.data();
  uint64_t n = 0;
  std::memcpy(&n, p, sizeof n);
  p += sizeof n;
  std::vector<int> tiles(n);
  std::memcpy(tiles.data(), p, n * sizeof(int));
  p += n * sizeof(int);
  for (int t : tiles) {
    const Tile tl = tile_at(t, img.width, img.height);
    for (int y = tl.y0; y < tl.y1; ++y) {
      const size_t len = size_t(tl.x1 - tl.x0) * 3 * sizeof(float);
      std::memcpy(&img.rgb[(size_t(y) * img.width + tl.x0) * 3], p, len);
      p += len;
    }
  }
}

nlohmann::json merge_stats(Peers& peers, const nlohmann::json& mine, const nlohmann::json& rank) {
  nlohmann::json both = {{"stats", mine}, {"rank", rank}};
  const std::vector<std::string> all = peers.gather(both.dump());
  if (peers.rank() != 0) return mine;
  std::vector<nlohmann::json> st;
  for (const std::string& s : all) st.push_back(nlohmann::json::parse(s));
  nlohmann::json out = st[0]["stats"];
  nlohmann::json per_rank = nlohmann::json::array(), stages_sum = nlohmann::json::object();
  for (size_t r = 0; r < st.size(); ++r) {
    const nlohmann::json& s = st[r]["stats"];
    if (r > 0) {
      add_numbers(out["rays"], s["rays"]);
      for (const char* key : {"node_rays", "lazy_nodes", "segment_tests", "fill_segment_tests",
                              "sets", "empty_sets", "module_stats"})
        if (out.contains("lightmesh") && s.contains("lightmesh") && s["lightmesh"].contains(key))
          add_numbers(out["lightmesh"][key], s["lightmesh"][key]);
      out["render_s"] = std::max(out["render_s"].get<double>(), s["render_s"].get<double>());
    }
    for (auto it = s["stages"].begin(); it != s["stages"].end(); ++it) {
      const double v = it.value().get<double>();
      stages_sum[it.key()] = stages_sum.value(it.key(), 0.0) + v;
      out["stages"][it.key()] = std::max(out["stages"].value(it.key(), 0.0), v);
    }
    nlohmann::json pr = st[r]["rank"];
    pr["rank"] = r;
    pr["render_s"] = s["render_s"];
    pr["stages"] = s["stages"];
    pr["rays"] = s["rays"];
    if (s.contains("lightmesh"))
      for (const char* key : {"node_rays", "lazy_nodes", "segment_tests"})
        pr[key] = s["lightmesh"][key];
    per_rank.push_back(pr);
  }
  nlohmann::json mpi = {{"ranks", st.size()},
                        {"stages_max", out["stages"]},
                        {"stages_sum", stages_sum},
                        {"per_rank", per_rank}};
  // The nodes the processes' sets claimed: claimed by more than one process
  // means asked of more than one (each node is still computed once).
  const nlohmann::json& r0 = st[0]["rank"];
  if (r0.contains("nodes_distinct")) {
    const uint64_t distinct = r0["nodes_distinct"].get<uint64_t>();
    const uint64_t all_claims = r0["nodes_claimed_all"].get<uint64_t>();
    mpi["nodes"] = {
        {"distinct", distinct},
        {"claims", all_claims},
        {"claims_beyond_one_process", all_claims - distinct},
        {"share_beyond_one", distinct ? double(all_claims - distinct) / distinct : 0.0}};
  }
  out["mpi"] = mpi;
  return out;
}

}  // namespace lmm
