// Applying a foundation load and holding it until equilibrium: the LIGGGHTS reference's hold rule
// (protocol step 5 of the LIGGGHTS reference driver). The load is set at once, or ramped linearly over
// ramp_steps steps from the foundation's previous target (a loading rate), then the run advances in
// chunks, and the hold ends
//   converged  when at least min_chunks chunks ran and the foundation moved less than `tolerance`
//              in the last chunk, or less than `relative_tolerance` x its drop since the load was
//              applied (the adaptive part: a grain bed with CDT rolling resistance never comes to
//              rest, its footing creeps by more than 1 um a chunk for ever, science.md 4.3);
//   stopped    when the foundation dropped more than stop_settlement below its reference height;
//   capped     after max_chunks chunks otherwise (not converged).
// Who decides what the outcome means (failure or not) is the load-controller's business.
#pragma once

#include <functional>
#include <vector>

#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::dem {

struct HoldSpec {
  long chunk_steps = 250;
  int min_chunks = 3;
  int max_chunks = 60;
  double tolerance = 1e-6;        // [m] foundation movement per chunk
  double relative_tolerance = 0;  // [-] of the drop since the load was applied (0 = off)
  double stop_settlement = 0.0;   // [m] below reference_z; 0 = never stop
  double reference_z = 0.0;       // foundation base height the settlement is measured from [m]
  long ramp_steps = 0;            // steps over which the target rises linearly to the new load (0 = at once)
};

struct HoldOutcome {
  bool converged = false;
  bool stopped = false;
  int chunks = 0;
  long steps = 0;
  double last_move = 0.0;         // |dz| of the foundation in the last chunk [m]
  double force_ratio = 0.0;       // mean over the last chunk of grain force / (target + own weight) [-]
  // the hold's time course: how fast the footing answered the load
  double first_move = 0.0;        // foundation drop over the first chunk (down > 0) [m]
  double half_chunks = 0.0;       // chunks until half of the hold's drop, interpolated; 0 without a drop [-]
  long ramp_steps = 0;            // steps of the ramp before the hold
  std::vector<double> drop;       // the drop since the load was applied, after each chunk (down > 0) [m]
};

// The first time, in chunks and interpolated linearly within a chunk, at which the drop reaches half
// of its final value drop.back(); drop[c] is the drop after chunk c + 1, from 0 at the start. A drop
// that rises and falls back counts its first crossing. 0 when the final drop is not positive.
double half_time_chunks(const std::vector<double>& drop);

// Raises s.foundation.target_force to target_force (at once, or over spec.ramp_steps steps) and holds.
// on_chunk(k, outcome so far) runs after every hold chunk k >= 1, and with k = 0 after every chunk_steps
// steps of the ramp (progress, servicing sockets); returning false aborts (outcome not converged). The
// hold's chunks, drop and time course count from the end of the ramp; `steps` includes the ramp.
HoldOutcome hold_load(const Model& m, State& s, Workspace& ws, double target_force, const HoldSpec& spec,
                      const std::function<bool(int, const HoldOutcome&)>& on_chunk = {});

}  // namespace demlab::dem
