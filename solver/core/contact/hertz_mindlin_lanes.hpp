// The dry Hertz-Mindlin law (LiggghtsHertzMindlin: no cohesion or creep; without rolling resistance, or
// with CdtRolling as LiggghtsHertzMindlinCdt) on four sphere-sphere contacts at once, one contact per
// SIMD lane.
//
// Each lane performs the IEEE operations of sphere_sphere_geometry, HertzNormal, RestitutionDamping,
// MindlinTangential and CdtRolling in the same order and with the same constants (built with -ffp-contract=off, so no
// operation is fused), and IEEE addition, multiplication, division and square root are exact per lane:
// every lane's result is bitwise the scalar law's (tests/unit/dem_core/contact_lanes_test.cpp). The
// Coulomb test is a per-lane select of the stick and slip results; a lane's unused branch may divide by
// zero, which is harmless with floating-point exceptions masked (so may CDT's normalisation by a zero
// relative spin, whose torque the lane then replaces by zero, as CdtRolling returns).
#pragma once

#include <cmath>
#include <cstdint>

#if defined(__AVX__)
#include <immintrin.h>
#endif

#include "core/contact/restitution_damping.hpp"

namespace demlab::dem {

inline constexpr int kLanes = 4;
using LaneD = double __attribute__((vector_size(8 * kLanes)));
using LaneMask = std::int64_t __attribute__((vector_size(8 * kLanes)));

inline LaneD lane_sqrt(LaneD a) {
#if defined(__AVX__)
  return reinterpret_cast<LaneD>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(a)));
#else
  LaneD r;
  for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(a[l]);
  return r;
#endif
}

// a where the mask lane is all ones, else b (bit operations, for GCC and Clang alike)
inline LaneD lane_select(LaneMask mask, LaneD a, LaneD b) {
  return reinterpret_cast<LaneD>((reinterpret_cast<LaneMask>(a) & mask) | (reinterpret_cast<LaneMask>(b) & ~mask));
}

// |a|: the sign bit cleared, as std::fabs
inline LaneD lane_abs(LaneD a) {
  return reinterpret_cast<LaneD>(reinterpret_cast<LaneMask>(a) & std::int64_t{0x7fffffffffffffff});
}

// Four contacts (i_l, j_l): what the law reads of each j_l and of the pair.
struct LaneContacts {
  LaneD dx, dy, dz;               // x_i - x_j [m]
  LaneD r;                        // |x_i - x_j| [m]
  LaneD rj, mj;                   // radius [m] and mass [kg] of j
  LaneD vjx, vjy, vjz;            // velocity of j [m/s]
  LaneD wjx, wjy, wjz;            // angular velocity of j [rad/s]
  LaneD y_eff, g_eff, beta, mu, ratio_t;  // PairParams y_eff, g_eff, beta, friction, damping_ratio_t
  LaneD mu_r;                     // PairParams rolling (read with CDT rolling only)
  LaneD xix, xiy, xiz;            // tangential history xi [m]
};

// The grain i of each contact (i, j): contacts of consecutive rows share the lanes.
struct LaneGrain {
  LaneD r, m;                     // radius [m], mass [kg]
  LaneD vx, vy, vz, wx, wy, wz;   // velocity [m/s], angular velocity [rad/s]
};

struct LaneResult {
  LaneD fx, fy, fz;               // force on i [N] (j receives its negative)
  LaneD tix, tiy, tiz;            // torque on i [N m]
  LaneD tjx, tjy, tjz;            // torque on j [N m]
  LaneD xix, xiy, xiz;            // updated tangential history [m]
  LaneD delta;                    // overlap [m]
};

// CdtRolling::torque: mu_r F_n,el R* w/|w| of the relative spin w = w_i - w_j, less its part along n;
// zero without relative spin.
inline void cdt_rolling_lanes(const LaneGrain& gi, const LaneContacts& c, LaneD fn_el, LaneD r_eff, LaneD nx,
                              LaneD ny, LaneD nz, LaneD& tx, LaneD& ty, LaneD& tz) {
  const LaneD wx = gi.wx - c.wjx, wy = gi.wy - c.wjy, wz = gi.wz - c.wjz;
  const LaneD wmag = lane_sqrt(wx * wx + wy * wy + wz * wz);
  const LaneD k = c.mu_r * fn_el * r_eff / wmag;
  tx = k * wx;
  ty = k * wy;
  tz = k * wz;
  const LaneD tn = tx * nx + ty * ny + tz * nz;
  const LaneMask spin = wmag > 0.0;
  tx = lane_select(spin, tx - tn * nx, LaneD{});
  ty = lane_select(spin, ty - tn * ny, LaneD{});
  tz = lane_select(spin, tz - tn * nz, LaneD{});
}

// dt: the time step, 0 to leave the history as it is (LIGGGHTS setup); limit_force: LawOptions.
// kCdt: with CDT rolling resistance (LiggghtsHertzMindlinCdt), else without (LiggghtsHertzMindlin).
template <bool kCdt = false>
inline LaneResult hertz_mindlin_lanes(const LaneGrain& gi, const LaneContacts& c, double dt, bool limit_force) {
  LaneResult o;
  // geometry (sphere_sphere_geometry)
  const LaneD rinv = 1.0 / c.r;
  const LaneD nx = c.dx * rinv, ny = c.dy * rinv, nz = c.dz * rinv;
  const LaneD delta = gi.r + c.rj - c.r;
  const LaneD r_eff = gi.r * c.rj / (gi.r + c.rj);
  const LaneD m_eff = gi.m * c.mj / (gi.m + c.mj);
  const LaneD c_i = gi.r - 0.5 * delta;
  const LaneD c_j = c.rj - 0.5 * delta;
  const LaneD vrx = gi.vx - c.vjx, vry = gi.vy - c.vjy, vrz = gi.vz - c.vjz;
  const LaneD vn = vrx * nx + vry * ny + vrz * nz;
  const LaneD vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
  const LaneD ax = c_i * gi.wx + c_j * c.wjx, ay = c_i * gi.wy + c_j * c.wjy, az = c_i * gi.wz + c_j * c.wjz;
  const LaneD vtrx = vtx + (ny * az - nz * ay), vtry = vty + (nz * ax - nx * az), vtrz = vtz + (nx * ay - ny * ax);
  // normal and damping (HertzNormal, RestitutionDamping)
  const LaneD s = lane_sqrt(r_eff * delta);
  const LaneD kn = 4.0 / 3.0 * c.y_eff * s;
  const LaneD sn = 2.0 * c.y_eff * s;
  const LaneD kt = 8.0 * c.g_eff * s;
  const LaneD fn_el = kn * delta;
  const LaneD gamma_n = -2.0 * RestitutionDamping::kSqrtFiveSixths * c.beta * lane_sqrt(sn * m_eff);
  const LaneD gamma_t = gamma_n * c.ratio_t;
  LaneD fn = fn_el - gamma_n * vn;
  if (limit_force) fn = lane_select(fn < 0.0, LaneD{}, fn);
  // tangential (MindlinTangential)
  const LaneD cap = c.mu * lane_abs(fn);
  LaneD sx = c.xix, sy = c.xiy, sz = c.xiz;
  if (dt != 0.0) {
    sx = sx + vtrx * dt;
    sy = sy + vtry * dt;
    sz = sz + vtrz * dt;
    const LaneD sd = sx * nx + sy * ny + sz * nz;
    sx = sx - sd * nx;
    sy = sy - sd * ny;
    sz = sz - sd * nz;
  }
  const LaneD mkt = -kt;
  LaneD ftx = mkt * sx, fty = mkt * sy, ftz = mkt * sz;
  const LaneD s2 = sx * sx + sy * sy + sz * sz;
  const LaneD f2 = kt * kt * s2;
  const LaneMask slip = f2 > cap * cap;
  const LaneD scale = cap / (kt * lane_sqrt(s2));
  const LaneD slx = ftx * scale, sly = fty * scale, slz = ftz * scale;
  ftx = lane_select(slip, slx, ftx - gamma_t * vtrx);
  fty = lane_select(slip, sly, fty - gamma_t * vtry);
  ftz = lane_select(slip, slz, ftz - gamma_t * vtrz);
  o.xix = lane_select(slip, -slx / kt, sx);
  o.xiy = lane_select(slip, -sly / kt, sy);
  o.xiz = lane_select(slip, -slz / kt, sz);
  // force and torques (ContactLaw::evaluate)
  o.fx = fn * nx + ftx;
  o.fy = fn * ny + fty;
  o.fz = fn * nz + ftz;
  const LaneD qx = ny * ftz - nz * fty, qy = nz * ftx - nx * ftz, qz = nx * fty - ny * ftx;
  const LaneD mci = -c_i, mcj = -c_j;
  o.tix = mci * qx;
  o.tiy = mci * qy;
  o.tiz = mci * qz;
  o.tjx = mcj * qx;
  o.tjy = mcj * qy;
  o.tjz = mcj * qz;
  if constexpr (kCdt) {  // ContactLaw::evaluate: T_r taken from i, given to j
    LaneD trx, try_, trz;
    cdt_rolling_lanes(gi, c, fn_el, r_eff, nx, ny, nz, trx, try_, trz);
    o.tix = o.tix - trx;
    o.tiy = o.tiy - try_;
    o.tiz = o.tiz - trz;
    o.tjx = o.tjx + trx;
    o.tjy = o.tjy + try_;
    o.tjz = o.tjz + trz;
  }
  o.delta = delta;
  return o;
}

}  // namespace demlab::dem
