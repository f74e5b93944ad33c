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
// kept. `near` is not touching: r >= R_i + R_j + gap (kGap: gap = the lubrication reach; without it the
// reach is R_i + R_j, which adding a zero gap would leave bitwise the same), or the distance is not a
// number, which the law then sees, as before the screen.
template <bool kGap>
inline int screen_pairs(const GrainPos* pos, const int* col, const int* cpos, unsigned char* touch,
                        const GrainPos& pi, double gap, int k0, int k1, int* near, double* near_r2) {
  int nn = 0;
  for (int k = k0; k < k1; ++k) {
    const GrainPos& pj = pos[col[k]];
    const double d0 = pi.x - pj.x, d1 = pi.y - pj.y, d2 = pi.z - pj.z;
    const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
    double reach = pi.r + pj.r;
    if constexpr (kGap) reach += gap;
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
