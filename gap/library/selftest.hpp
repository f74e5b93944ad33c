// `demlab gap selftest --library LIB` (docs/gap-library.md, "Selftest"): hidden causes drawn at
// magnitudes off the library's grid, each run on a packing seed the library never used, diagnosed
// blind against the library; the truth is joined only when scoring. The runs go through the run
// cache and the sweep executors, so a selftest resumes as a build does.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "exec/executor.hpp"

namespace demlab::gap::library {

struct SelftestOptions {
  std::filesystem::path library, out, cache;   // cache: default OUT/cache
  long seed = 1;       // the draw's seed; seed 1 is the development seed, figures are reported from others
  int trials = 20;
  exec::ExecConfig exec;
};

// The hidden cause of one trial: a candidate (or "none") and its magnitude, and the packing seed
// index it runs on (1000 + 100 seed + trial: never a library seed).
struct Trial {
  int index = 0;
  std::string truth = "none";
  double magnitude = 0;
  int seed_index = 0;
};
// The draws of a selftest: `none` with probability 1 / (candidates + 1), else a candidate uniformly,
// at a magnitude uniform in its selftest draw range (catalogue.cpp: trial_lo..trial_hi).
std::vector<Trial> draw_trials(const std::vector<std::string>& names, const std::vector<std::pair<double, double>>& ranges, long seed, int trials);

int run_library_selftest(const SelftestOptions& o);

}  // namespace demlab::gap::library
