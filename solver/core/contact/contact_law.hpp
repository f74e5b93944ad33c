// The contact law, composed at compile time from its sub-models (LIGGGHTS/MercuryDPM style) and
// evaluated in a fixed order (LIGGGHTS contact_models.h surfacesIntersect; LAMMPS granular_model
// calculate_forces):
//   normal (Hertz elastic force) -> creep (the elastic force the contact carries) -> damping (the normal
//   force F_n) -> cohesion (an attraction beside F_n) -> tangential (Coulomb cap mu |F_n| handed over)
//   -> rolling (F_n and the elastic force handed over) -> torques.
// No sub-model reads another's members: every hand-off is an argument. A slot that is switched off is
// a type whose code compiles away, so the dry law is the same arithmetic with or without the slots.
#pragma once

#include <cmath>
#include <type_traits>

#include "core/contact/cohesion.hpp"
#include "core/contact/creep.hpp"
#include "core/contact/geometry.hpp"
#include "core/contact/hertz.hpp"
#include "core/contact/mindlin.hpp"
#include "core/contact/restitution_damping.hpp"
#include "core/contact/rolling.hpp"
#include "core/materials.hpp"

namespace demlab::dem {

// Per-contact history handed to the law: pointers into the owner's struct-of-arrays storage.
struct ContactHistory {
  double* shear;              // tangential displacement xi [m] (3)
  double* rolling;            // EPSD2 spring torque [N m] (3), null for models without history
  double* creep = nullptr;    // relaxed displacement q of the creep model [m^1.5] (1), null when off
};

struct ContactForce {
  V3 force;        // force on i (j receives -force) [N]
  V3 torque_i;     // torque on i [N m]
  V3 torque_j;     // torque on j [N m] (ignored for walls)
  double fn;       // signed normal force along n, cohesion included (positive = repulsive) [N]
};

struct LawOptions {
  bool limit_force = false;   // clamp F_n >= 0 (LIGGGHTS `limitForce`, off by default)
  bool shear_update = true;   // integrate the history (false during setup, as LIGGGHTS)
};

// What the optional slots need beyond the pair's parameters, handed to every evaluation.
struct ContactEffects {
  CreepParams creep;                    // creep slot
  double cohesion_energy_density = 0.0; // cohesion slot [J/m^3]
  double cohesion_area = 0.0;           // this contact's SJKR area, computed by the caller [m^2]
};

template <class Normal, class Damping, class Tangential, class Rolling = NoRolling, class Cohesion = NoCohesion,
          class Creep = NoCreep>
struct ContactLaw {
  using RollingModel = Rolling;
  // this law with other cohesion and creep slots (the effects' variant of the same law)
  template <class OtherCohesion, class OtherCreep>
  using WithSlots = ContactLaw<Normal, Damping, Tangential, Rolling, OtherCohesion, OtherCreep>;

  static ContactForce evaluate(const PairParams& p, const PairGeometry& g, ContactHistory h, double dt,
                               const LawOptions& opt, const ContactEffects& fx = {}) {
    const auto k = Normal::stiffness(p, g);
    const auto damp = Damping::coefficients(p, g, k);
    double fn_el = Normal::elastic_force(k, g);
    if constexpr (Creep::kActive) fn_el = Creep::elastic_force(p, g, fn_el, fx.creep, h.creep, opt.shear_update);
    double fn = fn_el - damp.gamma_n * g.vn;
    if (opt.limit_force && fn < 0.0) fn = 0.0;

    ContactForce out;
    const V3 ft =
        Tangential::force(g, k.kt, damp.gamma_t, p.friction * std::fabs(fn), opt.shear_update ? dt : 0.0, h.shear);
    if constexpr (Cohesion::kActive) {
      // beside F_n, not in it: LIGGGHTS `cohesion sjkr` with tangential_reduce off
      out.fn = fn + Cohesion::force(fx.cohesion_energy_density, fx.cohesion_area);
    } else {
      out.fn = fn;
    }
    out.force = out.fn * g.n + ft;
    const V3 nxft = g.n.cross(ft);
    out.torque_i = -g.c_i * nxft;
    out.torque_j = -g.c_j * nxft;
    if constexpr (!std::is_same_v<Rolling, NoRolling>) {
      const V3 tr = Rolling::torque(g, p.rolling, fn, fn_el, k.kt, dt, h.rolling, opt.shear_update);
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

// The same law with the optional slots of Model::effects (cohesion and creep) in place.
template <class Law>
using WithEffects = typename Law::template WithSlots<SjkrCohesion, SlsCreep>;

}  // namespace demlab::dem
