// Tangential sub-model: Mindlin spring with history and the Coulomb cap (LIGGGHTS `tangential history`,
// tangential_model_history.h; contact-model.md §2).
//
// Total-displacement form: the stored shear displacement xi is integrated from the contact-point
// velocity, projected onto the current tangent plane (no rescaling), and the force is -k_t(delta) xi.
// On slip the history is truncated to the Coulomb limit and no dashpot is added.
#pragma once

#include "core/contact/geometry.hpp"

namespace demlab::dem {

struct MindlinTangential {
  // xi: the contact's shear displacement history [m] (3), updated in place.
  // coulomb_cap: mu |F_n| handed over by the law (|F_n| includes damping) [N].
  // Returns the tangential force on i [N].
  // dt = 0 skips the history update (LIGGGHTS setup: shearupdate off).
  static V3 force(const PairGeometry& g, double kt, double gamma_t, double coulomb_cap, double dt,
                    double* xi) {
    V3 s(xi[0], xi[1], xi[2]);
    if (dt != 0.0) {
      s += g.v_tr * dt;
      s -= s.dot(g.n) * g.n;  // rotate the history into the current tangent plane
    }
    V3 ft = -kt * s;
    // Coulomb test on squares (k_t|xi| > cap): no square root in the common stick case
    const double f2 = kt * kt * s.squaredNorm();
    if (f2 > coulomb_cap * coulomb_cap) {
      ft *= coulomb_cap / (kt * s.norm());
      s = -ft / kt;
    } else {
      ft -= gamma_t * g.v_tr;
    }
    xi[0] = s.x;
    xi[1] = s.y;
    xi[2] = s.z;
    return ft;
  }
};

}  // namespace demlab::dem
