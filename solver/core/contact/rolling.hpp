// Rolling-resistance sub-models (contact-model.md §3; reference/science.md §4.3).
//  * NoRolling    - LIGGGHTS `rolling_friction off`
//  * CdtRolling   - constant directional torque (LIGGGHTS `cdt`, type A of Ai et al. 2011). No spring:
//                   the torque flips with the relative spin, so a grain never comes to rest (jitter).
//  * Epsd2Rolling - elastic-plastic spring (LIGGGHTS `epsd2`, k_r = k_t R*^2, Iwashita & Oda 1998;
//                   no dashpot, Wensrich & Katterfeld 2012). Reaches a true static state.
// Each returns the rolling torque T_r; the law applies -T_r to i and +T_r to j. `store` is false during
// setup, when LIGGGHTS evaluates the torque with the full step but keeps the history as it was
// (rolling_model_epsd2.h: update_history = computeflag && shearupdate).
#pragma once

#include <cmath>

#include "core/contact/geometry.hpp"

namespace demlab::dem {

struct NoRolling {
  static constexpr bool kHasHistory = false;
  static V3 torque(const PairGeometry&, double /*mu_r*/, double /*fn*/, double /*fn_elastic*/,
                     double /*kt*/, double /*dt*/, double* /*hist*/, bool /*store*/) {
    return V3::Zero();
  }
};

struct CdtRolling {
  static constexpr bool kHasHistory = false;
  // fn_elastic = k_n delta (no damping) [N].
  static V3 torque(const PairGeometry& g, double mu_r, double /*fn*/, double fn_elastic,
                     double /*kt*/, double /*dt*/, double* /*hist*/, bool /*store*/) {
    const double wmag = g.w_roll.norm();
    if (!(wmag > 0.0)) return V3::Zero();
    // normalised by the full |w_rel| before the torsional part is removed, as LIGGGHTS does
    V3 t = (mu_r * fn_elastic * g.r_eff / wmag) * g.w_roll;
    t -= t.dot(g.n) * g.n;
    return t;
  }
};

struct Epsd2Rolling {
  static constexpr bool kHasHistory = true;
  // hist: the stored spring torque [N m] (3), updated in place when `store`. fn = normal force with
  // damping [N]. The stored torque is not rotated with the contact: LIGGGHTS 3.8 adds the increment to
  // the stored vector as it is (golden cases j_pair_epsd2, k_wall_epsd2_setup).
  static V3 torque(const PairGeometry& g, double mu_r, double fn, double /*fn_elastic*/, double kt,
                     double dt, double* hist, bool store) {
    const V3 wt = g.w_roll - g.w_roll.dot(g.n) * g.n;  // tangential part of the relative spin
    const double kr = kt * g.r_eff * g.r_eff;
    V3 t(hist[0], hist[1], hist[2]);
    t += (dt * kr) * wt;
    const double tmag = t.norm();
    const double tmax = std::fabs(fn) * g.r_eff * mu_r;
    if (tmag > tmax) t *= tmax / tmag;
    if (!store) return t;
    hist[0] = t.x;
    hist[1] = t.y;
    hist[2] = t.z;
    return t;
  }
};

}  // namespace demlab::dem
