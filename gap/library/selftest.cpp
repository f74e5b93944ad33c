#include "library/selftest.hpp"

#include <cmath>
#include <cstdio>
#include <random>

#include "driver/diagnosis.hpp"
#include "library/diagnose.hpp"
#include "library/observe.hpp"
#include "library/runs.hpp"
#include "library/validate.hpp"
#include "util/files.hpp"
#include "util/json.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;

std::vector<Trial> draw_trials(const std::vector<std::string>& names, const std::vector<std::pair<double, double>>& ranges, long seed, int trials) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed) * 7919u + 17u);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(names.size()));   // names.size(): none
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Trial> t;
  for (int k = 0; k < trials; ++k) {
    Trial x;
    x.index = k;
    x.seed_index = static_cast<int>(1000 + 100 * seed + k);
    const int c = pick(rng);
    const double f = u(rng);
    if (c < static_cast<int>(names.size())) {
      x.truth = names[static_cast<std::size_t>(c)];
      x.magnitude = ranges[static_cast<std::size_t>(c)].first + f * (ranges[static_cast<std::size_t>(c)].second - ranges[static_cast<std::size_t>(c)].first);
    }
    t.push_back(x);
  }
  return t;
}

int run_library_selftest(const SelftestOptions& o) {
  if (o.trials < 1 || o.trials > 500) throw InputError("demlab gap selftest: --trials " + std::to_string(o.trials) + "; allowed 1-500");
  if (o.seed < 0 || o.seed > 1000) throw InputError("demlab gap selftest: --seed " + std::to_string(o.seed) + "; allowed 0-1000");
  const Library lib = read_library(o.library);
  std::vector<std::string> names;
  std::vector<std::pair<double, double>> ranges;
  // the candidates the library has runs of (a library built with --candidates has some only)
  for (const auto& c : lib.catalogue)
    if (std::any_of(lib.runs.begin(), lib.runs.end(), [&](const LibraryRun& r) { return r.point.candidate == c.name; }))
      names.push_back(c.name), ranges.push_back({c.trial_lo, c.trial_hi});
  const std::vector<Trial> trials = draw_trials(names, ranges, o.seed, o.trials);

  const driver::Settings st = run_settings(lib);
  driver::RunCache cache(o.cache.empty() ? o.out / "cache" : o.cache, o.exec);
  std::vector<std::string> ids;
  for (const Trial& t : trials) ids.push_back(cache.add(run_text(lib, st, t.truth, t.magnitude, t.seed_index), st.scenario_path));
  cache.run(ids, "selftest: " + std::to_string(trials.size()) + " hidden causes");

  // blind: each diagnosis sees the run's rows only; the truth is joined below
  JsonWriter j;
  j.pretty(true);
  j.begin_object();
  j.field("schema", std::string("demlab.gap-selftest/2"));
  j.field("library", fs::absolute(o.library).string());
  j.field("seed", o.seed);
  j.field("development_seed", o.seed == 1);
  j.key("trials").begin_array();
  int right = 0, mag_n = 0, mag_ok = 0;
  double worst = 0;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    const Trial& t = trials[k];
    const Observations obs = as_observation(cache.result(ids[k]), ids[k]);
    const Diagnosis d = diagnose(lib, obs, Holdout{});
    worst = std::max(worst, d.seconds);
    // scoring
    bool detectable = true;
    double baseline = 0, estimate = std::nan("");
    for (std::size_t c = 0; c < d.candidates.size(); ++c)
      if (d.candidates[c].name == t.truth) {
        baseline = d.candidates[c].baseline;
        detectable = inference::detectable(emulator_for(lib, d.features, obs.curve.load_kPa.front()), c, t.magnitude, d.observed, lib.base.loading.coarse_step_kPa);
      }
    const std::string want = t.truth == "none" || !detectable ? "none" : t.truth;
    const bool ok = d.result.verdict == want || (t.truth != "none" && d.result.verdict == t.truth);
    right += ok;
    bool mag = false;
    if (t.truth != "none" && d.result.verdict == t.truth) {
      for (const auto& c : d.result.cands)
        if (c.name == t.truth) estimate = c.best;
      mag = std::fabs(estimate - t.magnitude) <= 0.25 * std::fabs(t.magnitude - baseline);
      ++mag_n;
      mag_ok += mag;
    }
    j.begin_object().field("trial", t.index).field("run", ids[k]).field("truth", t.truth).field("magnitude", t.magnitude).field("detectable", detectable);
    j.field("verdict", d.result.verdict).field("estimate", estimate).field("right", ok).field("magnitude_within_25_percent", mag).field("reason", d.result.reason);
    j.end_object();
    std::printf("trial %2d: %-20s %10.4g%s -> %-20s %s\n", t.index, t.truth.c_str(), t.magnitude, detectable ? "" : " (below detection)", d.result.verdict.c_str(),
                ok ? "right" : "WRONG");
  }
  j.end_array();
  j.key("summary").begin_object().field("trials", static_cast<int>(trials.size())).field("right", right).field("named_right", mag_n);
  j.field("magnitude_within_25_percent", mag_ok).field("slowest_diagnosis_s", worst).end_object();
  j.end_object();
  fs::create_directories(o.out);
  write_atomic(o.out / "selftest.json", j.str() + "\n");
  std::printf("selftest (seed %ld%s): %d of %zu right; %d of %d named magnitudes within 25 %%; slowest diagnosis %.2f s; wrote %s\n", o.seed,
              o.seed == 1 ? ", the development seed" : "", right, trials.size(), mag_ok, mag_n, worst, (o.out / "selftest.json").string().c_str());
  return 0;
}

}  // namespace demlab::gap::library
