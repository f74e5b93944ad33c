#include "driver/diagnosis.hpp"

namespace demlab::gap::driver {

std::string seeded(const Settings& s, const std::vector<std::pair<std::string, std::string>>& ov, int seed_index, bool capped) {
  auto o = ov;
  for (const auto& c : s.common)
    if (capped || c.first != "loading.max_kPa") o.push_back(c);
  o.push_back({"run.seed", std::to_string(s.base.seed + static_cast<std::uint64_t>(seed_index))});
  return scn::apply_overrides(s.base_text, s.scenario_path, o, s.base_dir);
}

VectorXd mean_of(const std::vector<VectorXd>& v) {
  VectorXd m = VectorXd::Zero(v.front().size());
  for (const auto& x : v) m += x;
  return m / static_cast<double>(v.size());
}

// The held-out gap's shrink (rms z) from `before` to `after`; 0 when there was no gap
double shrink_of(double before, double after) { return before > 0 ? 1.0 - after / before : 0.0; }

// The median of the finite values (an undefined figure, NaN, is left out); NaN when there are none.
double median_of(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

Diagnosis diagnose(const Settings& st, const gap::Observations& obs, RunCache& cache) {
  const auto t0 = std::chrono::steady_clock::now();
  Diagnosis d;
  // a run of candidate `who` (nullptr: the baseline) at `eta` on seed `k`, added to the cache and tagged
  const auto add_run = [&](const gap::Candidate* who, double eta, int k, bool capped = true) {
    const std::string id = cache.add(seeded(st, who ? who->overrides(eta) : std::vector<std::pair<std::string, std::string>>{}, k, capped), st.scenario_path);
    d.tags.emplace(id, Diagnosis::RunTag{who ? who->name : "baseline", who ? eta : 0.0, k, VectorXd()});
    return id;
  };
  d.features = gap::make_features(obs, st.holdout);
  const std::size_t n = d.features.size();
  d.observed.resize(static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    d.observed[static_cast<Eigen::Index>(k)] = d.features[k].observed;
    d.train.push_back(!d.features[k].held_out);
    d.test.push_back(d.features[k].held_out);
  }
  const long n_train = std::count(d.train.begin(), d.train.end(), true), n_test = static_cast<long>(n) - n_train;
  if (n_train < 1) throw InputError("demlab gap: --holdout " + st.holdout_spec + " leaves no row to fit");
  if (n_test < 1) throw InputError("demlab gap: --holdout " + st.holdout_spec + " holds nothing out; the held-out gap needs at least one row");
  const double p0 = obs.curve.load_kPa.front();
  // a run's values of the rows (uncensored), computed once and kept with its tag for predictions.csv
  const auto rows = [&](const std::string& id) -> const VectorXd& {
    Diagnosis::RunTag& t = d.tags.at(id);
    if (t.rows.size() == 0) t.rows = gap::predict(d.features, cache.result(id), p0);
    return t.rows;
  };

  // candidates
  for (const auto& c : gap::catalogue(st.base)) {
    if (!st.effects.empty() && std::find(st.effects.begin(), st.effects.end(), c.name) == st.effects.end()) continue;
    CandidateResult r;
    r.cand = c;
    d.cands.push_back(r);
  }
  if (d.cands.empty()) throw InputError("demlab gap: --effects selects no candidate this scenario allows");

  // phase 1: baseline on every seed, one screening run per candidate on seed 0
  std::vector<std::string> base_ids, ids;
  // the baseline runs to its own failure, uncapped: a cap would censor its failure loads and hide their
  // spread between seeds (on the reduced box they fail between 44 and 74 kPa; capped at 45 kPa, the
  // failure load's sigma fell from about 12 to 1.1 kPa and that one row steered every fit)
  for (int k = 0; k < st.seeds; ++k) base_ids.push_back(add_run(nullptr, 0.0, k, !st.cap_binds));
  ids = base_ids;
  std::vector<std::string> screen_ids;
  for (auto& c : d.cands) {
    screen_ids.push_back(add_run(&c.cand, c.cand.screen, 0));
    ids.push_back(screen_ids.back());
  }
  cache.run(ids, "baseline x" + std::to_string(st.seeds) + " + screening");
  std::vector<VectorXd> base_raw;   // the seeds' spread is taken from these, the comparisons from the censored ones
  for (const auto& id : base_ids) {
    base_raw.push_back(rows(id));
    d.base_seeds.push_back(base_raw.back());
    gap::censor_at(d.base_seeds.back(), d.features, cache.result(id), st.cap_kPa);
  }
  d.base_mean = mean_of(d.base_seeds);
  d.noise = gap::noise_model(d.features, base_raw, st.base.loading.coarse_step_kPa,
                             cache.result(base_ids.front()).curve.hold_resolution_s);
  const VectorXd r = d.observed - d.base_mean;
  std::vector<bool> all(n, true);
  d.x2_all = gap::chi2(r, d.noise, all);
  d.p_all = gap::chi2_sf(d.x2_all, static_cast<int>(n));
  d.p_noise = gap::noise_p_value(r, d.noise);
  d.x2_train = gap::chi2(r, d.noise, d.train);
  d.x2_test = gap::chi2(r, d.noise, d.test);
  d.gap_before = gap::rms_z(r, d.noise, d.test);

  const bool has_hold = std::any_of(d.features.begin(), d.features.end(), [](const gap::Feature& f) { return f.observable == "hold_time"; });
  std::vector<bool> train_static = d.train;
  for (std::size_t k = 0; k < n; ++k) train_static[k] = d.train[k] && d.features[k].observable != "hold_time";

  // sensitivities (common random numbers: seed 0 against seed 0)
  const VectorXd& b0 = d.base_seeds.front();
  std::vector<VectorXd> sens;
  for (std::size_t c = 0; c < d.cands.size(); ++c) {
    auto& x = d.cands[c];
    const VectorXd& y = rows(screen_ids[c]);
    x.evaluated = {{x.cand.baseline, b0}, {x.cand.screen, y}};
    x.runs = {base_ids.front(), screen_ids[c]};
    sens.push_back((y - b0) / (x.cand.screen - x.cand.baseline));
  }
  for (std::size_t c = 0; c < d.cands.size(); ++c) {
    std::vector<int> theta;
    for (std::size_t j = 0; j < d.cands.size(); ++j)
      if (j != c && (d.cands[j].cand.name == "friction" || d.cands[j].cand.name == "stiffness")) theta.push_back(static_cast<int>(j));
    Eigen::MatrixXd s_theta(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(theta.size()));
    for (std::size_t j = 0; j < theta.size(); ++j) s_theta.col(static_cast<Eigen::Index>(j)) = sens[static_cast<std::size_t>(theta[j])];
    auto& x = d.cands[c];
    x.score = gap::score_test(r, sens[c], s_theta, d.noise, d.train);
    x.score_static = has_hold ? gap::score_test(r, sens[c], s_theta, d.noise, train_static) : x.score;
    x.gain = gap::gain_within_range(x.score, x.cand.baseline, x.cand.lo, x.cand.hi);
    x.gain_static = gap::gain_within_range(x.score_static, x.cand.baseline, x.cand.lo, x.cand.hi);
    // the screening run against the baseline on its seed (common random numbers: r moved by its change)
    const VectorXd rs = r - (x.evaluated.back().second - b0);
    x.screen_drop = d.x2_train - gap::chi2(rs, d.noise, d.train);
    x.screen_drop_static = has_hold ? gap::chi2(r, d.noise, train_static) - gap::chi2(rs, d.noise, train_static) : x.screen_drop;
  }

  // phase 2: refit the leaders on seed 0 (1-D search on the fitted rows). The leaders are the highest
  // scores on all fitted rows; with hold times, the highest score without them is always among them:
  // a hold time responds to a candidate far from linearly (it grows steeply towards failure), so a
  // screening step's linear signature can overrate every candidate that lengthens the holds at all
  std::vector<double> gain, drop, gain_static, drop_static;
  for (const auto& x : d.cands) {
    gain.push_back(x.gain), drop.push_back(x.screen_drop);
    gain_static.push_back(x.gain_static), drop_static.push_back(x.screen_drop_static);
  }
  std::vector<int> order = gap::lead_order(gain, drop);
  for (std::size_t q = 0; q < order.size(); ++q) d.cands[static_cast<std::size_t>(order[q])].lead_rank = static_cast<int>(q);
  const int n_lead = std::min<int>(st.leaders, static_cast<int>(order.size()));
  if (has_hold && n_lead >= 2) {
    const int top_static = gap::lead_order(gain_static, drop_static).front();
    const auto at = std::find(order.begin(), order.end(), top_static);
    if (at - order.begin() >= n_lead) std::rotate(order.begin() + n_lead - 1, at, at + 1);
  }
  {
    std::string names;
    for (int q = 0; q < n_lead; ++q) {
      const auto& x = d.cands[order[q]];
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s%s (gain %.1f, screening run %.1f)", q ? ", " : "", x.cand.name.c_str(), x.gain, x.screen_drop);
      names += buf;
    }
    std::printf("demlab gap: screening done; refitting %s\n", names.c_str());
    std::fflush(stdout);
  }
  const VectorXd crn = d.base_mean - b0;   // seed 0 -> seed mean, from the baseline
  // The next seed-0 magnitude of a leader's search in round `it` (NaN: no run this round). Each leader's
  // search depends on its own runs only, so the leaders' searches run as independent chains.
  const auto search_step = [&](CandidateResult& x, int it) {
    const double span = x.cand.hi - x.cand.lo, tol = 0.02 * span;
    double want;
    if (it == 0) {
      want = std::clamp(x.cand.baseline + x.score.step, x.cand.lo, x.cand.hi);
    } else {
      x.profile = gap::fit_profile(x.evaluated, d.observed - crn, d.noise, d.train, x.cand.lo, x.cand.hi);
      double emin = x.evaluated.front().first, emax = emin;
      for (const auto& e : x.evaluated) emin = std::min(emin, e.first), emax = std::max(emax, e.first);
      want = x.profile.best;
      // at the edge of what was evaluated: step outwards (doubling the distance from the baseline)
      if (std::fabs(want - emax) < 1e-12 && emax < x.cand.hi) want = std::min(x.cand.hi, emax + std::max(emax - x.cand.baseline, tol));
      else if (std::fabs(want - emin) < 1e-12 && emin > x.cand.lo) want = std::max(x.cand.lo, emin - std::max(x.cand.baseline - emin, tol));
    }
    bool near = false;
    for (const auto& e : x.evaluated) near = near || std::fabs(e.first - want) < tol;
    if (near && it > 0) {
      // the profile's minimum sits on a run: the interpolation between runs cannot say more, so
      // narrow the bracket around the lowest run instead (wall friction once stopped at 0.200 with
      // fitted-row chi2 112, next to a true 0.183, because the profile's minimum was that run)
      std::vector<std::pair<double, double>> at;
      for (const auto& e : x.evaluated) at.push_back({e.first, gap::chi2(d.observed - crn - e.second, d.noise, d.train)});
      want = gap::refine_step(at, tol);
      near = !std::isfinite(want);
    }
    return near ? std::nan("") : want;
  };
  // a leader's search is over: its fitted magnitude and seed-0 prediction
  const auto finish_search = [&](CandidateResult& x) {
    x.refit = true;
    x.profile = gap::fit_profile(x.evaluated, d.observed - crn, d.noise, d.train, x.cand.lo, x.cand.hi);
    // the best evaluated magnitude nearest the profile's minimum (a run exists there)
    double best = x.evaluated.front().first, dist = 1e300;
    for (const auto& e : x.evaluated)
      if (std::fabs(e.first - x.profile.best) < dist) dist = std::fabs(e.first - x.profile.best), best = e.first;
    // reuse that run only if it lies inside the interval: the reported magnitude is always within its
    // own interval (within 4 % of the range it once was not: mu_r 0.084 against 0.074-0.079)
    x.fitted = best >= x.profile.lo && best <= x.profile.hi ? best : x.profile.best;
    x.prediction = gap::interpolate(x.evaluated, x.fitted) + crn;
    x.chi2_train = gap::chi2(d.observed - x.prediction, d.noise, d.train);
    x.chi2_test = gap::chi2(d.observed - x.prediction, d.noise, d.test);
  };

  // phase 3's choice: ranked by held-out chi2 among the candidates that fit their fitted rows (see `admissible`)
  const long dof_train = std::max<long>(1, n_train - 1);
  const auto admissible = [&](const std::vector<int>& set) {
    // a candidate that fits its fitted rows much worse than the best one explains nothing, however its
    // held-out rows come out: creep once won on the held-out rows (chi2 17.4 against drag's 25.7) with
    // fitted-row chi2 134.5 on 18 rows against drag's 19.1. The test is the likelihood ratio of one
    // magnitude at p = 0.001 (10.83), with chi2 scaled by the best fit's chi2/dof when that exceeds 1
    // (quasi-likelihood: seed scatter the pooled sigma underrates, as for wall friction's 112 on 17 rows
    // next to stiffness's 75, which are then not told apart by their fitted rows)
    std::vector<double> fit;
    for (int c : set) fit.push_back(d.cands[c].chi2_train);
    const std::vector<bool> good = gap::fits_about_as_well(fit, dof_train);
    std::set<int> ok;
    for (std::size_t k = 0; k < set.size(); ++k)
      if (good[k]) ok.insert(set[k]);
    return ok;
  };
  const auto by_verdict = [&](const std::vector<int>& set, const std::set<int>& ok) {
    std::vector<double> fit, out;
    std::vector<bool> good;
    for (int c : set) {
      fit.push_back(d.cands[c].chi2_train);
      out.push_back(d.cands[c].chi2_test);
      good.push_back(ok.count(c) > 0);
    }
    std::vector<int> sorted;
    for (std::size_t k : gap::verdict_order(fit, out, good)) sorted.push_back(set[k]);
    return sorted;
  };
  const int n_conf = std::min<int>(st.confirm, n_lead);
  // A leader is confirmed at its fitted magnitude. One whose seed-0 search came back to its baseline is
  // confirmed at its screen's one-step magnitude instead (or the screening magnitude when that step
  // leaves the range): seed 0's own response can run against the mean's (a packing can settle under a
  // candidate by more than the noise in a direction the other packings do not), so a search on seed 0
  // alone can return to the baseline while the cause is there. The seed mean at that magnitude, rather
  // than seed 0, then decides (the seed-mean step below).
  std::map<int, double> conf_at;
  std::map<int, std::vector<VectorXd>> conf;   // per candidate, by seed
  std::map<int, int> conf_left;                // per candidate, its confirmation runs not yet done
  // run -> (candidate, what it is: -1 its search's next run, 0 .. K-1 its confirmation on that seed,
  // kStepRun one of its step's runs in phases 4 and 5)
  constexpr int kStepRun = -2;
  std::map<std::string, std::vector<std::pair<int, int>>> waiting;
  std::map<int, int> round_of;                 // the round of a leader's search run in flight
  // the confirmation runs of candidate c
  const auto confirm = [&](int c) {
    const CandidateResult& x = d.cands[c];
    conf_at[c] = gap::confirmation_magnitude(x.fitted, x.cand.baseline, x.score.step, x.cand.lo, x.cand.hi, x.cand.screen);
    conf[c].assign(static_cast<std::size_t>(st.seeds), VectorXd());
    conf_left[c] = st.seeds;
    std::vector<std::string> ids;
    for (int k = 0; k < st.seeds; ++k) {
      ids.push_back(add_run(&x.cand, conf_at[c], k));
      waiting[ids.back()].push_back({c, k});
      d.cands[c].runs.push_back(ids.back());
    }
    return ids;
  };
  // With every leader confirmed (the default), a leader's confirmation follows its own search at once;
  // with fewer, the choice waits for every search.
  const bool chain_confirm = n_conf == n_lead;
  // the next run of leader c's chain from round `it` on: its search's, or, once that is over, its
  // confirmation's (or nothing)
  const auto advance = [&](int c, int it) {
    CandidateResult& x = d.cands[c];
    for (; it < st.max_search; ++it) {
      const double want = search_step(x, it);
      if (std::isfinite(want)) {
        const std::string id = add_run(&x.cand, want, 0);
        waiting[id].push_back({c, -1});
        round_of[c] = it;
        x.evaluated.push_back({want, VectorXd()});   // filled when the run is done
        x.runs.push_back(id);
        return std::vector<std::string>{id};
      }
      if (it > 0) break;   // nothing left to refine: the same state gives the same answer every round
    }
    finish_search(x);
    return chain_confirm ? confirm(c) : std::vector<std::string>{};
  };
  // a refit candidate's figures from its prediction
  const auto update_one = [&](CandidateResult& x) {
    const VectorXd rr = d.observed - x.prediction;
    x.chi2_train = gap::chi2(rr, d.noise, d.train);
    x.chi2_test = gap::chi2(rr, d.noise, d.test);
    x.gap_after = gap::rms_z(rr, d.noise, d.test);
    x.explained_test = d.x2_test > 0 ? 1.0 - x.chi2_test / d.x2_test : 0.0;
    x.delta_aic = x.chi2_train + 2.0 - d.x2_train;
  };
  const auto update_figures = [&] {
    for (auto& x : d.cands)
      if (x.refit) update_one(x);
  };

  // Phases 4 and 5 below go one confirmed candidate at a time: each step of a candidate depends on its
  // own runs and the baseline's only, so each candidate's steps follow its confirmation as a chain of
  // its own, and the executor's slots stay busy while another candidate's runs are still going (until
  // 2026-12-21 every round waited for every candidate's; the magnitudes run and chosen are the same).
  //
  // Phase 4: the seed-mean step. The search ran on seed 0, and one packing's response to a candidate is
  // not the mean's (every drag of the selftest came out 25-31 % short). For every confirmed candidate,
  // the seed-0 search moved by the seed mean's own difference from seed 0 at the baseline and at the
  // confirmation (gap::seed_mean_picture) gives the next magnitude (gap::seed_mean_step). It is run on
  // every seed where the picture promises a fitted-row chi2 at least 1 lower, and kept when its seed
  // mean fits the fitted rows better. The interval is then the picture's. Any promised gain is run, not
  // only one that would make the candidate admissible: the promise is local, and a step it undervalues
  // may lead on to the minimum.
  // The picture is judged with the packings' spread in their response to the candidate added to the
  // noise (gap::with_response_spread, from the confirmation's seeds against the baseline's): away from
  // the magnitudes run on every seed it is seed 0's response, which departs from the mean's by that much.
  // Later rounds (--mean-steps 2+) are a line search on the seed means alone (gap::line_search_step);
  // a candidate's rounds end at the first after the first that does not step.
  //
  // Phase 5: each confirmed candidate's response model. The seed means the steps above compare are each
  // three packings' chaotic responses; one magnitude's mean can fit better than its neighbours' by
  // chance, and a search through them stops there.
  // Every confirmed candidate gets a line through all its runs and the baseline's instead
  // (gap::fit_response, seed offsets and one slope per row), with the line's own prediction variance in
  // the noise, before the verdict compares them: a candidate the verdict would not name now is searched
  // as far as its rows point, like the one it would: a candidate left where its first steps stopped
  // would be compared at a magnitude it was never fitted at. The line is local: its
  // runs are those between the magnitudes run on every seed next to the current one on either side (the
  // window). Its minimum within the window, widened by half its span on either side, is run on every
  // seed when no magnitude run on every seed lies within 2 % of the range of it and the model promises
  // a fitted-row chi2 at least 1 lower (--leader-steps rounds, default 2); the window then takes it in.
  // A round that does not step runs the bracket once instead when the minimum is the outermost
  // magnitude run on every seed (gap::bracket_step). A candidate's magnitude is then the model's minimum
  // within the window, its prediction the model's seed mean there and its interval the model's profile
  // over the widened window.
  //
  // One candidate's state through phases 4 and 5: the magnitudes run on every seed with their seed
  // means (the baseline's included), the picture's noise, the stage and round, the model's window, the
  // magnitude a round's promise is measured from, whether its bracket was made (once), and the step in
  // flight.
  struct Steps {
    enum Stage { kMean, kModel, kDone } stage = kMean;
    int round = 0;
    std::vector<std::pair<double, VectorXd>> means;
    gap::Noise pic_noise;
    double w0 = 0, w1 = 0, current = 0;
    bool bracketed = false;
    CandidateResult::LeaderStep ls;   // this round's (phase 5)
    gap::Bracket br;                  // this round's (phase 5)
    double eta = 0;                   // the step in flight
    std::vector<std::string> ids;     // its runs, one per seed
    int left = 0;                     // of which not yet done
  };
  std::map<int, Steps> steps;
  // a line of the steps' log while runs are going: off the progress bar's line on a terminal first
  const auto off_the_bar = [] {
    if (isatty(2)) std::fputc('\n', stderr);
  };
  const auto magnitudes = [&](int c) {   // those run on every seed, the baseline's included
    std::vector<double> all;
    for (const auto& e : steps.at(c).means) all.push_back(e.first);
    return all;
  };
  const auto model_of = [&](const CandidateResult& x, double w0, double w1) {
    const auto inside = [&](double eta) { return eta >= w0 - 1e-12 * std::max(1.0, std::fabs(w0)) && eta <= w1 + 1e-12 * std::max(1.0, std::fabs(w1)); };
    std::vector<gap::ResponseRun> rr;
    if (inside(x.cand.baseline))
      for (int k = 0; k < st.seeds; ++k) rr.push_back({x.cand.baseline, k, d.base_seeds[static_cast<std::size_t>(k)]});
    for (const auto& [id, t] : d.tags)
      if (t.candidate == x.cand.name && t.seed < st.seeds && inside(t.magnitude)) rr.push_back({t.magnitude, t.seed, rows(id)});
    return gap::fit_response(rr, st.seeds, x.cand.baseline, x.cand.hi - x.cand.lo);
  };
  const auto not_used = [&](int c, const std::invalid_argument& e) {
    off_the_bar();
    std::printf("demlab gap: response model not used for %s: %s\n", d.cands[c].cand.name.c_str(), e.what());
    d.cands[c].response_model_not_used = e.what();
    std::fflush(stdout);
  };
  // candidate c's step at `eta` on every seed, in flight
  const auto launch = [&](int c, double eta) {
    Steps& s = steps.at(c);
    s.eta = eta;
    s.ids.clear();
    for (int k = 0; k < st.seeds; ++k) {
      s.ids.push_back(add_run(&d.cands[c].cand, eta, k));
      waiting[s.ids.back()].push_back({c, kStepRun});
    }
    s.left = st.seeds;
    return s.ids;
  };
  // phase 5's end for candidate c: its magnitude, prediction and interval from the model
  const auto model_finish = [&](int c) {
    Steps& s = steps.at(c);
    s.stage = Steps::kDone;
    CandidateResult& x = d.cands[c];
    try {
      const gap::ResponseModel m = model_of(x, s.w0, s.w1);
      const double w = s.w1 - s.w0;
      const gap::Profile inside = gap::response_profile(m, d.observed, d.noise, d.train, s.w0, s.w1);
      gap::Profile p = gap::response_profile(m, d.observed, d.noise, d.train, std::max(x.cand.lo, s.w0 - 0.5 * w), std::min(x.cand.hi, s.w1 + 0.5 * w));
      x.before_model = x.fitted;
      x.fitted = inside.best;
      x.prediction = m.predict(x.fitted);
      p.best = inside.best;
      p.chi2_min = inside.chi2_min;
      p.lo = std::min(p.lo, x.fitted);
      p.hi = std::max(p.hi, x.fitted);
      x.profile = p;
      x.response_model = true;
      x.response_runs = m.runs;
      x.response_dof = m.dof;
      x.response_window = {s.w0, s.w1};
    } catch (const std::invalid_argument& e) {
      not_used(c, e);
    }
    update_one(x);
  };
  // phase 5, candidate c's next round: its runs, or nothing when its search is over
  const auto model_round = [&](int c) -> std::vector<std::string> {
    Steps& s = steps.at(c);
    CandidateResult& x = d.cands[c];
    if (s.round >= st.leader_steps) {
      model_finish(c);
      return {};
    }
    const double span = x.cand.hi - x.cand.lo, tol = 0.02 * span;
    try {
      const gap::ResponseModel m = model_of(x, s.w0, s.w1);
      const double w = s.w1 - s.w0;
      const gap::Profile p = gap::response_profile(m, d.observed, d.noise, d.train, std::max(x.cand.lo, s.w0 - 0.5 * w), std::min(x.cand.hi, s.w1 + 0.5 * w));
      const double now = gap::chi2(d.observed - m.predict(s.current), m.noise_at(d.noise, s.current), d.train);
      bool near = false;
      for (const auto& e : s.means) near = near || std::fabs(e.first - p.best) < tol;
      s.ls = CandidateResult::LeaderStep{};
      s.ls.magnitude = p.best, s.ls.promised_fit_chi2 = p.chi2_min, s.ls.gain = now - p.chi2_min;
      s.ls.run = !near && s.ls.gain >= 1.0;
      // the bracket: a round that does not step, with the model's minimum at or beyond the
      // outermost magnitude run on every seed on the side away from the baseline, has no run that
      // bounds the minimum there. A line through runs below a response that bends points short of
      // the minimum (a chord under a convex response), so one magnitude further is run, once
      // (gap::bracket_step)
      s.br = gap::Bracket{};
      if (!s.ls.run && !s.bracketed) {
        s.br = gap::bracket_step(magnitudes(c), p.best, x.cand.baseline, x.cand.lo, x.cand.hi, tol);
        if (s.br.made()) {
          s.ls.rule = "bracket";
          s.ls.model_minimum = p.best;
          s.ls.magnitude = s.br.step;
          s.ls.edge = s.br.edge;
          s.ls.run = s.bracketed = true;
        }
      }
    } catch (const std::invalid_argument& e) {
      not_used(c, e);
      s.stage = Steps::kDone;
      return {};
    }
    if (!s.ls.run) {
      x.leader_steps.push_back(s.ls);
      model_finish(c);
      return {};
    }
    const double eta = s.ls.magnitude;
    off_the_bar();
    if (s.br.made())
      std::printf("demlab gap: response model's bracket: %s minimum at %.4g, at the outermost magnitude run on every seed (%.4g); running %.4g\n",
                  x.cand.name.c_str(), s.ls.model_minimum, s.br.edge, eta);
    else
      std::printf("demlab gap: response-model step: %s %.4g -> %.4g\n", x.cand.name.c_str(), s.current, eta);
    std::fflush(stdout);
    return launch(c, eta);
  };
  // phase 5's start for candidate c, after its seed-mean steps: its window around its magnitude
  const auto model_start = [&](int c) -> std::vector<std::string> {
    Steps& s = steps.at(c);
    if (st.leader_steps <= 0) {
      s.stage = Steps::kDone;
      return {};
    }
    s.stage = Steps::kModel;
    s.round = 0;
    s.current = d.cands[c].fitted;
    std::tie(s.w0, s.w1) = gap::window_around(magnitudes(c), s.current);
    return model_round(c);
  };
  // phase 4's end for candidate c: its interval
  const auto mean_finish = [&](int c) {
    CandidateResult& x = d.cands[c];
    const Steps& s = steps.at(c);
    const auto& m = s.means;
    for (const auto& e : m) x.all_seeds.push_back(e.first);
    if (m.size() >= 3) {   // a step taken: the picture's interval, else the seed-0 search's
      x.profile = gap::fit_profile(gap::seed_mean_picture(x.evaluated, m), d.observed, s.pic_noise, d.train, x.cand.lo, x.cand.hi);
      x.profile.lo = std::min(x.profile.lo, x.fitted);
      x.profile.hi = std::max(x.profile.hi, x.fitted);
    }
    // at least the linear model's interval: the seed means' sensitivity between the fitted magnitude
    // and the magnitude run on every seed nearest it (a profile through single runs can be far narrower
    // than the noise allows)
    const std::pair<double, VectorXd>* at = nullptr;
    const std::pair<double, VectorXd>* other = nullptr;
    for (const auto& e : m)
      if (std::fabs(e.first - x.fitted) < 1e-12 * std::max(1.0, std::fabs(x.fitted))) at = &e;
    for (const auto& e : m)
      if (&e != at && (!other || std::fabs(e.first - x.fitted) < std::fabs(other->first - x.fitted))) other = &e;
    if (at && other) {
      const VectorXd sens = (at->second - other->second) / (at->first - other->first);
      const double half = gap::linear_half_width(sens, d.noise, d.train, x.chi2_train, dof_train);
      x.profile.lo = std::max(x.cand.lo, std::min(x.profile.lo, x.fitted - half));
      x.profile.hi = std::min(x.cand.hi, std::max(x.profile.hi, x.fitted + half));
    }
  };
  // phase 4, candidate c's rounds from its current one: the next step's runs, or phase 5's
  const auto mean_round = [&](int c) -> std::vector<std::string> {
    Steps& s = steps.at(c);
    CandidateResult& x = d.cands[c];
    for (; s.round < st.mean_steps; ++s.round) {
      double eta, promised, gain;
      if (s.round == 0) {
        const auto pic = gap::seed_mean_picture(x.evaluated, s.means);
        const gap::Noise& pn = s.pic_noise;
        eta = gap::seed_mean_step(pic, d.observed, pn, d.train, x.cand.lo, x.cand.hi, x.cand.baseline);
        promised = gap::chi2(d.observed - gap::interpolate(pic, eta), d.noise, d.train);
        gain = gap::chi2(d.observed - x.prediction, pn, d.train) - gap::chi2(d.observed - gap::interpolate(pic, eta), pn, d.train);
      } else {
        // later rounds: a line search on the seed means alone (gap::line_search_step)
        const gap::LineStep ls = gap::line_search_step(s.means, d.observed, d.noise, d.train, x.cand.lo, x.cand.hi, 0.02 * (x.cand.hi - x.cand.lo));
        eta = ls.eta;
        promised = ls.promise;
        gain = std::isfinite(ls.eta) ? x.chi2_train - ls.promise : 0.0;
      }
      const double tol = 0.02 * (x.cand.hi - x.cand.lo);
      bool near = !std::isfinite(eta);
      for (const auto& e : s.means) near = near || std::fabs(e.first - eta) < tol;
      const bool go = !near && gain >= 1.0;
      x.mean_steps.push_back({eta, promised, std::nan(""), go, false, s.round == 0 ? "picture" : "line"});
      if (go) {
        off_the_bar();
        std::printf("demlab gap: seed-mean step: %s %.4g -> %.4g\n", x.cand.name.c_str(), x.fitted, eta);
        std::fflush(stdout);
        return launch(c, eta);
      }
      if (s.round > 0) break;   // the first round's picture may see nothing the line search would
    }
    mean_finish(c);
    return model_start(c);
  };
  // candidate c confirmed on every seed: its seed mean there, then phases 4 and 5
  const auto on_confirmed = [&](int c) -> std::vector<std::string> {
    CandidateResult& x = d.cands[c];
    const std::vector<VectorXd>& ys = conf.at(c);
    const double at = conf_at[c];
    const VectorXd m = mean_of(ys);
    x.confirmed = true;
    Steps& s = steps[c];
    s.means = {{x.cand.baseline, d.base_mean}, {at, m}};
    if (at == x.fitted) {
      x.prediction = m;
    } else {
      // fitted at the baseline: the baseline's seeds are its prediction, unless the seed mean at the
      // probe fits the fitted rows better
      x.confirmed_at = at;
      x.prediction = d.base_mean;
      if (gap::chi2(d.observed - m, d.noise, d.train) < d.x2_train) {
        x.fitted = at;
        x.prediction = m;
      }
    }
    // the confirmation's seed-0 run is a seed-0 point of the search (the same run when the magnitude
    // was one already made)
    if (!gap::has_magnitude(x.evaluated, at)) x.evaluated.push_back({at, ys.front()});
    update_one(x);
    s.pic_noise = gap::with_response_spread(d.noise, d.features, base_raw, ys);
    return mean_round(c);
  };
  // candidate c's step on every seed is done: take it in, then its next round
  const auto stepped = [&](int c) -> std::vector<std::string> {
    Steps& s = steps.at(c);
    CandidateResult& x = d.cands[c];
    const double eta = s.eta;
    std::vector<VectorXd> ys;
    for (const auto& id : s.ids) ys.push_back(rows(id)), x.runs.push_back(id);
    const VectorXd m = mean_of(ys);
    if (!gap::has_magnitude(x.evaluated, eta)) x.evaluated.push_back({eta, ys.front()});
    s.means.push_back({eta, m});
    if (s.stage == Steps::kMean) {
      x.mean_steps.back().fit_chi2 = gap::chi2(d.observed - m, d.noise, d.train);
      if (x.mean_steps.back().fit_chi2 < x.chi2_train) {
        x.fitted = eta;
        x.prediction = m;
        x.mean_steps.back().kept = true;
      }
      update_one(x);
      ++s.round;
      return mean_round(c);
    }
    x.all_seeds.push_back(eta);
    if (s.br.made()) {
      // the window: beyond the edge when the step's seed mean fits the fitted rows better than
      // the edge's, else across it (around the edge: its inner neighbour to the step)
      s.ls.fit_chi2 = gap::chi2(d.observed - m, d.noise, d.train);
      for (const auto& e : s.means)
        if (e.first == s.br.edge) s.ls.edge_fit_chi2 = gap::chi2(d.observed - e.second, d.noise, d.train);
      const bool beyond = s.ls.fit_chi2 < s.ls.edge_fit_chi2;
      s.ls.window = beyond ? "beyond" : "across";
      s.current = beyond ? eta : s.br.edge;
      std::tie(s.w0, s.w1) = gap::window_around(magnitudes(c), s.current);
    } else {
      // the window takes the new magnitude in; a later round looks around it
      s.current = eta;
      s.w0 = std::min(s.w0, eta), s.w1 = std::max(s.w1, eta);
      if (s.round + 1 < st.leader_steps) std::tie(s.w0, s.w1) = gap::window_around(magnitudes(c), eta);
    }
    x.leader_steps.push_back(s.ls);
    ++s.round;
    return model_round(c);
  };

  const auto on_done = [&](const std::string& id) {
    std::vector<std::string> more;
    const auto w = waiting.find(id);
    if (w == waiting.end()) return more;
    const auto who = w->second;
    waiting.erase(w);
    const VectorXd& y = rows(id);
    for (const auto& [c, k] : who) {
      CandidateResult& x = d.cands[c];
      std::vector<std::string> next;
      if (k == -1) {
        x.evaluated.back().second = y;
        next = advance(c, round_of[c] + 1);
      } else if (k == kStepRun) {
        if (--steps.at(c).left == 0) next = stepped(c);
      } else {
        conf[c][static_cast<std::size_t>(k)] = y;
        if (--conf_left[c] == 0) next = on_confirmed(c);
      }
      more.insert(more.end(), next.begin(), next.end());
    }
    return more;
  };
  // phase 2 (and 3, 4 and 5 with every leader confirmed): refit the leaders on seed 0, a 1-D search on
  // the fitted rows: the screen's one step, the profile's minimum, a refinement
  std::vector<int> lead(order.begin(), order.begin() + n_lead);
  std::vector<std::string> first;
  for (int c : lead)
    for (const auto& n : advance(c, 0)) first.push_back(n);
  cache.run_chains(first, chain_confirm ? "refits, confirmations and steps" : "refits", on_done);
  if (!chain_confirm) {
    // phase 3: confirm the best refits on every seed, chosen on their seed-0 predictions
    lead = by_verdict(lead, admissible(lead));
    std::vector<std::string> batch;
    for (int q = 0; q < n_conf; ++q)
      for (const auto& n : confirm(lead[q])) batch.push_back(n);
    cache.run_chains(batch, "confirmations and steps", on_done);
  }
  for (const auto& [c, left] : conf_left)
    if (left != 0 || !steps.count(c) || steps.at(c).stage != Steps::kDone)
      throw std::logic_error("demlab gap: candidate " + d.cands[c].cand.name + "'s confirmation or steps did not finish");
  update_figures();

  // the verdict
  std::vector<int> confirmed;
  for (std::size_t c = 0; c < d.cands.size(); ++c)
    if (d.cands[c].confirmed) confirmed.push_back(static_cast<int>(c));
  const std::set<int> ok = admissible(confirmed);
  for (int c : ok) d.cands[c].admissible = true;
  const int best = confirmed.empty() ? -1 : by_verdict(confirmed, ok).front();
  d.best = best;
  // held-out weights exp(-chi2/2) over the admissible confirmed candidates and the baseline ("none"),
  // relative to the best
  const double ref = best >= 0 ? std::min(d.x2_test, d.cands[best].chi2_test) : d.x2_test;
  const auto weight = [&](double chi2_test) { return std::exp(-0.5 * (chi2_test - ref)); };
  double wsum = weight(d.x2_test);
  for (int c : ok) wsum += weight(d.cands[c].chi2_test);
  // within noise by the omnibus test of gap::noise_p_value (chi2 over all rows and the largest single
  // |z|, Bonferroni-combined), the test the selftest uses to call a hidden effect detectable: chi2 over
  // many rows alone dilutes one row far out (a single hold-time row at z 5 among 35)
  // ... unless the best candidate's own evidence says otherwise: its fitted-row chi2 below the baseline's
  // by more than the likelihood ratio of one magnitude at p = 0.001 (10.83, chi2 scaled as in
  // `admissible`; with the screen's ~11 candidates about 1 % under no effect), and its held-out chi2
  // lower by at least 4. The omnibus test looks at the baseline alone: an effect spread thinly over many
  // rows can leave the baseline within noise while one magnitude of a candidate lowers the fitted rows'
  // chi2 far more than chance allows
  d.lr_evidence = false;
  if (best >= 0 && ok.count(best)) {
    const CandidateResult& b = d.cands[best];
    d.lr_evidence = gap::own_evidence(d.x2_train, b.chi2_train, dof_train, d.x2_test, b.chi2_test);
  }
  const bool within_noise = d.p_noise > 0.01 && !d.lr_evidence;
  if (within_noise || best < 0) {
    d.effect = "none";
    d.kind = "none";
    d.confidence = weight(d.x2_test) / wsum;
    if (within_noise) {
      // Bonferroni over the screen: the strongest score's p-value times the number of candidates
      double p_min = 1.0;
      for (const auto& x : d.cands) p_min = std::min(p_min, x.score.p_value);
      d.confidence = std::max(d.confidence, 1.0 - std::min(1.0, static_cast<double>(d.cands.size()) * p_min));
    }
  } else {
    const CandidateResult& b = d.cands[best];
    const double shrink = shrink_of(d.gap_before, b.gap_after);
    // the held-out rows must confirm the candidate when they can (gap::explains_gap)
    const bool confirmed_out = d.x2_test - b.chi2_test >= 4.0;
    const bool heldout_ok = gap::chi2_sf(d.x2_test, static_cast<int>(n_test)) > 0.01;
    const bool explains = gap::explains_gap(d.x2_train, b.chi2_train, dof_train, d.x2_test, b.chi2_test, static_cast<int>(n_test), shrink);
    d.effect = explains ? b.cand.name : (!confirmed_out && heldout_ok ? "none" : "unexplained");
    d.kind = explains ? b.cand.kind : d.effect;
    // the weight of what is named: the candidate, or the baseline when the answer is "none"; for
    // "unexplained", how surely the best candidate still leaves a held-out gap (1 - its chi2 p-value)
    if (d.effect == "unexplained")
      d.confidence = 1.0 - gap::chi2_sf(b.chi2_test, static_cast<int>(n_test));
    else
      d.confidence = (d.effect == "none" ? weight(d.x2_test) : weight(b.chi2_test)) / wsum;
    for (std::size_t c = 0; c < d.cands.size(); ++c) {
      if (static_cast<int>(c) == best) continue;
      const auto& x = d.cands[c];
      const bool close = x.refit && (!x.confirmed || ok.count(static_cast<int>(c))) &&
                         (x.chi2_test < b.chi2_test || gap::heldout_tie(x.chi2_test, b.chi2_test));
      const bool same = std::fabs(gap::signature_cosine(x.score.signature, b.score.signature, d.noise, d.train)) > 0.9;
      if (close || same) d.indistinguishable.push_back(x.cand.name);
    }
  }
  // the diagnosis's own cost, before any --evaluate runs (which change nothing above)
  d.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  d.run_ids.insert(base_ids.begin(), base_ids.end());
  for (const auto& x : d.cands) d.run_ids.insert(x.runs.begin(), x.runs.end());
  for (const auto& id : d.run_ids) d.run_seconds += cache.result(id).wall_time_s;
  d.baseline_runs = base_ids;
  {
    std::vector<double> bw;
    for (const auto& id : base_ids) bw.push_back(cache.result(id).wall_time_s);
    d.baseline_run_seconds = median_of(bw);
  }
  // the verdict goes to the log before any --evaluate runs: a run stopped during them keeps it
  if (best >= 0)
    std::printf("demlab gap: verdict %s (%s), confidence %.2f; best candidate %s at %.4g (%.4g to %.4g) %s; %zu runs, %.0f run-s, %.0f s\n",
                d.effect.c_str(), d.kind.c_str(), d.confidence, d.cands[best].cand.name.c_str(), d.cands[best].fitted, d.cands[best].profile.lo,
                d.cands[best].profile.hi, d.cands[best].cand.unit.c_str(), d.run_ids.size(), d.run_seconds, d.wall_s);
  else
    std::printf("demlab gap: verdict %s (%s), confidence %.2f; no candidate confirmed; %zu runs, %.0f run-s, %.0f s\n", d.effect.c_str(),
                d.kind.c_str(), d.confidence, d.run_ids.size(), d.run_seconds, d.wall_s);
  std::fflush(stdout);
  if (!st.hypotheses.empty()) {
    std::vector<std::string> hyp_ids;
    for (const auto& [name, value] : st.hypotheses) {
      const auto c = std::find_if(d.cands.begin(), d.cands.end(), [&](const CandidateResult& x) { return x.cand.name == name; });
      if (c == d.cands.end()) throw InputError("demlab gap: --evaluate " + name + ": not a candidate of this diagnosis");
      Diagnosis::Hypothesis h{name, value, 0, 0, 0, 0, {}, {}};
      for (int k = 0; k < st.seeds; ++k) h.runs.push_back(add_run(&c->cand, value, k));
      hyp_ids.insert(hyp_ids.end(), h.runs.begin(), h.runs.end());
      d.hypotheses.push_back(std::move(h));
    }
    cache.run(hyp_ids, "--evaluate on every seed");
    for (auto& h : d.hypotheses) {
      std::vector<VectorXd> ys;
      for (const auto& id : h.runs) {
        ys.push_back(rows(id));
        h.run_seconds += cache.result(id).wall_time_s;
      }
      h.mean = mean_of(ys);
      const VectorXd rr = d.observed - h.mean;
      h.chi2_train = gap::chi2(rr, d.noise, d.train);
      h.chi2_test = gap::chi2(rr, d.noise, d.test);
      h.gap_after = gap::rms_z(rr, d.noise, d.test);
    }
  }
  for (const auto& [id, tag] : d.tags) rows(id);   // every run is read above; this keeps predictions.csv whole regardless
  return d;
}

// ------------------------------------------------------------------------------------------------
// gap.json (schema: docs/gap.md)

void set_load_cap(Settings& s, double cap) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", cap);
  std::string v = b;
  if (v.find_first_of(".e") == std::string::npos) v += ".0";
  s.common.push_back({"loading.max_kPa", v});
  s.cap_kPa = cap;
  // the scenario's own top load: a cap at or above it changes no run
  const auto& l = s.base.loading;
  double top = l.steps_kPa.empty() ? l.max_kPa : l.steps_kPa.back();
  for (double p : l.surcharge_kPa) top = std::max(top, p);
  s.cap_binds = cap < top;
}

// --max-kPa auto: 1.25 x the highest load the observations speak of, in whole kPa. The model beyond
// it is never compared with anything; a run that has not failed by then counts as failing there.
void set_auto_cap(Settings& s, const gap::Observations& obs) {
  if (s.cap_spec != "auto") return;
  const double top = std::max(obs.curve.load_kPa.back(), obs.failure.known ? obs.failure.max_kPa : 0.0);
  set_load_cap(s, std::ceil(1.25 * top));
}

int run_diagnosis(Settings st, const std::string& observed, const fs::path& out, const ExecConfig& ec, const fs::path& cache_dir) {
  const gap::Observations obs = gap::read_observations(observed);
  for (const auto& w : obs.warnings) std::fprintf(stderr, "demlab gap: warning: %s\n", w.c_str());
  set_auto_cap(st, obs);
  fs::create_directories(out);
  RunCache cache(cache_dir, ec);
  const Diagnosis d = diagnose(st, obs, cache);
  write_gap_json(out, st, obs, d);
  write_predictions_csv(out, d);
  print_diagnosis(d, out);
  gap_report(out);
  return 0;
}

}  // namespace demlab::gap::driver
