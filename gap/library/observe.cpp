#include "library/observe.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "util/errors.hpp"

namespace demlab::gap::library {

namespace {

std::string kpa(double p) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f kPa", p);
  return b;
}

}  // namespace

void check_protocol(const Library& lib, const Observations& obs) {
  const std::vector<double> ladder = scn::load_ladder(lib.base);
  const auto& loads = obs.curve.load_kPa;
  if (loads.empty()) throw InputError(obs.path + "/load_settlement.csv: no load steps");
  const auto on_ladder = [&](double p) { return std::any_of(ladder.begin(), ladder.end(), [&](double q) { return std::fabs(p - q) <= 1e-3; }); };
  if (std::fabs(loads.front() - ladder.front()) > 1e-3)
    throw InputError(obs.path + "/load_settlement.csv: the first load is " + kpa(loads.front()) + ", the library " + lib.dir.string() + " starts at " +
                     kpa(ladder.front()) + " (another protocol: build a library of the observation's scenario)");
  for (std::size_t k = 0; k < loads.size(); ++k)
    if (!on_ladder(loads[k]))
      throw InputError(obs.path + "/load_settlement.csv: the load " + kpa(loads[k]) + " (step " + std::to_string(k) + ") is not a step of the library's ladder (" +
                       lib.dir.string() + "/scenario.toml [loading]); the library cannot predict it");
  const double cap = lib.manifest.cap_kPa;
  const double top = obs.failure.detected ? obs.failure.max_kPa : loads.back();
  if (cap > 0 && top > cap + 1e-6)
    throw InputError(obs.path + ": the observation reaches " + kpa(top) + ", the library's candidate runs stop at " + kpa(cap) +
                     " (its load cap); rebuild the library with a scenario whose loads reach that far");
}

std::vector<emulator::Sample> samples_for(const Library& lib, const std::vector<Feature>& f, double first_load_kPa, const std::set<int>& leave_out) {
  std::vector<emulator::Sample> out;
  for (const LibraryRun& r : lib.runs) {
    if (leave_out.count(r.point.seed)) continue;
    emulator::Sample s;
    s.candidate = r.point.candidate;
    s.magnitude = r.point.magnitude;
    s.seed = r.point.seed;
    s.rows = predict(f, r.result, first_load_kPa);
    if (r.point.is_baseline()) censor_at(s.rows, f, r.result, lib.manifest.cap_kPa);
    out.push_back(std::move(s));
  }
  return out;
}

inference::Observed observed_rows(const Library& lib, const std::vector<Feature>& f, const Observations& obs) {
  inference::Observed o;
  const Eigen::Index n = static_cast<Eigen::Index>(f.size());
  o.y.resize(n);
  const double chunk_s = static_cast<double>(lib.base.hold.chunk_steps) * lib.base.time.step;
  const Eigen::VectorXd rest = noise_sigma(f, {}, lib.base.loading.coarse_step_kPa, chunk_s);
  o.rest_var = rest.cwiseAbs2();
  for (Eigen::Index k = 0; k < n; ++k) {
    const Feature& x = f[static_cast<std::size_t>(k)];
    o.y[k] = x.observed;
    o.fitted.push_back(!x.held_out);
    o.observable.push_back(x.observable);
    if (x.observable == "failure_load") o.failure_row = static_cast<int>(k);
  }
  o.failure = obs.failure;
  o.max_load_kPa = obs.curve.load_kPa.empty() ? 0 : obs.curve.load_kPa.back();
  return o;
}

}  // namespace demlab::gap::library
