// Normal sub-model: Hertz (LIGGGHTS `model hertz`, normal_model_hertz.h; contact-model.md §1).
#pragma once

#include <cmath>

#include "core/contact/geometry.hpp"
#include "core/materials.hpp"

namespace demlab::dem {

// Stiffnesses at the current overlap, shared by the damping, tangential and rolling sub-models.
struct HertzStiffness {
  double kn;   // normal secant stiffness 4/3 Y* sqrt(R* delta) [N/m]
  double sn;   // normal tangent stiffness 2 Y* sqrt(R* delta) [N/m]
  double kt;   // Mindlin tangential stiffness 8 G* sqrt(R* delta) [N/m]
};

struct HertzNormal {
  static HertzStiffness stiffness(const PairParams& p, const PairGeometry& g) {
    const double s = std::sqrt(g.r_eff * g.delta);
    return {4.0 / 3.0 * p.y_eff * s, 2.0 * p.y_eff * s, 8.0 * p.g_eff * s};
  }
  // Elastic part kn*delta = 4/3 Y* sqrt(R*) delta^{3/2} [N].
  static double elastic_force(const HertzStiffness& k, const PairGeometry& g) { return k.kn * g.delta; }
};

}  // namespace demlab::dem
