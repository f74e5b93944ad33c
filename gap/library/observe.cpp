#include "library/observe.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/fields.hpp"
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
  if (!obs.images.empty())
    throw InputError(obs.path + "/fields.h5: photoelastic images (/photoelastic) cannot be diagnosed against a library: it keeps no images, since their G² "
                     "depends on the observation's fringe value; diagnose them with demlab gap --scenario, or remove the group");
  const auto check_field_load = [&](double p, const std::string& what) {
    const auto& fl = lib.manifest.field_loads_kPa;
    if (std::any_of(fl.begin(), fl.end(), [&](double q) { return std::fabs(p - q) <= 1e-3; })) return;
    std::string have;
    for (double q : fl) have += (have.empty() ? "" : ", ") + kpa(q);
    throw InputError(obs.path + "/fields.h5: " + what + " at " + kpa(p) + ", the library " + lib.dir.string() + " has field rows at " +
                     (have.empty() ? std::string("no load (it was built without them)") : have) + " only; give the fields at those loads");
  };
  for (const auto& f : obs.fields) check_field_load(f->load_kPa, "the strain field " + f->name);
  if (obs.chains)
    for (double p : obs.chains->load_kPa) check_field_load(p, "the chain statistics");
  const double cap = lib.manifest.cap_kPa;
  const double top = obs.failure.detected ? obs.failure.max_kPa : loads.back();
  if (cap > 0 && top > cap + 1e-6)
    throw InputError(obs.path + ": the observation reaches " + kpa(top) + ", the library's candidate runs stop at " + kpa(cap) +
                     " (its load cap); rebuild the library with a scenario whose loads reach that far");
}

Eigen::VectorXd library_rows(const std::vector<Feature>& f, const LibraryRun& run, double first_load_kPa) {
  const auto is_field = [](const Feature& x) { return x.observable == "shear_strain" || x.observable == "chain_statistic"; };
  std::vector<Feature> curve_rows;
  for (const Feature& x : f)
    if (!is_field(x)) curve_rows.push_back(x);
  const Eigen::VectorXd yc = predict(curve_rows, run.result, first_load_kPa);
  Eigen::VectorXd y(static_cast<Eigen::Index>(f.size()));
  Eigen::Index c = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    const Eigen::Index i = static_cast<Eigen::Index>(k);
    if (!is_field(f[k])) {
      y[i] = yc[c++];
      continue;
    }
    const std::string& name = f[k].observable == "shear_strain" ? f[k].region : f[k].statistic;
    y[i] = field_value(run.fields, f[k].load_kPa, f[k].observable, name);
    if (!std::isfinite(y[i]))
      throw InputError("the library run " + run.id + (run.has_fields ? " has no " + f[k].observable + " " + name + " at " + kpa(f[k].load_kPa) + " in its fields.csv"
                                                                    : " has no fields.csv (it was exported without field rows; build the library again with its cache)"));
  }
  return y;
}

std::vector<emulator::Sample> samples_for(const Library& lib, const std::vector<Feature>& f, double first_load_kPa, const std::set<int>& leave_out) {
  std::vector<emulator::Sample> out;
  for (const LibraryRun& r : lib.runs) {
    if (leave_out.count(r.point.seed)) continue;
    emulator::Sample s;
    s.candidate = r.point.candidate;
    s.magnitude = r.point.magnitude;
    s.seed = r.point.seed;
    s.rows = library_rows(f, r, first_load_kPa);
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
