// `demlab gap --observed OBS --library LIB --out DIR` (docs/gap-library.md): an observation diagnosed
// against a response library, with no DEM run: its rows, the library's runs as values of them, the
// emulator, the evidence and the verdict; gap.json and predictions.csv.
#pragma once

#include <filesystem>
#include <set>
#include <string>

#include "core/gap.hpp"
#include "exec/executor.hpp"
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
  // per candidate (the emulator's order): its response drawn in the report, the predicted failure
  // load (or, without a failure row, the last settlement row) at magnitudes across its span, and
  // the magnitudes the library ran
  std::string response_row;
  std::vector<std::vector<double>> response_x, response_y, nodes;
  inference::Result result;
  double seconds = 0;
};

// What of the library a diagnosis may use: validation leaves a seed, or a candidate, out.
struct Selection {
  std::set<int> seeds_out;
  std::string candidate_out;
};

// The whole diagnosis of `obs` against `lib`.
Diagnosis diagnose(const Library& lib, const Observations& obs, const Holdout& h, const inference::Levels& lv = {}, const Selection& sel = {});
// The emulator of `lib` for the rows `features` of an observation starting at `first_load_kPa`.
emulator::Emulator emulator_for(const Library& lib, const std::vector<Feature>& features, double first_load_kPa, const Selection& sel = {});

struct Confirmation;   // confirm.hpp
// gap.json; with `c`, its confirmation runs too
void write_library_gap_json(const std::filesystem::path& out, const Library& lib, const Observations& obs, const std::string& holdout_spec,
                            const Diagnosis& d, const Confirmation* c = nullptr);

struct DiagnosisOptions {
  std::filesystem::path library, out, cache;   // cache: default OUT/cache (only with confirm)
  std::string observed, holdout_spec;
  int confirm = 0;                             // DEM runs at the best candidate's fitted magnitude
  exec::ExecConfig exec;
};
// reads, diagnoses, confirms when asked, writes, prints; the exit status
int run_library_diagnosis(const DiagnosisOptions& o);

}  // namespace demlab::gap::library
