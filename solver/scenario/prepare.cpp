#include "scenario/prepare.hpp"

#include <chrono>

namespace demlab::scn {

PrepareReport prepare_run(const Scenario& sc, dem::Model& model, dem::State& state, dem::Workspace& ws,
                          const PrepareProgress& progress, const std::function<void(const dem::State&)>& after_settle) {
  PrepareReport r;
  const auto t0 = std::chrono::steady_clock::now();
  // The bed is prepared without the liquid's viscous forces, which change how fast grains settle, not
  // where they come to rest; buoyancy, adhesion and creep stay on. A 3.4 mm PDMS grain sinks at
  // ~7 mm/s in a 0.9 Pa s liquid, so sedimenting the bed would take ~10 s of simulated time, and the
  // v_rms criterion reads that slow drift as quiet: such a bed had a coordination of 1.8 instead of
  // 4.3 when the foundation landed on it. The experiment's grains had long settled in their liquid.
  struct DragOff {
    dem::Model& m;
    double viscosity;
    ~DragOff() { m.effects.fluid_viscosity = viscosity; }
  } drag_off{model, model.effects.fluid_viscosity};
  model.effects.fluid_viscosity = 0.0;
  auto cb = [&](const char* phase) {
    return [&progress, phase](long step, const dem::Quietness& q) {
      if (progress) progress(phase, step, q);
    };
  };
  if (sc.settle.enabled) {
    r.settle = dem::settle(model, state, ws, sc.settle, cb("settling"));
  } else {
    // an imported bed that is already settled (the LIGGGHTS reference starts loading from its restart)
    dem::prepare(model, state, ws);
    r.settle.settled = true;
    r.settle.v_rms = dem::quietness(model, state).v_rms;
  }
  r.bed = dem::analyze_bed(model, state, sc.box.width, sc.box.thickness, model.materials.find(sc.grains.material));
  if (after_settle) after_settle(state);

  if (sc.foundation.enabled && sc.surcharge.mode == "beads") {
    // the experiment's order: foundation on the surface, seated under the first load of the ladder so
    // beads cannot slip under its edges, then held fixed while the beads are poured beside it
    place_foundation(sc, model, state);
    state.foundation.target_force = model.foundation.force_of_pressure(load_ladder(sc).front() * 1e3);
    dem::prepare(model, state, ws);
    dem::run(model, state, ws, static_cast<long>(sc.surcharge.relax_steps));
    state.foundation.target_force = 0.0;
    const dem::FoundationControl control = model.foundation.control;
    model.foundation.control = dem::FoundationControl::kFixed;
    r.surcharge = apply_surcharge(sc, model, state);
    const dem::SettleReport bs = dem::settle(model, state, ws, sc.settle, cb("surcharge"));
    r.surcharge_steps = bs.steps;
    r.surcharge_quiet = bs.settled;
    model.foundation.control = control;
    dem::prepare(model, state, ws);
  } else if (sc.foundation.enabled) {
    r.surcharge = apply_surcharge(sc, model, state);
    if (sc.surcharge.mode != "none") {
      r.surcharge_steps = static_cast<long>(sc.surcharge.relax_steps);
      dem::prepare(model, state, ws);
      dem::run(model, state, ws, r.surcharge_steps);
      if (progress) progress("surcharge", state.step, dem::quietness(model, state));
    }
    place_foundation(sc, model, state);
    dem::prepare(model, state, ws);
  }
  if (drag_off.viscosity > 0.0) {
    // forces with the viscous terms for the first step; the dry path is left as it was (an extra list
    // build perturbs the trajectory: it moved the LIGGGHTS agreement case's settlements by up to 17 %)
    model.effects.fluid_viscosity = drag_off.viscosity;
    dem::prepare(model, state, ws);
  }
  r.foundation_z = state.foundation.z;
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace demlab::scn
