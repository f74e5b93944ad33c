// Damping sub-model: viscous dashpots from the coefficient of restitution (LIGGGHTS hertz damping;
// contact-model.md §1-2). gamma = -2 sqrt(5/6) beta sqrt(S m*), with the same beta at every overlap
// (Tsuji-type nonlinear damping, so e does not depend on impact speed).
#pragma once

#include <cmath>

#include "core/contact/hertz.hpp"

namespace demlab::dem {

struct DampingCoefficients {
  double gamma_n;   // normal damping coefficient [N s/m], >= 0
  double gamma_t;   // tangential damping coefficient [N s/m], >= 0
};

struct RestitutionDamping {
  static constexpr double kSqrtFiveSixths = 0.91287092917527685576161630466800355658790782499663875;
  // gamma_t = gamma_n sqrt(k_t/S_n), and k_t/S_n = 4 G*/Y* is fixed per material pair: one square root
  // instead of two (equal to LIGGGHTS's two-root form to rounding).
  static DampingCoefficients coefficients(const PairParams& p, const PairGeometry& g,
                                          const HertzStiffness& k) {
    const double gn = -2.0 * kSqrtFiveSixths * p.beta * std::sqrt(k.sn * g.m_eff);
    return {gn, gn * p.damping_ratio_t};
  }
};

}  // namespace demlab::dem
