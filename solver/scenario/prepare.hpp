// The preparation of a run, shared by `demlab pack` and the dem-solver service:
//   1. grains on the insertion lattice (or imported from a LIGGGHTS dump), settled under gravity;
//   2. the bed report (surface height, porosity, coordination);
//   3. the surcharge and the foundation, in the order the scenario's surcharge mode needs:
//      dead_load: dead load on the top grains, relaxation, foundation placed on the surface;
//      beads:     foundation placed and seated under the first load, held, beads poured and settled.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/measures.hpp"
#include "core/packing.hpp"
#include "core/step.hpp"
#include "scenario/scenario.hpp"

namespace demlab::scn {

struct PrepareReport {
  dem::SettleReport settle;
  dem::BedReport bed;
  SurchargeReport surcharge;
  long surcharge_steps = 0;       // relaxation (dead_load) or bead settling (beads) steps
  bool surcharge_quiet = true;    // beads: settled below v_rms_quiet
  double foundation_z = 0.0;      // base height where the foundation was placed [m]
  double wall_seconds = 0.0;
};

// phase: "settling" | "surcharge" | "seating"; called after every chunk of the settling loops.
using PrepareProgress = std::function<void(const std::string& phase, long step, const dem::Quietness& q)>;

// Runs steps 1-3 on a model and state fresh from build_model/create_grains. Between stages it calls
// `after_settle` (may be empty) with the settled bed, before the surcharge is applied.
PrepareReport prepare_run(const Scenario& sc, dem::Model& m, dem::State& s, dem::Workspace& ws,
                          const PrepareProgress& progress = {},
                          const std::function<void(const dem::State&)>& after_settle = {});

}  // namespace demlab::scn
