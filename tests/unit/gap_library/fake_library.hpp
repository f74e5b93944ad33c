// A response library made up in memory, for the library's tests: the quick scenario's ladder and
// catalogue, and runs whose settlement curves, holds and failures follow a known law of the
// candidates' magnitudes plus a packing's own departure, so each test knows the right answer.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include "library/store.hpp"
#include "scenario/scenario.hpp"

namespace demlab::gap::library::test {

// How a run responds: the settlement at load p is (a p + b p^2)(1 + soft) + packing noise, the holds
// are h0 (1 + slow), the failure load F0 (1 + strong), each step's hold at rest.
struct Law {
  double soft = 0, slow = 0, strong = 0;
};

// One packing's departure from the mean (its own stiffness and failure), drawn from `seed`.
struct Packing {
  double stiff = 0, fail = 0;
  std::vector<double> jitter;   // per load step [mm]
};

inline Packing packing(int seed, std::size_t steps) {
  std::mt19937_64 rng(1000 + static_cast<unsigned>(seed));
  std::normal_distribution<double> n(0, 1);
  Packing p;
  p.stiff = 0.05 * n(rng);
  p.fail = 3.0 * n(rng);
  for (std::size_t k = 0; k < steps; ++k) p.jitter.push_back(0.01 * n(rng));
  return p;
}

inline RunResult run_of(const std::vector<double>& ladder, const Law& law, const Packing& pk, double cap_kPa) {
  RunResult r;
  r.dir = "fake";
  const double f0 = 60.0 * (1 + law.strong) + pk.fail;
  double settle = 0;
  for (std::size_t k = 0; k < ladder.size(); ++k) {
    const double p = ladder[k];
    if (p > cap_kPa + 1e-9) break;
    const double s = (0.03 * (p - ladder[0]) + 2e-4 * std::pow(p - ladder[0], 2)) * (1 + law.soft) * (1 + pk.stiff) + (k ? pk.jitter[k] : 0.0);
    settle = std::max(settle, s);
    r.curve.load_kPa.push_back(p);
    r.curve.settlement_mm.push_back(settle);
    r.curve.hold_s.push_back(0.03 * (1 + law.slow) * (1 + 0.3 * pk.stiff));
    r.curve.at_rest.push_back(1);
    if (p >= f0) {
      r.curve.at_rest.back() = 0;
      r.failure = {true, true, ladder[k - 1], p};
      break;
    }
  }
  r.curve.hold_resolution_s = 0.003;
  if (!r.failure.detected) r.failure = {true, false, 0, 0};
  r.last_load_kPa = r.curve.load_kPa.back();
  return r;
}

// The library of the quick scenario with three made-up candidates' laws per magnitude: friction
// (softens), fluid_drag (slows the holds), rolling_resistance (strengthens), on `seeds` seeds.
struct FakeLibrary {
  Library lib;
  std::vector<double> ladder;
  // the law of candidate `name` at magnitude x
  static Law law(const std::string& name, double x, const Candidate& c) {
    Law l;
    const double t = (x - c.baseline) / (c.hi - c.lo);
    if (name == "friction") l.soft = -1.5 * t;   // lower friction: softer
    if (name == "fluid_drag") l.slow = 4.0 * t;
    if (name == "rolling_resistance") l.strong = 1.2 * t, l.soft = -0.3 * t;
    return l;
  }
};

inline FakeLibrary fake_library(int seeds) {
  FakeLibrary f;
  const std::string path = std::string(DEMLAB_SOURCE_DIR) + "/scenarios/quick.toml";
  f.lib.base = scn::load_scenario(path);
  f.lib.dir = "fake-library";
  f.lib.manifest.cap_kPa = 150;
  f.lib.manifest.fingerprint = "test";
  f.ladder = scn::load_ladder(f.lib.base);
  f.lib.manifest.field_loads_kPa = field_loads({60.0}, f.ladder);
  for (const Candidate& c : catalogue(f.lib.base))
    if (c.name == "friction" || c.name == "fluid_drag" || c.name == "rolling_resistance") f.lib.catalogue.push_back(c);
  for (const Point& p : plan(f.lib.catalogue, seeds)) {
    const Packing pk = packing(p.seed, f.ladder.size());
    Law l;
    if (!p.is_baseline())
      for (const Candidate& c : f.lib.catalogue)
        if (c.name == p.candidate) l = FakeLibrary::law(c.name, p.magnitude, c);
    LibraryRun r;
    r.id = "run-" + p.candidate + "-" + std::to_string(p.magnitude) + "-" + std::to_string(p.seed);
    r.point = p;
    r.result = run_of(f.ladder, l, pk, p.is_baseline() ? 1e9 : f.lib.manifest.cap_kPa);
    // field rows: the strain under the foundation grows with the load and softness, the chains' mean
    // length with strength
    r.has_fields = true;
    for (double load : f.lib.manifest.field_loads_kPa) {
      r.fields.push_back({load, "shear_strain", "under_foundation", 0.5 * load / 60.0 * (1 + l.soft) * (1 + pk.stiff)});
      r.fields.push_back({load, "chain_statistic", "mean_length", 4.0 + 2.0 * l.strong + 0.1 * pk.fail});
    }
    f.lib.runs.push_back(std::move(r));
  }
  return f;
}

// An observation of candidate `name` at magnitude x (none: the baseline) on packing `seed`
inline Observations observe(const FakeLibrary& f, const std::string& name, double x, int seed) {
  Law l;
  for (const Candidate& c : f.lib.catalogue)
    if (c.name == name) l = FakeLibrary::law(name, x, c);
  const RunResult r = run_of(f.ladder, l, packing(seed, f.ladder.size()), 1e9);
  Observations o;
  o.path = "fake-observation";
  o.source = "observations";
  o.curve = r.curve;
  o.curve.at_rest.clear();
  // an observation ends at its failing step, which it reports as the failure interval
  if (r.failure.detected) {
    o.curve.load_kPa.pop_back(), o.curve.settlement_mm.pop_back(), o.curve.hold_s.pop_back();
  }
  o.failure = r.failure;
  return o;
}

}  // namespace demlab::gap::library::test
