// Rule (2)'s candidate tests (pipeline/candidates.h): the vector version the
// build uses must give the same bits as the portable one, also at ties, and
// both must match the definition evaluated one candidate at a time.
#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "pipeline/candidates.h"

using namespace lmm;

namespace {

// The definition, candidate by candidate, with the same sums in the same order.
bool candidate(const CandidateLanes& c, int i, int dx, int dy, int dz, double q2, double on) {
  const double ez = dz - c.fz[i], ey = dy - c.fy[i], ex = dx - c.fx[i];
  const double t = (ez * ez + ey * ey) + ex * ex;
  const double s = (c.nz[i] * ez + c.ny[i] * ey) + c.nx[i] * ex;
  return t < q2 && s > on && dx >= c.lox[i] && dx <= c.hix[i] && dy >= c.loy[i] && dy <= c.hiy[i] &&
         dz >= c.loz[i] && dz <= c.hiz[i];
}

}  // namespace

TEST_CASE("candidates: vector and portable tests agree bit for bit", "[lmm][candidates]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double q2s[] = {2.1 * 2.1, 3.1 * 3.1, 4.0};
  const int Ks[] = {5, 7, 5};
  long mismatches = 0, members = 0, ties = 0;
  for (int round = 0; round < 3000; ++round) {
    const int kind = round % 3, K = Ks[kind], lanes = round % 2 ? 16 : 4;
    const double q2 = q2s[kind], on = 1e-4;
    CandidateLanes c;
    for (int i = 0; i < 16; ++i) {
      // Every third round puts points on lattice-aligned positions and axis
      // normals, where sums hit q2 and the plane exactly (ties).
      const bool aligned = round % 3 == 2;
      c.fx[i] = aligned ? 0.0 : u(rng), c.fy[i] = aligned ? 0.0 : u(rng);
      c.fz[i] = aligned ? 0.0 : u(rng);
      double n[3] = {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
      if (aligned) n[0] = i % 2, n[1] = 1 - i % 2, n[2] = 0.0;  // +x or +y
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      c.nx[i] = n[0] / len, c.ny[i] = n[1] / len, c.nz[i] = n[2] / len;
      const bool used = i < lanes && u(rng) > 0.1;
      c.lox[i] = used ? double(int(u(rng) * 2)) : 1.0, c.hix[i] = used ? K - 1.0 : 0.0;
      c.loy[i] = used ? 0.0 : 1.0, c.hiy[i] = used ? K - 1.0 - int(u(rng) * 2) : 0.0;
      c.loz[i] = used ? 0.0 : 1.0, c.hiz[i] = used ? K - 1.0 : 0.0;
    }
    std::vector<uint16_t> a(size_t(K * K * K), 0xFFFF), b(size_t(K * K * K), 0xFFFF);
    candidate_masks(c, lanes, K, q2, on, a.data());
    candidate_masks_portable(c, lanes, K, q2, on, b.data());
    for (int bit = 0; bit < K * K * K; ++bit) {
      if (a[size_t(bit)] != b[size_t(bit)]) ++mismatches;
      const int dx = bit % K, dy = (bit / K) % K, dz = bit / (K * K);
      for (int i = 0; i < lanes; ++i) {
        const bool want = candidate(c, i, dx, dy, dz, q2, on);
        const double e2 = (dz - c.fz[i]) * (dz - c.fz[i]) + (dy - c.fy[i]) * (dy - c.fy[i]) +
                          (dx - c.fx[i]) * (dx - c.fx[i]);
        ties += e2 == q2 && (c.nx[i] * (dx - c.fx[i]) > on);  // a tie the x test decides
        members += want;
        if (bool((b[size_t(bit)] >> i) & 1) != want) ++mismatches;
      }
    }
  }
  REQUIRE(mismatches == 0);
  REQUIRE(members > 100000);  // the test saw real sets
  REQUIRE(ties > 0);          // and exact ties at the sphere (q2 = 4 on the lattice)
}

TEST_CASE("candidates: the per-lane masks are the transpose of the per-offset ones",
          "[lmm][candidates]") {
  std::mt19937 rng(11);
  long wrong_portable = 0, differ = 0, bits = 0;
  for (int round = 0; round < 400; ++round) {
    const int K = 3 + round % 6, cube = K * K * K, words = (cube + 63) / 64;
    std::vector<uint16_t> pass(static_cast<size_t>(cube));
    for (uint16_t& p : pass) p = uint16_t(rng() & (round % 4 ? 0xFFFF : 0x8421));
    std::vector<uint64_t> a(size_t(16 * words), ~0ull), b(size_t(16 * words), ~0ull);
    lane_masks(pass.data(), cube, words, a.data());
    lane_masks_portable(pass.data(), cube, words, b.data());
    for (size_t k = 0; k < a.size(); ++k) differ += a[k] != b[k];
    for (int i = 0; i < 16; ++i)
      for (int bit = 0; bit < words * 64; ++bit) {
        const bool want = bit < cube && (pass[size_t(bit)] >> i & 1);
        const bool got = b[size_t(i * words + bit / 64)] >> (bit % 64) & 1;
        wrong_portable += want != got;
        bits += want;
      }
  }
  REQUIRE(wrong_portable == 0);  // tolerance 0: the definition, bit by bit
  REQUIRE(differ == 0);          // the build's version, word for word
  REQUIRE(bits > 100000);
}
