// Phase 1 of a pair row: the branch-free distance screen of its listed pairs (see forces.cpp).
#pragma once

#include "core/grain_records.hpp"

namespace demlab::dem {

// Listed pairs screened at a time: the screen keeps the pairs that need the law (touching, or in a
// liquid's lubrication range) in a stack buffer of this size, so a row of any length needs no heap.
inline constexpr int kScreenChunk = 32;

// The distance screen of listed pairs k0..k1 of grain i, without a data-dependent branch (60 % of
// listed pairs are apart, in no pattern a predictor could learn). Keeps the near pairs' list positions
// and squared distances in list order, sets every pair's column touch flag, and returns the number
// kept. `near` is not touching: r >= R_i + R_j + gap (gap = the lubrication reach, or 0), or the
// distance is not a number, which the law then sees, as before the screen.
// With near_i, also records the row i of each near pair there.
inline int screen_pairs(const GrainPos* pos, const int* col, const int* cpos, unsigned char* touch,
                        const GrainPos& pi, double gap, int k0, int k1, int* near, double* near_r2,
                        int* near_i = nullptr, int i = 0) {
  int nn = 0;
  for (int k = k0; k < k1; ++k) {
    if (near_i) near_i[nn] = i;  // the same branch for every pair of the chunk
    const GrainPos& pj = pos[col[k]];
    const double d0 = pi.x - pj.x, d1 = pi.y - pj.y, d2 = pi.z - pj.z;
    const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
    const double reach = pi.r + pj.r + gap;
    const unsigned char close = !(r2 >= reach * reach);
    near[nn] = k;
    near_r2[nn] = r2;
    nn += close;
    // most flags keep their value from the last step: read, don't dirty the line
    unsigned char& t = touch[cpos[k]];
    if (t != close) t = close;
  }
  return nn;
}

}  // namespace demlab::dem
