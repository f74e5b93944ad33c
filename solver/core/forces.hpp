// Force evaluation: stages 3-5 of step() (see step.hpp).
#pragma once

#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::dem {

// Evaluates every contact, gravity and external forces into s.force / s.torque, and the grains'
// force on the foundation into s.foundation. Lists must be valid.
// setup = true evaluates without integrating the tangential history (LIGGGHTS setup()).
void compute_forces(const Model& m, State& s, Workspace& ws, bool setup = false);

// The lubrication coefficient 6 pi eta R*^2 / max(h, min_gap) is capped at m* / (2 dt), the stable limit
// of an explicit step. This is the coefficient between grains of masses mi, mj at step dt.
inline double lubrication_cap(double mi, double mj, double dt) { return 0.5 * mi * mj / (mi + mj) / dt; }
// The viscosity at which two equal grains of radius r and density rho, at the gap min_gap or closer,
// reach that cap. Above it their lubrication no longer grows with eta, so the drag saturates and
// depends on the step [Pa s].
double lubrication_cap_viscosity(double r, double rho, double dt, double min_gap);

// compute_forces, then the second half kick of velocity Verlet for every particle, and the NaN and
// left-the-box checks: the force evaluation and stage 6 of step() fused in one pass.
void compute_forces_and_kick(const Model& m, State& s, Workspace& ws);

}  // namespace demlab::dem
