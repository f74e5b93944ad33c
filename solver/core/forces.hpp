// Force evaluation: stages 3-5 of step() (see step.hpp).
#pragma once

#include "core/fluid.hpp"  // lubrication_cap, lubrication_cap_viscosity
#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::dem {

// Evaluates every contact, gravity and external forces into s.force / s.torque, and the grains'
// force on the foundation into s.foundation. Lists must be valid.
// setup = true evaluates without integrating the tangential history (LIGGGHTS setup()).
void compute_forces(const Model& m, State& s, Workspace& ws, bool setup = false);

// compute_forces, then the second half kick of velocity Verlet for every particle, and the NaN and
// left-the-box checks: the force evaluation and stage 6 of step() fused in one pass. Reads the grains
// from ws.grains, which the drift of step() has just refreshed.
void compute_forces_and_kick(const Model& m, State& s, Workspace& ws);

}  // namespace demlab::dem
