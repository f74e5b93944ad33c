// The contact law, composed at compile time from its sub-models (LIGGGHTS/MercuryDPM style) and
// evaluated in a fixed order (LAMMPS granular_model calculate_forces):
//   geometry -> normal stiffness -> damping -> normal force -> tangential (Coulomb cap mu|Fn| handed
//   over) -> rolling (Fn handed over) -> torques.
// No sub-model reads another's members: every hand-off is an argument.
#pragma once

#include <cmath>
#include <type_traits>

#include "core/contact/geometry.hpp"
#include "core/contact/hertz.hpp"
#include "core/contact/mindlin.hpp"
#include "core/contact/restitution_damping.hpp"
#include "core/contact/rolling.hpp"
#include "core/materials.hpp"

namespace demlab::dem {

// Per-contact history handed to the law: pointers into the owner's struct-of-arrays storage.
struct ContactHistory {
  double* shear;     // tangential displacement xi [m] (3)
  double* rolling;   // EPSD2 spring torque [N m] (3), may be null for models without history
};

struct ContactForce {
  V3 force;        // force on i (j receives -force) [N]
  V3 torque_i;     // torque on i [N m]
  V3 torque_j;     // torque on j [N m] (ignored for walls)
  double fn;       // signed normal force magnitude along n (positive = repulsive) [N]
};

struct LawOptions {
  bool limit_force = false;   // clamp F_n >= 0 (LIGGGHTS `limitForce`, off by default)
  bool shear_update = true;   // integrate the tangential history (false during setup, as LIGGGHTS)
};

template <class Normal, class Damping, class Tangential, class Rolling = NoRolling>
struct ContactLaw {
  using RollingModel = Rolling;

  static ContactForce evaluate(const PairParams& p, const PairGeometry& g, ContactHistory h,
                               double dt, const LawOptions& opt) {
    const auto k = Normal::stiffness(p, g);
    const auto damp = Damping::coefficients(p, g, k);
    const double fn_el = Normal::elastic_force(k, g);
    double fn = fn_el - damp.gamma_n * g.vn;
    if (opt.limit_force && fn < 0.0) fn = 0.0;

    ContactForce out;
    out.fn = fn;
    const V3 ft =
        Tangential::force(g, k.kt, damp.gamma_t, p.friction * std::fabs(fn), opt.shear_update ? dt : 0.0, h.shear);
    out.force = fn * g.n + ft;
    const V3 nxft = g.n.cross(ft);
    out.torque_i = -g.c_i * nxft;
    out.torque_j = -g.c_j * nxft;
    if constexpr (!std::is_same_v<Rolling, NoRolling>) {
      const V3 tr = Rolling::torque(g, p.rolling, fn, fn_el, k.kt, dt, h.rolling);
      out.torque_i -= tr;
      out.torque_j += tr;
    }
    return out;
  }
};

using LiggghtsHertzMindlin = ContactLaw<HertzNormal, RestitutionDamping, MindlinTangential, NoRolling>;
using LiggghtsHertzMindlinCdt =
    ContactLaw<HertzNormal, RestitutionDamping, MindlinTangential, CdtRolling>;
using HertzMindlinEpsd2 = ContactLaw<HertzNormal, RestitutionDamping, MindlinTangential, Epsd2Rolling>;

}  // namespace demlab::dem
