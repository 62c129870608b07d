// Rule (2)'s candidate tests for up to 16 shaded points at once: which nodes
// of each point's K^3 candidate cube lie inside its sphere of radius r,
// strictly in front of its tangent plane and inside the lattice. The points
// are given in structure-of-arrays form in units of h relative to their base
// node; the sums are built axis by axis (z, then y, then x) with the same
// IEEE operations in every version, so all versions give the same bits.
#pragma once
#include <cstdint>

namespace lmm {

struct CandidateLanes {
  // Per point: position relative to its base node (units of h), normal, and
  // the offsets [lo, hi] per axis whose nodes are inside the lattice. Unused
  // lanes have an empty range (lo > hi).
  alignas(64) double fx[16], fy[16], fz[16], nx[16], ny[16], nz[16];
  alignas(64) double lox[16], hix[16], loy[16], hiy[16], loz[16], hiz[16];
};

// pass[dx + K * (dy + K * dz)] = bit i set when point i's set may hold the
// node at offset (dx, dy, dz): |d|^2 < q2 and (n, d) > on_plane, in h units.
// Lanes [0, lanes) are tested (4 or 16); unused lanes must have empty
// ranges. Where the compiler targets AVX-512, that version serves every call;
// where it targets AVX2, that version the 16-lane calls.
void candidate_masks(const CandidateLanes& c, int lanes, int K, double q2, double on_plane,
                     uint16_t* pass);
// The portable version, always built (tests compare the two).
void candidate_masks_portable(const CandidateLanes& c, int lanes, int K, double q2, double on_plane,
                              uint16_t* pass);

// The transpose of pass (cube = K^3 entries): for each lane i < 16, the
// offsets whose entry holds bit i, as a mask of `words` 64-bit words,
// out[i * words + w] (words * 64 >= cube). Where the compiler targets
// AVX-512BW or AVX2, that version serves every call.
void lane_masks(const uint16_t* pass, int cube, int words, uint64_t* out);
void lane_masks_portable(const uint16_t* pass, int cube, int words, uint64_t* out);

}  // namespace lmm
