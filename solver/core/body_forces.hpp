// The forces on a grain that are not contacts: weight (less buoyancy), the applied load, Stokes drag.
#pragma once

#include "core/contact/geometry.hpp"
#include "core/fluid.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace demlab::dem {

// The dry body force of a grain of mass w under gravity g with the applied load ext[0..2]: its weight
// and the load (no torque).
inline V3 weight_and_load(const double* ext, double w, const V3& g) {
  return V3(ext[0] + w * g.x, ext[1] + w * g.y, ext[2] + w * g.z);
}

// Body force f and torque t of grain i; kFx: with the liquid of Model::effects (core/fluid.hpp).
template <bool kFx>
inline void body_forces(const Model& m, const State& s, int i, V3& f, V3& t) {
  const double* ext = s.external_force.data() + 3 * i;
  if constexpr (kFx) {
    const double* v = s.v.data() + 3 * i;
    const double* w = s.omega.data() + 3 * i;
    fluid_body_forces(m.effects, m.gravity, s.mass[i], s.radius[i], ext, V3(v[0], v[1], v[2]), V3(w[0], w[1], w[2]),
                      f, t);
    return;
  }
  f = weight_and_load(ext, s.mass[i], V3(m.gravity));
  t = V3::Zero();
}

}  // namespace demlab::dem
