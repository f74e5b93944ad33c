// `demlab gap selftest`: the diagnosis checked blind (docs/gap.md, "demlab gap selftest"). Each trial
// draws a hidden cause and magnitude from the seed, runs it on a packing the diagnosis never uses,
// writes the pseudo-observation, diagnoses it without telling it, and scores the answer; the truth is
// an input of the scoring only, never of the diagnosis.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "driver/diagnosis.hpp"

namespace demlab::gap::driver {

struct SelftestOptions {
  int trials = 10;                       // pseudo-observations drawn
  long seed = 1;                         // the draw's seed
  std::vector<int> only;                 // the trials to run, sorted (all of them when every one is)
  double noise_mm = 0.03;                // Gaussian reading error of each settlement [mm]
  fs::path out;                          // selftest.json and trial-i/ folders
  fs::path cache_dir;                    // the run cache
  bool judge_truth = true;               // also run each hidden cause at its true magnitude on the diagnosis's seeds
  std::vector<double> field_fractions;   // field observations at these fractions of the hidden run's failure load ...
  std::string fields_spec;               // ... as given (--fields), for messages
  double field_noise = 0.05;             // their error [% strain]
  bool with_course = false;              // hold courses too ...
  double course_error = 0;               // ... each reading with this error [mm]
};

// Runs the trials of `o` against the baseline `st`; writes selftest.json after every trial. Returns 0.
int run_selftest(Settings st, const SelftestOptions& o, const ExecConfig& ec);

}  // namespace demlab::gap::driver
