// An observation against a response library (docs/gap-library.md): whether its protocol is the
// library's, the library's runs as values of its rows, and its rows as the statistics take them.
#pragma once

#include <set>
#include <vector>

#include "core/gap.hpp"
#include "emulator/emulator.hpp"
#include "inference/evidence.hpp"
#include "library/store.hpp"

namespace demlab::gap::library {

// InputError naming the mismatch when the observation was not made in the library's protocol: a load
// step that is not one of the library's ladder (or a ladder that starts elsewhere), loads or a
// failure above the library's load cap, fields at loads other than the library's field loads, or
// photoelastic images (a library keeps no images: their G² depends on the observation's fringe value).
void check_protocol(const Library& lib, const Observations& obs);

// One library run's values of the rows `f`: the curve's rows as predict() reads them, the field rows
// from its fields.csv (InputError naming the run when it lacks one).
Eigen::VectorXd library_rows(const std::vector<Feature>& f, const LibraryRun& run, double first_load_kPa);

// Every library run's values of the rows `f` (seeds in `leave_out` skipped); the baseline's runs,
// which ran uncapped, censored at the cap as the candidates' runs are (censor_at).
std::vector<emulator::Sample> samples_for(const Library& lib, const std::vector<Feature>& f, double first_load_kPa,
                                          const std::set<int>& leave_out = {});

// The observed rows with their own variance (measurement and floor: noise_sigma without seeds), the
// fitted / held-out split and the failure interval.
inference::Observed observed_rows(const Library& lib, const std::vector<Feature>& f, const Observations& obs);

}  // namespace demlab::gap::library
