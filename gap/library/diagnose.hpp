// `demlab gap --observed OBS --library LIB --out DIR` (docs/gap-library.md): an observation diagnosed
// against a response library, with no DEM run: its rows, the library's runs as values of them, the
// emulator, the evidence and the verdict; gap.json and predictions.csv.
#pragma once

#include <filesystem>
#include <set>
#include <string>

#include "core/gap.hpp"
#include "emulator/emulator.hpp"
#include "inference/evidence.hpp"
#include "library/store.hpp"

namespace demlab::gap::library {

struct Diagnosis {
  std::vector<Feature> features;
  inference::Observed observed;
  std::vector<Candidate> candidates;            // the emulator's, in its order
  std::vector<emulator::Prediction> at_best;    // per candidate, at its best magnitude
  emulator::Prediction baseline;
  inference::Result result;
  double seconds = 0;
};

// The whole diagnosis of `obs` against `lib` (seeds in `leave_out` not used).
Diagnosis diagnose(const Library& lib, const Observations& obs, const Holdout& h, const inference::Levels& lv = {}, const std::set<int>& leave_out = {});

void write_library_gap_json(const std::filesystem::path& out, const Library& lib, const Observations& obs, const std::string& holdout_spec,
                            const Diagnosis& d);

// reads, diagnoses, writes, prints; the exit status
int run_library_diagnosis(const std::filesystem::path& lib, const std::string& observed, const std::string& holdout_spec, const std::filesystem::path& out);

}  // namespace demlab::gap::library
