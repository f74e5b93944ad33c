// Creep sub-model: a standard linear solid on the Hertz force (Lee & Radok's viscoelastic Hertz contact
// in the variable u = delta^{3/2}; science.md 7).
//
// F_el = K (u - c q),  K = 4/3 Y* sqrt(R*),  u = delta^{3/2},
// where q relaxes towards u with the time tau: q <- u - (u - q) exp(-dt/tau). A contact held at a fixed
// overlap creeps from the instantaneous modulus E_0 to E_inf = (1 - c) E_0. The relaxed force is the
// elastic force the contact carries, so it is what the damping is added to and what the Coulomb cap and
// the rolling models are handed: a sliding contact never carries more than mu |F_n|.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/contact/geometry.hpp"
#include "core/materials.hpp"

namespace demlab::dem {

// The creep effect's parameters in one force pass.
struct CreepParams {
  double fraction = 0.0;  // c = 1 - E_inf/E_0 [-]
  double keep = 1.0;      // exp(-dt/tau) [-]
};

struct NoCreep {
  static constexpr bool kActive = false;
  static double elastic_force(const PairParams&, const PairGeometry&, double fn_hertz, const CreepParams&,
                              double* /*q*/, bool /*store*/) {
    return fn_hertz;
  }
};

struct SlsCreep {
  static constexpr bool kActive = true;
  // fn_hertz: the instantaneous elastic force K u [N]; q: the contact's relaxed displacement [m^1.5]
  // (null: creep off), relaxed over the step and stored when `store` (not during setup, when no time
  // passes). Returns the relaxed elastic force, >= 0 [N].
  static double elastic_force(const PairParams& p, const PairGeometry& g, double fn_hertz, const CreepParams& c,
                              double* q, bool store) {
    if (!q) return fn_hertz;
    const double u = g.delta * std::sqrt(g.delta);
    const double qn = store ? u - (u - *q) * c.keep : *q;
    if (store) *q = qn;
    const double k_hertz = 4.0 / 3.0 * p.y_eff * std::sqrt(g.r_eff);
    return fn_hertz - k_hertz * std::min(c.fraction * qn, u);
  }
};

}  // namespace demlab::dem
