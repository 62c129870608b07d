// The light-mesh lattice and its sparse node store: exact values through the
// palette, claim semantics, memory that follows the nodes touched, and a clear
// refusal of a grid that would not fit.
#include <catch2/catch.hpp>
#include <thread>

#include "core/error.h"
#include "core/lightmesh.h"
#include "pipeline/cube_cache.h"

using namespace lmm;
using Catch::Matchers::Contains;

TEST_CASE("lightmesh: node values are stored exactly", "[lightmesh]") {
  NodeStore s({40, 20, 40});
  REQUIRE(s.state({3, 4, 5}) == NodeStore::kUnknown);
  REQUIRE(s.claim({3, 4, 5}));
  REQUIRE_FALSE(s.claim({3, 4, 5}));  // only one claimer wins
  REQUIRE(s.state({3, 4, 5}) == NodeStore::kClaimed);
  const float values[] = {0.0f, 1.0f, 0.64f, 0.8f * 0.8f * 0.8f, 1e-7f, 0.999999f};
  for (int i = 0; i < 6; ++i) s.set({i, 7, 9}, values[i]);
  for (int i = 0; i < 6; ++i) {
    uint16_t c = s.state({i, 7, 9});
    REQUIRE(NodeStore::known(c));
    REQUIRE(s.value(c) == values[i]);  // bit-exact, not quantized
  }
  // 0 and 1 have the fixed codes the averaging tests for without a palette read.
  REQUIRE(s.state({0, 7, 9}) == NodeStore::kZero);
  REQUIRE(s.state({1, 7, 9}) == NodeStore::kOne);
  REQUIRE(s.touched() == 6);
  s.set({0, 7, 9}, 0.0f);  // a second store of the same node is not a new node
  REQUIRE(s.touched() == 6);
  REQUIRE(s.quantized() == 0);
}

TEST_CASE("lightmesh: memory follows the nodes touched", "[lightmesh]") {
  NodeStore s({400, 40, 400});
  const uint64_t empty = s.bytes();
  // The index: one pointer per 4x2x4 brick of the lattice.
  REQUIRE(empty == 100 * 20 * 100 * 8 + 64 * 4);
  // A horizontal shell two nodes thick over 64 x 64 nodes: 256 bricks of 64 B.
  for (int z = 0; z < 64; ++z)
    for (int x = 0; x < 64; ++x)
      for (int y = 2; y < 4; ++y) s.set({x, y, z}, 1.0f);
  REQUIRE(s.touched() == 64 * 64 * 2);
  REQUIRE(s.bytes() - empty == 256 * 64);
  REQUIRE(double(s.bytes() - empty) / double(s.touched()) == Approx(2.0));
}

TEST_CASE("lightmesh: a full palette falls back to fixed point and says so", "[lightmesh]") {
  NodeStore s({256, 2, 256});
  int n = 0;
  for (int z = 0; z < 256; ++z)
    for (int x = 0; x < 256; ++x) s.set({x, 0, z}, float(n++) / 65536.0f);  // all distinct
  // The palette holds 32766 values, 0 and 1 among them from the start: of
  // the 65535 new values, 32764 fit and the rest are fixed point.
  REQUIRE(s.quantized() == uint64_t(65535 - 32764));
  const uint16_t last = s.state({255, 0, 255});
  REQUIRE(s.value(last) == Approx(65535.0 / 65536.0).margin(1.6e-5));
  const uint16_t first = s.state({1, 0, 0});
  REQUIRE(s.value(first) == 1.0f / 65536.0f);  // early values stay exact
}

TEST_CASE("lightmesh: claims and stores from two threads agree", "[lightmesh]") {
  NodeStore s({64, 8, 64});
  std::atomic<int> wins{0};
  auto work = [&] {
    for (int z = 0; z < 64; ++z)
      for (int x = 0; x < 64; ++x)
        if (s.claim({x, 3, z})) {
          wins.fetch_add(1);
          s.set({x, 3, z}, (x + z) % 3 == 0 ? 0.0f : 0.5f);
        }
  };
  std::thread a(work), b(work);
  a.join(), b.join();
  REQUIRE(wins.load() == 64 * 64);
  REQUIRE(s.touched() == 64 * 64);
  REQUIRE(s.value(s.state({3, 3, 0})) == 0.0f);
  REQUIRE(s.value(s.state({1, 3, 0})) == 0.5f);
}

TEST_CASE("lightmesh: a grid that would not fit is refused with its memory",
          "[lightmesh][errors]") {
  REQUIRE_THROWS_WITH(
      LightMeshGrid::make({0, 0, 0}, {1000, 1000, 1000}, 1e-3, 2e-3, std::nullopt,
                          "render.lightmesh.h"),
      Contains("render.lightmesh.h = 0.001") && Contains("GiB") && Contains("Use a larger h"));
  LightMeshGrid g = LightMeshGrid::make({0, 0, 0}, {10, 2, 10}, 0.5, 1.05, std::nullopt, "h");
  REQUIRE(g.dims.x >= int((10 + 2 * 1.05) / 0.5));
  // The lattice passes through a given origin when one is set.
  LightMeshGrid o =
      LightMeshGrid::make({0, 0, 0}, {10, 2, 10}, 0.5, 1.05, glm::dvec3(0.1, 0.2, 0.3), "h");
  for (int a = 0; a < 3; ++a) {
    double k = (glm::dvec3(0.1, 0.2, 0.3)[a] - o.origin[a]) / 0.5;
    REQUIRE(std::fabs(k - std::round(k)) < 1e-12);
  }
}

TEST_CASE("lightmesh: a step whose nodes would lie beyond 2e12 is refused", "[lightmesh][errors]") {
  // Node rays start at the nodes; at h = 1e20 Embree's assertions aborted.
  for (double h : {1e20, 1e13}) {
    INFO(h);
    REQUIRE_THROWS_WITH(
        LightMeshGrid::make({0, 0, 0}, {10, 2, 10}, h, 2.1 * h, std::nullopt, "render.lightmesh.h"),
        Contains("render.lightmesh.h = ") && Contains("beyond what lmm traces") &&
            Contains("at most 2.44e+11"));
  }
  // The largest step suggested is accepted, and a scene near the coordinate
  // bound keeps its ordinary steps.
  const LightMeshGrid g =
      LightMeshGrid::make({0, 0, 0}, {10, 2, 10}, 2.44e11, 2.1 * 2.44e11, std::nullopt, "h");
  REQUIRE(g.dims.x >= 1);
  REQUIRE_NOTHROW(LightMeshGrid::make({-1e12, 0, -1e12}, {-1e12 + 10, 2, -1e12 + 10}, 0.5, 1.05,
                                      std::nullopt, "h"));
}

TEST_CASE("lightmesh: errors give and suggest the user's h when the grid is a finer level",
          "[lightmesh][errors]") {
  // --penumbra light's grid steps h / 4: its suggestions were for h / 4, so
  // following one was refused again.
  const double h = 1e-3, q = 2.1;
  std::string message;
  try {
    LightMeshGrid::make({0, 0, 0}, {1000, 1000, 1000}, h / 4, h * q, std::nullopt, "--h", 4.0);
  } catch (const InputError& e) {
    message = e.what();
  }
  REQUIRE_THAT(message, Contains("--h = 0.001:") && Contains("Use a larger h (e.g. "));
  const size_t at = message.find("(e.g. ") + 6;
  const double suggested = std::stod(message.substr(at));
  INFO(message);
  REQUIRE(suggested > 4 * h);
  REQUIRE_NOTHROW(LightMeshGrid::make({0, 0, 0}, {1000, 1000, 1000}, suggested / 4, suggested * q,
                                      std::nullopt, "--h", 4.0));
}

// The per-thread cube cache of the averaging (pipeline/cube_cache.h): an entry
// holds what was noted for its own key or nothing, never another key's masks.
TEST_CASE("lightmesh: the cube cache never answers for another key", "[lightmesh]") {
  constexpr int kWords = 2, kKeys = 9000;  // more keys than entries: collisions
  auto pattern = [](int key, int w) {
    return (uint64_t(key) * 0x9E3779B97F4A7C15ull) ^ uint64_t(w);
  };
  auto key_of = [](int key) { return glm::ivec3(key % 17 - 8, key / 17 % 13, key / 221); };
  CubeCache& c = CubeCache::local(/*owner=*/0xC0FFEE, kWords);
  for (int k = 0; k < kKeys; ++k) {
    const CubeCache::Entry e = c.get(k % 2, key_of(k));
    for (int w = 0; w < kWords; ++w) {
      REQUIRE(e.known[w] == 0);  // every key is new: a fresh (or evicted) entry
      e.known[w] = pattern(k, w), e.ones[w] = ~pattern(k, w), e.other[w] = pattern(k, w) >> 3;
    }
  }
  // Newest first: each slot's last writer is read before an older key evicts it.
  int kept = 0;
  for (int k = kKeys - 1; k >= 0; --k) {
    const CubeCache::Entry e = c.get(k % 2, key_of(k));
    if (e.known[0] == 0 && e.known[1] == 0 && e.ones[0] == 0 && e.other[1] == 0) continue;
    for (int w = 0; w < kWords; ++w) {
      REQUIRE(e.known[w] == pattern(k, w));
      REQUIRE(e.ones[w] == ~pattern(k, w));
      REQUIRE(e.other[w] == pattern(k, w) >> 3);
    }
    ++kept;
  }
  REQUIRE(kept > 3000);  // most of the 4096 slots hold their last key
  // Another owner (another light mesh) starts empty.
  CubeCache& d = CubeCache::local(/*owner=*/0xC0FFEF, kWords);
  REQUIRE(d.get(1, key_of(kKeys - 1)).known[0] == 0);
}
