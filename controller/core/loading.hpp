// The load-controller's logic, free of any bus: the loading program, the record of load steps, and
// bearing-failure detection. The service (controller/service) feeds it the solver's hold outcomes.
//
// Failure criterion (documented in docs/controller.md). Load step k (k >= 1) is a bearing failure when
//   (a) the hold stopped because the settlement passed the scenario's stop_settlement (default B/2); or
//   (b) it did not reach equilibrium within the cap, and either
//       - its settlement per kPa exceeds `increment_factor` x the elastic trend (the median settlement
//         per kPa of the preceding converged steps, at least `min_trend_steps` of them), or
//       - the grains carried less than `force_ratio_min` of the target in the last chunk (the footing
//         is plunging: LIGGGHTS case a fell to 38 %).
// A step that merely fails to converge while the footing creeps slowly, or a large increment that
// still reaches equilibrium (a local collapse that re-seats, as LIGGGHTS saw at full scale at 69.65
// kPa), is recorded and loading continues. The failure is reported as "between A and B kPa": A is the
// last converged load before the failing step, B the failing step's load.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace demlab::ctl {

struct FailureCriterion {
  double increment_factor = 5.0;   // (b): settlement per kPa against the elastic trend [-]
  int min_trend_steps = 3;         // converged steps needed before (b) can fire on the increment
  int trend_window = 8;            // the trend is the median over the last this many converged steps
  double force_ratio_min = 0.7;    // (b): plunging when the grains carry less than this of the target
  double stop_settlement_m = 0.0;  // (a): informational; the solver's hold stops there
  int post_failure_steps = 0;      // load steps applied after the failure was detected
};

struct StepRecord {
  int index = 0;
  double load_kPa = 0;
  bool converged = false;
  bool stopped = false;
  int chunks = 0;
  long steps = 0;
  double settlement_m = 0;          // foundation base drop from its placement [m]
  double force_ratio = 0;
  double last_chunk_move_m = 0;
  double first_chunk_move_m = 0;    // the footing's drop over the hold's first chunk [m]
  double half_settle_chunks = 0;    // chunks until half of the hold's drop [-]
  double kinetic_energy_J = 0;
  double unbalanced_ratio = 0;
  int contacts = 0;
  double wall_time_s = 0;
  double sim_time_s = 0;            // at the end of the hold
  long step_end = 0;
};

struct FailureVerdict {
  bool detected = false;
  int step_index = -1;              // the failing load step
  double load_before_kPa = 0;       // last converged load before it
  double load_after_kPa = 0;        // its load
  double settlement_mm = 0;         // settlement (from the end of step 0) at the end of the failing step
  std::string reason;
};

class LoadRecord {
 public:
  explicit LoadRecord(FailureCriterion c = {}) : crit_(c) {}
  // Adds the outcome of the next load step (indices must follow 0, 1, 2, ...; a repeated index
  // replaces nothing and returns false, so a replayed reply is recorded once).
  bool add(const StepRecord& r);
  const std::vector<StepRecord>& steps() const { return steps_; }
  // Settlement measured from the end of the first load step, as the paper does [mm].
  double relative_settlement_mm(std::size_t k) const;
  // Assesses the latest step; once a failure was found it stays (the first one is the verdict).
  const FailureVerdict& verdict() const { return verdict_; }
  // True when the controller should stop applying loads.
  bool finished() const;
  // The elastic trend before step k: median settlement per kPa of earlier converged steps [m/kPa], or
  // nullopt without enough of them.
  std::optional<double> trend_before(std::size_t k) const;
  // Drops steps with index >= n (resume from a checkpoint taken after step n - 1).
  void truncate(std::size_t n);

 private:
  void assess(std::size_t k);
  FailureCriterion crit_;
  std::vector<StepRecord> steps_;
  FailureVerdict verdict_;
};

// load_settlement.csv: step, load, settlement from the end of step 0 (the paper's zero), and the hold details.
std::string csv_header();
std::string csv_row(const LoadRecord& rec, std::size_t k);

}  // namespace demlab::ctl
