// `demlab gap --library LIB --confirm N` (docs/gap-library.md, "Confirmation"): the diagnosis's best
// candidate simulated at its fitted magnitude on N of the library's packing seeds, so the held-out
// rows' shrink is checked by the engine and not only by the emulator. The runs pair with the
// library's baseline runs of the same seeds, as the library's own candidate runs do.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "exec/executor.hpp"
#include "library/diagnose.hpp"

namespace demlab::gap::library {

struct Confirmation {
  std::string candidate;
  double magnitude = 0;
  std::vector<int> seeds;
  std::vector<std::string> run_ids;
  double run_seconds = 0;
  // held-out rows against the simulated prediction (the baseline's seed mean plus the runs' mean
  // paired difference from their own packings' baseline runs)
  double heldout_chi2 = 0, gap_after = 0, shrink = 0;
  // the simulated response against the emulator's at the same magnitude, on every row: chi2 of the
  // difference with both means' covariances, its rows and p-value
  double emulator_chi2 = 0, emulator_p = 1;
  long rows = 0;
};

// The prediction of `runs` (one per seed, rows as the library's samples) given the baseline's
// samples of the same seeds: the paired differences' mean added to the baseline's seed mean.
emulator::Prediction simulated_prediction(const emulator::Prediction& baseline, const std::vector<Eigen::VectorXd>& runs,
                                          const std::vector<Eigen::VectorXd>& baseline_runs);

// Runs the confirmation of `d`'s best candidate (throws InputError when `n` is not 1..the library's
// seeds, or when nothing is ranked).
Confirmation confirm(const Library& lib, const Diagnosis& d, int n, const std::filesystem::path& cache, const exec::ExecConfig& exec);

}  // namespace demlab::gap::library
