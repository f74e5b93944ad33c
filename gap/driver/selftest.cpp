#include "driver/selftest.hpp"

namespace demlab::gap::driver {

namespace {

void write_pseudo_observation(const fs::path& dir, const gap::RunResult& run, double noise_mm, std::mt19937_64& rng) {
  fs::create_directories(dir);
  std::normal_distribution<double> nd(0.0, noise_mm);
  std::ostringstream csv;
  const auto& c = run.curve;
  const bool hold = c.hold_s.size() == c.load_kPa.size(), rest = c.at_rest.size() == c.load_kPa.size();
  const bool early = c.first_chunk_mm.size() == c.load_kPa.size() && c.first_chunk_s > 0;
  csv << "load_kPa,settlement_mm,sigma_mm" << (hold ? ",hold_s" : "") << (rest ? ",converged" : "")
      << (early ? ",first_chunk_mm,first_chunk_s" : "") << "\n";
  // each reading of the footing gets its own error: the settlement at every step (the zero is exact),
  // and the reading after a step's first hold chunk, whose drop is taken from the step's start (the
  // previous step's reading, with its error)
  std::vector<double> e(c.load_kPa.size(), 0.0);
  for (std::size_t k = 1; k < e.size(); ++k) e[k] = nd(rng);
  for (std::size_t k = 0; k < c.load_kPa.size(); ++k) {
    char b[128];
    std::snprintf(b, sizeof b, "%.4f,%.5f,%.4f", c.load_kPa[k], c.settlement_mm[k] - c.settlement_mm[0] + e[k], noise_mm);
    csv << b;
    // the hold times as the run's clock gives them (a clock has no measurement noise worth adding)
    if (hold) {
      std::snprintf(b, sizeof b, ",%.6g", c.hold_s[k]);
      csv << b;
    }
    if (rest) csv << (c.at_rest[k] ? ",1" : ",0");   // the collapse the run stopped on is marked 0
    if (early) {
      std::snprintf(b, sizeof b, ",%.5f,%.6g", c.first_chunk_mm[k] + (k ? nd(rng) - e[k - 1] : 0.0), c.first_chunk_s);
      csv << b;
    }
    csv << "\n";
  }
  write_atomic(dir / "load_settlement.csv", csv.str());
  JsonWriter j;
  j.begin_object();
  if (run.failure.detected) {
    j.field("failure_kPa_min", run.failure.min_kPa);
    j.field("failure_kPa_max", run.failure.max_kPa);
  } else {
    j.field("failure", std::string("none"));
    j.field("max_load_kPa", run.last_load_kPa);
  }
  j.end_object();
  write_atomic(dir / "failure.json", j.str() + "\n");
}

// The hidden run's hold courses as a displacement transducer logging each hold would give them:
// hold_course.csv, a row per reading (load_kPa, time_s, drop_mm) at the run's chunk ends. Each reading
// has its own Gaussian error (error_mm), and each drop is taken from the step's starting reading,
// which has one too. The zero's hold (the placement) is left out, as it is never compared.
void write_pseudo_course(const fs::path& dir, const gap::RunResult& run, double error_mm, std::mt19937_64& rng) {
  const auto& c = run.curve;
  if (c.course.size() != c.load_kPa.size())
    throw InputError("demlab gap selftest: --hold-course: the hidden run " + run.dir + " has no hold courses (its results.h5 lacks /hold_course)");
  std::normal_distribution<double> nd(0.0, error_mm > 0 ? error_mm : 1.0);
  const auto err = [&] { return error_mm > 0 ? nd(rng) : 0.0; };
  std::ostringstream csv;
  csv << "load_kPa,time_s,drop_mm\n";
  for (std::size_t k = 1; k < c.load_kPa.size(); ++k) {
    const double start = err();
    const gap::HoldCourse& h = c.course[k];
    for (std::size_t i = 0; i < h.time_s.size(); ++i) {
      char b[128];
      std::snprintf(b, sizeof b, "%.4f,%.6g,%.5f\n", c.load_kPa[k], h.time_s[i], h.drop_mm[i] + err() - start);
      csv << b;
    }
  }
  write_atomic(dir / "hold_course.csv", csv.str());
}

}  // namespace

int run_selftest(Settings st, const SelftestOptions& o, const ExecConfig& ec) {
  const int trials = o.trials;
  const long seed = o.seed;
  const double noise = o.noise_mm;
  const fs::path& out = o.out;
  const fs::path& cache_dir = o.cache_dir;
  const bool judge_truth = o.judge_truth;
  const std::vector<double>& field_fractions = o.field_fractions;
  const std::string& fields_spec = o.fields_spec;
  const double field_noise = o.field_noise;
  const bool with_course = o.with_course;
  const double course_error = o.course_error;
  const std::vector<int>& only = o.only;
  fs::create_directories(out);
  RunCache cache(cache_dir, ec);
  const auto t0 = std::chrono::steady_clock::now();

  // the trials: hidden cause and magnitude, drawn from the seed
  auto cands = gap::catalogue(st.base);
  if (!st.effects.empty())
    cands.erase(std::remove_if(cands.begin(), cands.end(), [&](const gap::Candidate& c) {
      return std::find(st.effects.begin(), st.effects.end(), c.name) == st.effects.end(); }), cands.end());
  struct Trial {
    std::string hidden, kind;
    double magnitude = 0, baseline = 0;
    std::string obs_id, twin_id;   // the pseudo-experiment, and its twin without the hidden cause
    fs::path dir;
  };
  std::vector<Trial> tr(static_cast<std::size_t>(trials));
  std::vector<std::string> obs_ids;
  for (int t = 0; t < trials; ++t) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed) * 1000003ULL + static_cast<std::uint64_t>(t));
    std::uniform_int_distribution<int> pick(0, static_cast<int>(cands.size()));   // the last = none
    const int k = pick(rng);
    Trial& x = tr[static_cast<std::size_t>(t)];
    x.dir = out / ("trial-" + std::to_string(t));
    std::vector<std::pair<std::string, std::string>> ov;
    if (k == static_cast<int>(cands.size())) {
      x.hidden = "none";
      x.kind = "none";
    } else {
      const auto& c = cands[static_cast<std::size_t>(k)];
      std::uniform_real_distribution<double> mag(c.trial_lo, c.trial_hi);
      x.hidden = c.name;
      x.kind = c.kind;
      x.magnitude = mag(rng);
      x.baseline = c.baseline;
      ov = c.overrides(x.magnitude);
    }
    ov.insert(ov.end(), st.common.begin(), st.common.end());
    // the pseudo-experiment's own packing: a seed the diagnosis never uses
    const std::pair<std::string, std::string> own_seed{
        "run.seed", std::to_string(st.base.seed + 7919ULL * static_cast<std::uint64_t>(seed) + 101ULL * static_cast<std::uint64_t>(t + 1))};
    ov.push_back(own_seed);
    if (std::find(only.begin(), only.end(), t) == only.end()) continue;
    x.obs_id = cache.add(scn::apply_overrides(st.base_text, st.scenario_path, ov, st.base_dir), st.scenario_path);
    obs_ids.push_back(x.obs_id);
    // the twin: the same packing without the hidden cause, to measure how large the hidden effect is
    // against the diagnosis's noise (a draw can be too weak to show on these observables)
    if (x.hidden != "none") {
      std::vector<std::pair<std::string, std::string>> tw(st.common.begin(), st.common.end());
      tw.push_back(own_seed);
      x.twin_id = cache.add(scn::apply_overrides(st.base_text, st.scenario_path, tw, st.base_dir), st.scenario_path);
      obs_ids.push_back(x.twin_id);
    }
  }
  std::printf("demlab gap selftest: %zu of %d trials on %s; pseudo-observations and their twins first\n", only.size(), trials, st.scenario_path.c_str());
  cache.run(obs_ids, "pseudo-observations and twins");

  struct Record {
    int trial;
    std::string hidden, kind, named, named_kind;
    bool ok;
    double magnitude, baseline, fitted, err, confidence, before, after, shrink, wall;
    fs::path json;
    double effect_chi2 = std::nan(""), effect_p = std::nan("");   // hidden run against its twin
    bool detectable = false;
    double excess_shrink = std::nan("");   // the shrink of the held-out gap above the noise (gap.json gap_after)
    // the named candidate's interval and fitted-row chi2 (when it names the hidden cause): whether the
    // interval holds the truth, and whether the truth fits the fitted rows better by more than one
    // magnitude's likelihood ratio at p = 0.05 (3.84), i.e. whether these rows could tell them apart
    double lo = std::nan(""), hi = std::nan(""), named_fit_chi2 = std::nan("");
    int runs = 0;
    double run_seconds = 0;   // the trial's runs (diagnosis, observation, twin), their recorded wall times
    // the hidden cause at its true magnitude on the diagnosis's seeds, judged as its candidates are: how
    // well the truth itself fits and carries over, the ceiling of what naming it could give
    std::optional<Diagnosis::Hypothesis> truth = std::nullopt;
    // the held-out gap the hidden cause makes in expectation, and what the answer leaves of it: the
    // truth's seed mean against the baseline's, and against the named picture, on the same packing
    // seeds (so their packings' own collapses mostly cancel), in held-out rms z
    double signature_before = std::nan(""), signature_after = std::nan("");
  };
  std::vector<Record> done;
  std::set<std::string> all_runs;   // every run of the selftest so far
  double all_run_seconds = 0;
  const auto median = median_of;
  const auto in_interval = [](const Record& r) { return r.ok && r.magnitude >= r.lo && r.magnitude <= r.hi; };
  const auto resolved = [](const Record& r) { return r.ok && r.truth && r.truth->chi2_train < r.named_fit_chi2 - 3.84; };
  // selftest.json, rewritten after every trial ("complete": false until the last)
  auto write_selftest = [&](bool complete) {
    JsonWriter j;
    j.begin_object();
    j.field("schema", std::string("demlab.gap-selftest/1"));
    j.field("software_version", std::string(DEMLAB_VERSION));
    j.field("commit", std::string(demlab::git_commit()));
    j.field("scenario", fs::absolute(st.scenario_path).string());
    j.field("seed", static_cast<long long>(seed));
    j.field("noise_mm", noise);
    j.key("field_fractions").begin_array();
    for (double f : field_fractions) j.value(f);
    j.end_array();
    j.field("field_noise_percent", field_fractions.empty() ? 0.0 : field_noise);
    j.field("hold_course", with_course);
    j.field("hold_course_error_mm", with_course ? course_error : 0.0);
    j.field("seeds", st.seeds);
    j.field("complete", complete);
    j.field("trials_drawn", trials);
    j.key("only").begin_array();
    for (int t : only) j.value(t);
    j.end_array();
    j.key("trials").begin_array();
    std::map<std::string, std::map<std::string, int>> confusion;
    int correct = 0, detectable = 0, consistent = 0, covered = 0, resolvable = 0;
    std::vector<double> mag_err, shrink, excess_shrink, truth_shrink, signature_shrink;
    for (const Record& r : done) {
      j.begin_object();
      j.field("trial", r.trial);
      j.field("hidden", r.hidden);
      j.field("hidden_kind", r.kind);
      j.field("named", r.named);
      j.field("named_kind", r.named_kind);
      j.field("correct", r.ok);
      j.field("true_magnitude", r.magnitude);
      j.field("baseline_magnitude", r.baseline);
      j.field("fitted_magnitude", r.fitted);
      j.field("magnitude_error", r.err);
      j.field("confidence", r.confidence);
      j.field("gap_before", r.before);
      j.field("gap_after", r.after);
      j.field("shrink", r.shrink);
      j.field("excess_shrink", r.excess_shrink);
      j.field("effect_chi2", r.effect_chi2);
      j.field("effect_p_value", r.effect_p);
      j.field("detectable", r.detectable);
      j.field("gap_json", r.json.string());
      j.field("wall_time_s", r.wall);
      j.field("runs", r.runs);
      j.field("run_seconds", r.run_seconds);
      j.key("fitted_interval").begin_array().value(r.lo).value(r.hi).end_array();
      j.field("truth_in_interval", in_interval(r));
      if (r.truth) {
        j.key("truth").begin_object();
        j.field("fit_chi2", r.truth->chi2_train).field("heldout_chi2", r.truth->chi2_test).field("heldout_rms_z", r.truth->gap_after);
        j.field("fit_chi2_minus_named", r.truth->chi2_train - r.named_fit_chi2).field("resolved", resolved(r));
        j.field("shrink", shrink_of(r.before, r.truth->gap_after)).field("run_seconds", r.truth->run_seconds);
        j.field("signature_before", r.signature_before).field("signature_after", r.signature_after);
        j.field("signature_shrink", shrink_of(r.signature_before, r.signature_after));
        j.end_object();
      }
      j.end_object();
      confusion[r.hidden][r.named] += 1;
      correct += r.ok;
      detectable += r.detectable;
      consistent += r.ok || (r.hidden != "none" && !r.detectable && r.named == "none");
      if (r.truth) truth_shrink.push_back(shrink_of(r.before, r.truth->gap_after));
      if (r.truth && r.ok) signature_shrink.push_back(shrink_of(r.signature_before, r.signature_after));
      if (r.ok && r.hidden != "none") {
        covered += in_interval(r);
        resolvable += resolved(r);
        mag_err.push_back(r.err);
        shrink.push_back(r.shrink);
        excess_shrink.push_back(r.excess_shrink);
      }
    }
    j.end_array();
    j.key("confusion").begin_object();
    for (const auto& [h, row] : confusion) {
      j.key(h).begin_object();
      for (const auto& [nm, cnt] : row) j.field(nm, cnt);
      j.end_object();
    }
    j.end_object();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    j.key("summary").begin_object();
    j.field("trials", static_cast<int>(done.size()));
    j.field("correct", correct);
    j.field("detectable", detectable);
    j.field("correct_or_undetectable_named_none", consistent);
    j.field("median_magnitude_error", median(mag_err));
    j.field("within_25_percent", static_cast<int>(std::count_if(mag_err.begin(), mag_err.end(), [](double e) { return e <= 0.25; })));
    j.field("named_effects", static_cast<int>(mag_err.size()));
    j.field("truth_in_interval", covered);
    j.field("truth_resolved_from_named", resolvable);
    j.field("median_shrink", median(shrink));
    j.field("shrink_at_least_60_percent", static_cast<int>(std::count_if(shrink.begin(), shrink.end(), [](double e) { return e >= 0.6; })));
    j.field("median_excess_shrink", median(excess_shrink));
    j.field("excess_shrink_at_least_60_percent", static_cast<int>(std::count_if(excess_shrink.begin(), excess_shrink.end(), [](double e) { return e >= 0.6; })));
    j.field("excess_shrink_defined", static_cast<int>(std::count_if(excess_shrink.begin(), excess_shrink.end(), [](double e) { return std::isfinite(e); })));
    j.field("median_truth_shrink", median(truth_shrink));
    j.field("truth_shrink_at_least_60_percent", static_cast<int>(std::count_if(truth_shrink.begin(), truth_shrink.end(), [](double e) { return e >= 0.6; })));
    j.field("median_signature_shrink", median(signature_shrink));
    j.field("signature_shrink_at_least_60_percent",
            static_cast<int>(std::count_if(signature_shrink.begin(), signature_shrink.end(), [](double e) { return e >= 0.6; })));
    j.field("wall_time_s", wall);
    j.field("runs", static_cast<int>(all_runs.size()));
    j.field("run_seconds", all_run_seconds);
    j.end_object();
    j.end_object();
    write_atomic(out / "selftest.json", j.str() + "\n");
    if (complete)
      std::printf("demlab gap selftest: %d of %zu trials named the hidden cause (%d counting a hidden cause within noise of its twin named none); "
                  "median magnitude error %.2f, median held-out shrink %.2f; %.0f s; %s\n",
                  correct, done.size(), consistent, median(mag_err), median(shrink), wall, (out / "selftest.json").string().c_str());
  };
  for (int t : only) {
    Trial& x = tr[static_cast<std::size_t>(t)];
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed) * 7777ULL + static_cast<std::uint64_t>(t));
    write_pseudo_observation(x.dir / "observed", cache.result(x.obs_id), noise, rng);
    fs::remove(x.dir / "observed" / "fields.h5");
    fs::remove(x.dir / "observed" / "hold_course.csv");
    if (with_course) {
      // its own stream, so the other errors of a trial stay those drawn without it
      std::mt19937_64 course_rng(static_cast<std::uint64_t>(seed) * 7777ULL + static_cast<std::uint64_t>(t) + 0x636f75727365ULL);
      write_pseudo_course(x.dir / "observed", cache.result(x.obs_id), course_error, course_rng);
    }
    if (!field_fractions.empty()) {
      // each fraction of the hidden run's failure load (its last load when it held), at the last load
      // step at rest at or below it
      const gap::RunResult& h = cache.result(x.obs_id);
      const double ref = h.failure.detected ? h.failure.min_kPa : h.last_load_kPa;
      std::vector<double> loads;
      for (double f : field_fractions) {
        double at = 0;
        for (std::size_t k = 1; k < h.curve.load_kPa.size(); ++k)
          if (h.curve.load_kPa[k] <= f * ref + 1e-9 && (h.curve.at_rest.empty() || h.curve.at_rest[k])) at = h.curve.load_kPa[k];
        if (at > 0 && std::find(loads.begin(), loads.end(), at) == loads.end()) loads.push_back(at);
      }
      if (!loads.empty())
      {
        gap::FieldsSpec spec;   // 5 mm strain cells, photoelastic images of 0.25 mm pixels at the auto fringe value
        spec.sigma_percent = field_noise;
        spec.photoelastic = true;
        gap::write_fields(h.dir, loads, spec, (x.dir / "observed" / "fields.h5").string(), &rng);
      }
      else
        std::printf("demlab gap selftest: trial %d: no load step at rest at or below %s of the hidden run's %.4g kPa: no field observations\n", t,
                    fields_spec.c_str(), ref);
    }
    const gap::Observations obs = gap::read_observations((x.dir / "observed").string());
    std::printf("demlab gap selftest: trial %d: diagnosing (hidden cause withheld)\n", t);
    std::fflush(stdout);
    Settings stt = st;
    if (judge_truth && x.hidden != "none") stt.hypotheses = {{x.hidden, x.magnitude}};
    const Diagnosis d = diagnose(stt, obs, cache);
    write_gap_json(x.dir, stt, obs, d);
    write_predictions_csv(x.dir, d);
    Record r{t, x.hidden, x.kind, d.effect, d.kind, d.effect == x.hidden, x.magnitude, x.baseline, std::nan(""), std::nan(""),
             d.confidence, d.gap_before, std::nan(""), std::nan(""), d.wall_s, x.dir / "gap.json"};
    if (d.best >= 0) {
      const auto& b = d.cands[d.best];
      r.after = b.gap_after;
      r.shrink = shrink_of(d.gap_before, b.gap_after);
      r.excess_shrink = gap::excess_shrink(d.x2_test, b.chi2_test, std::count(d.test.begin(), d.test.end(), true));
      if (r.ok && x.hidden != "none") {
        r.fitted = b.fitted;
        r.err = std::fabs(r.fitted - x.magnitude) / std::max(std::fabs(x.magnitude - x.baseline), 1e-12);
        r.lo = b.profile.lo, r.hi = b.profile.hi, r.named_fit_chi2 = b.chi2_train;
      }
    }
    if (!d.hypotheses.empty()) {
      r.truth = d.hypotheses.front();
      // the answer's picture: the named candidate's, or the baseline's when the answer is none or unexplained
      const bool answered = d.best >= 0 && d.effect == d.cands[d.best].cand.name;
      const VectorXd& named = answered ? d.cands[d.best].prediction : d.base_mean;
      r.signature_before = gap::rms_z(r.truth->mean - d.base_mean, d.noise, d.test);
      r.signature_after = gap::rms_z(r.truth->mean - named, d.noise, d.test);
    }
    if (!x.twin_id.empty()) {
      // the hidden effect's size: its run against the twin, in the diagnosis's noise, over every row
      const double p0 = obs.curve.load_kPa.front();
      const VectorXd e = gap::predict(d.features, cache.result(x.obs_id), p0) - gap::predict(d.features, cache.result(x.twin_id), p0);
      const std::vector<bool> all(d.features.size(), true);
      r.effect_chi2 = gap::chi2(e, d.noise, all);
      // chi2 over every row, or one row far out: a single row at z 5 among 35 gives chi2 over all of
      // them only p = 0.04
      r.effect_p = gap::noise_p_value(e, d.noise);
      r.detectable = r.effect_p < 0.01;
    }
    std::set<std::string> ids = d.run_ids;
    ids.insert(x.obs_id);
    if (!x.twin_id.empty()) ids.insert(x.twin_id);
    r.runs = static_cast<int>(ids.size());
    for (const auto& id : ids) {
      const double w = cache.result(id).wall_time_s;
      r.run_seconds += w;
      if (all_runs.insert(id).second) all_run_seconds += w;
    }
    done.push_back(r);
    write_selftest(done.size() == only.size());
    std::printf("demlab gap selftest: trial %d: hidden %s (%.4g%s), named %s%s\n", t, x.hidden.c_str(), x.magnitude,
                x.twin_id.empty() ? "" : (r.detectable ? ", detectable" : ", within noise of its twin"), d.effect.c_str(), r.ok ? "  [ok]" : "  [wrong]");
    if (r.truth)
      std::printf("demlab gap selftest: trial %d: the truth on the diagnosis's seeds: fitted-row chi2 %.1f, held-out chi2 %.1f, held-out rms z %.2f -> %.2f (shrink %.0f%%)\n",
                  t, r.truth->chi2_train, r.truth->chi2_test, d.gap_before, r.truth->gap_after, 100 * shrink_of(d.gap_before, r.truth->gap_after));
    if (r.truth)
      std::printf("demlab gap selftest: trial %d: the hidden cause's expected held-out gap (the truth's seed mean against the baseline's): rms z %.2f -> %.2f with the answer (signature shrink %.0f%%)\n",
                  t, r.signature_before, r.signature_after, 100 * shrink_of(r.signature_before, r.signature_after));
    if (r.truth && r.ok)
      std::printf("demlab gap selftest: trial %d: fitted %.4g (%.4g to %.4g) against the true %.4g, %s the interval; fitted-row chi2 %.1f named, %.1f the truth: %s\n",
                  t, r.fitted, r.lo, r.hi, r.magnitude, in_interval(r) ? "inside" : "outside", r.named_fit_chi2, r.truth->chi2_train,
                  resolved(r) ? "these rows tell them apart" : "these rows do not tell them apart (3.84)");
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace demlab::gap::driver
