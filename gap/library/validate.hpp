// `demlab gap library validate LIB` (docs/gap-library.md, "Validation"): every run of the library
// diagnosed as an observation against the library without its packing seed (leave one seed out), and
// again without its candidate (leave one candidate out, where the right answer is `unexplained` or
// `ambiguous`). No DEM run: the figures say how the method does on packings it did not see, not on
// magnitudes it did not see (the selftest's off-grid draws do that).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/gap.hpp"
#include "library/store.hpp"

namespace demlab::gap::library {

// A library run as an observation of the kind the reference LIGGGHTS driver writes: load, settlement,
// hold time, converged flag, failure interval and hold courses, and nothing else (no first-window
// drops, no fields).
Observations as_observation(const RunResult& run, const std::string& name);

struct ValidationCase {
  std::string id, truth;   // the run, and its candidate ("none" for the baseline)
  double magnitude = 0, baseline = 0;
  int seed = 0;
  bool detectable = true;  // inference::detectable at the truth (the baseline: always)
  bool at_range_end = false;   // the truth is the end of its range: the range-end rule answers `unexplained` by design
  std::string verdict;
  double estimate = 0, lo = 0, hi = 0, confidence = 0;
  std::vector<std::string> rivals;
};

struct Validation {
  std::vector<ValidationCase> seed_out;        // leave one seed out
  std::vector<ValidationCase> candidate_out;   // leave one candidate out (and its seed)
  double seconds = 0;
};

Validation validate(const Library& lib, const Holdout& h);
void write_validation_json(const std::filesystem::path& out, const Library& lib, const Validation& v);
// reads, validates, writes LIB/validation.json (or `out`), prints the summary; the exit status
int run_validation(const std::filesystem::path& lib, const std::filesystem::path& out);

}  // namespace demlab::gap::library
