// The runs of a response library (docs/gap-library.md): the baseline scenario on K packing seeds, and
// every catalogue candidate at a few magnitudes in each direction its range allows, on the same seeds
// (common random numbers: each response is a paired difference from its own packing). Pure: no files,
// no runs, so the plan is unit-tested.
#pragma once

#include <string>
#include <vector>

#include "core/gap.hpp"

namespace demlab::gap::library {

// One library run: `candidate` ("baseline" for the base scenario) at `magnitude` on packing seed
// `seed` (0 = the scenario's own seed). `direction` is +1 for a magnitude above the candidate's
// baseline value, -1 below it, 0 for the baseline.
struct Point {
  std::string candidate = "baseline";
  int direction = 0;
  double magnitude = 0;
  int seed = 0;
  bool is_baseline() const { return direction == 0; }
};

// The directions a candidate's range leaves room for from its baseline value: +1 when hi is above it,
// -1 when lo is below it (an absent effect, at 0 = lo, has only +1).
std::vector<int> directions(const Candidate& c);

// The magnitudes a library runs a candidate at in one direction: its baseline value moved by 1/9, 1/3
// and all of the span to the range's end. Geometric spacing, so the small magnitudes near a detection
// limit are as well covered as the range's end, where the response is usually far from linear.
std::vector<double> magnitudes(const Candidate& c, int direction);
inline constexpr double kSpanFractions[] = {1.0 / 9.0, 1.0 / 3.0, 1.0};

// Every run of a library on `seeds` packing seeds, seed-major: the baseline on every seed first (its
// spread sets the noise and its failure loads the candidates' load cap), then every candidate point on
// seed 0, then on seed 1, ... So a build stopped part-way is a complete library on fewer seeds.
// The baseline runs on `baseline_seeds` seeds (at least `seeds`): it is the cheapest run, and the
// packing noise every row is judged against is estimated from it alone.
std::vector<Point> plan(const std::vector<Candidate>& catalogue, int seeds, int baseline_seeds = 0);

// The candidates' load cap: the runs stop there, since a candidate that strengthens the bed would
// otherwise be loaded far past any observation. 2.5 x the highest baseline failure load (its last load
// when it did not fail), rounded up to a load of the scenario's ladder. An observation that speaks of
// loads above it is outside the library.
double load_cap(const std::vector<double>& baseline_failure_kPa, const std::vector<double>& ladder_kPa);

}  // namespace demlab::gap::library
