// `demlab gap --observed OBS --scenario BASE.toml [--effects LIST] [--holdout SPEC] [--seeds K]
//             [--leaders L] [-j N] [--executor local|slurm] [--cache DIR] --out DIR`
// `demlab gap selftest --scenario BASE.toml [--trials N] [--seed S] [--noise-mm E] ... --out DIR`
//
// The diagnosis of docs/gap.md: the baseline on K packing seeds (the noise), a screening run per
// candidate (sensitivity, score test with friction and stiffness recalibration projected out), 1-D
// refits of the leaders on the fitted rows, confirmation on every seed, the held-out gap before and
// after, and the verdict. Every DEM run is a case folder in the cache (named by a hash of its resolved
// scenario), run by the sweep executors; a second invocation reuses every finished run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include <unistd.h>

#include "cli/cli.hpp"
#include "cli/executor.hpp"
#include "core/fields.hpp"
#include "core/gap.hpp"
#include "core/photoelastic.hpp"
#include "core/physics.hpp"
#include "scenario/scenario.hpp"
#include "scenario/sweep.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json.hpp"
#include "util/version.hpp"

namespace demlab::cli {

namespace fs = std::filesystem;
using Eigen::VectorXd;

namespace {

double number_option(const Args& a, const std::string& key, double def) {
  const std::string v = a.option(key, "");
  if (v.empty()) return def;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (end == v.c_str() || *end) throw InputError(std::string("demlab gap: ") + key + " '" + v + "' is not a number");
  return x;
}

// ------------------------------------------------------------------------------------------------
// The run cache: one case folder per resolved scenario text.

class RunCache {
 public:
  RunCache(fs::path root, ExecConfig cfg) : root_(std::move(root)), cfg_(std::move(cfg)) { fs::create_directories(root_ / "cases"); }

  // Registers a run; returns its id. The scenario is validated here, so a bad override fails before anything runs.
  std::string add(const std::string& text, const std::string& base_path) {
    try {
      scn::parse_scenario(text, base_path);
    } catch (const InputError& e) {
      throw InputError(std::string("demlab gap: a derived scenario is invalid: ") + e.what());
    }
    // keyed on what could change the run: the engine's physics and the scenario's text
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(scn::fnv1a64(dem::physics_fingerprint() + "\n" + text)));
    const std::string id = std::string("run-") + hex;
    const fs::path d = root_ / "cases" / id;
    if (!fs::exists(d / "scenario.toml")) {
      fs::create_directories(d);
      write_atomic(d / "scenario.toml", text);
    }
    return id;
  }

  // Runs every listed id that is not done yet, with a progress bar.
  void run(const std::vector<std::string>& ids, const std::string& phase) { run_chains(ids, phase, nullptr); }

  // Runs `ids` and, as each run is done (now or from the cache), the runs `next(id)` asks for, until none
  // are asked for: chains of dependent runs (1-D searches) that keep every slot busy instead of waiting
  // for each other round by round. `next` is called as each run ends, and again for a run asked for
  // once more after it ended: it answers for what is newly waiting on that run.
  void run_chains(const std::vector<std::string>& ids, const std::string& phase,
                  const std::function<std::vector<std::string>(const std::string&)>& next) {
    std::vector<std::string> todo;
    std::set<std::string> seen;
    // the runs of `want` still to make, following the chains through those already done
    const std::function<std::vector<std::string>(const std::vector<std::string>&)> expand = [&](const std::vector<std::string>& want) {
      std::vector<std::string> out;
      for (const auto& id : want) {
        // new and not done yet: to run. Done, whether new or asked for again once it ended (a
        // confirmation's seed-0 run that a search already made): follow its chain. Queued or running:
        // its chain goes on when it ends.
        if (seen.insert(id).second && refresh(id) != "done") {
          out.push_back(id);
          continue;
        }
        if (next && state_[id].status == "done")
          for (const auto& n : expand(next(id))) out.push_back(n);
      }
      return out;
    };
    todo = expand(ids);
    auto bar = [&] {
      std::size_t done = 0, running = 0, failed = 0;
      const std::size_t total = seen.size();   // grows as chains ask for more runs
      for (const auto& id : seen) {
        const std::string& st = state_[id].status;
        done += st == "done";
        running += st == "running";
        failed += st == "failed";
      }
      const int w = 30;
      const int filled = total ? static_cast<int>(w * done / total) : w;
      std::fprintf(stderr, "%s[%s%s] %zu/%zu runs done, %zu running%s  %s%s", isatty(2) ? "\r" : "", std::string(filled, '#').c_str(),
                   std::string(w - filled, '.').c_str(), done, total, running, failed ? (", " + std::to_string(failed) + " failed").c_str() : "",
                   phase.c_str(), isatty(2) ? "   " : "\n");
      std::fflush(stderr);
    };
    if (todo.empty()) return;
    bar();
    ExecConfig c = cfg_;
    c.verbose = false;
    std::string failed;
    const MoreCases more = [&](const std::string& id) -> std::vector<std::string> {
      if (state_[id].status != "done") {
        if (failed.empty()) failed = id;
        return {};
      }
      return next ? expand(next(id)) : std::vector<std::string>{};
    };
    execute_cases(root_, todo, state_, c, bar, more);
    if (isatty(2)) std::fprintf(stderr, "\n");
    if (failed.empty())
      for (const auto& id : seen)
        if (state_[id].status != "done") failed = id;
    if (!failed.empty())
      throw std::runtime_error("demlab gap: run " + failed + " failed (exit " + std::to_string(state_[failed].exit_code) + "); see " +
                               (root_ / "cases" / failed / "run.log").string() + ". Finished runs are kept: run the command again to retry.");
  }

  // A case's status from its folder. A finished run written by an older demlab, whose results lack a
  // column the diagnosis reads, is made pending again (its folder emptied) and said so.
  const std::string& refresh(const std::string& id) {
    const fs::path d = root_ / "cases" / id;
    state_[id] = case_status(d);
    if (state_[id].status == "done") {
      const std::string missing = gap::missing_run_columns((d / "run").string());
      if (!missing.empty()) {
        std::fprintf(stderr, "demlab gap: %s: its load_settlement.csv lacks %s (an older demlab); running it again\n", id.c_str(), missing.c_str());
        fs::remove(d / "DONE");
        fs::remove(d / "attempts");
        fs::remove_all(d / "run");
        results_.erase(id);
        state_[id] = case_status(d);
      }
    }
    return state_[id].status;
  }

  // A finished run's result, read from its folder once (diagnosis, selftest scoring and costing all ask).
  const gap::RunResult& result(const std::string& id) const {
    auto it = results_.find(id);
    if (it == results_.end()) it = results_.emplace(id, gap::read_run((root_ / "cases" / id / "run").string())).first;
    return it->second;
  }
  fs::path dir(const std::string& id) const { return root_ / "cases" / id; }
  const fs::path& root() const { return root_; }

 private:
  fs::path root_;
  ExecConfig cfg_;
  std::map<std::string, CaseStatus> state_;
  mutable std::map<std::string, gap::RunResult> results_;
};

// ------------------------------------------------------------------------------------------------

struct Settings {
  std::string scenario_path;
  std::string base_text, base_dir;
  scn::Scenario base;
  std::vector<std::string> effects;   // candidate names to consider (empty: all)
  gap::Holdout holdout;
  std::string holdout_spec;
  int seeds = 3;
  int leaders = 3;
  int confirm = 3;   // --confirm, default --leaders
  int max_search = 3;   // search rounds: the screen's one step, the profile's minimum, a refinement
  int mean_steps = 1;   // --mean-steps: rounds of the seed-mean step after the confirmation (0: none)
  int leader_steps = 2;   // --leader-steps: rounds of each confirmed candidate's response-model step or bracket (0: the model is not used)
  std::vector<std::pair<std::string, double>> hypotheses;   // --evaluate NAME=VALUE,...: run on every seed, judged, not fitted
  std::vector<std::pair<std::string, std::string>> common;   // overrides of every run (--max-kPa)
  std::string cap_spec = "none";
  double cap_kPa = 0;   // the resolved --max-kPa (0: none); the candidates' runs stop there, the baseline's do not
  bool cap_binds = false;   // below the scenario's own top load
};

struct CandidateResult {
  gap::Candidate cand;
  gap::Score score;
  gap::Score score_static;                              // without the hold-time rows (= score when there are none)
  double gain = 0, gain_static = 0;                     // the score's chi2 reduction within the range (gap::gain_within_range)
  double screen_drop = 0, screen_drop_static = 0;       // fitted-row chi2 at the baseline minus at the screening run (seed 0)
  int lead_rank = 0;                                    // place in gap::lead_order (before the hold-time rule)
  std::vector<std::pair<double, VectorXd>> evaluated;   // on seed 0
  bool refit = false, confirmed = false;
  bool admissible = false;                              // fits its fitted rows about as well as the best (confirmed only)
  gap::Profile profile;
  double fitted = 0;
  VectorXd prediction;                                  // seed-mean (confirmed) or CRN-corrected
  double chi2_train = 0, chi2_test = 0, gap_after = 0, explained_test = 0, delta_aic = 0;
  std::vector<std::string> runs;
  // the seed-mean step (phase 4), per round: where the picture pointed, what it promised, and whether
  // it was run on every seed and kept
  struct MeanStep {
    double magnitude = 0, promised_fit_chi2 = 0, fit_chi2 = std::nan("");
    bool run = false, kept = false;
    std::string rule;   // "picture" (the first round) or "line" (gap::line_search_step)
  };
  std::vector<MeanStep> mean_steps;
  // the response model (phase 5, gap::fit_response; every confirmed candidate): per round, the model's minimum and
  // whether it was run on every seed; then the magnitude and interval it gives
  struct LeaderStep {
    double magnitude = 0, promised_fit_chi2 = 0, gain = 0;   // for a bracket: the model's minimum's promise and gain
    bool run = false;
    std::string rule = "model";   // "model" (the line's minimum) or "bracket" (one step past an unbracketed one)
    // a bracket's: the model's minimum, the edge it stepped past, the seed means' fitted-row chi2 at the
    // edge and at the step, and the window the final model took ("beyond" the edge or "across" it)
    double model_minimum = std::nan(""), edge = std::nan(""), edge_fit_chi2 = std::nan(""), fit_chi2 = std::nan("");
    std::string window;
  };
  bool response_model = false;
  std::string response_model_not_used;   // why a confirmed candidate has no response model
  int response_runs = 0, response_dof = 0;
  double before_model = std::nan("");   // the fitted magnitude before the model replaced it
  std::pair<double, double> response_window{0, 0};   // the magnitudes its runs were taken from
  std::vector<LeaderStep> leader_steps;
  std::vector<double> all_seeds;   // the magnitudes run on every seed (the baseline's included)
  double confirmed_at = std::nan("");   // the confirmation's magnitude when the search ended at the baseline
};

struct Diagnosis {
  std::vector<gap::Feature> features;
  std::vector<bool> train, test;
  VectorXd observed, base_mean;
  gap::Noise noise;   // of the rows: sigma and covariance
  std::vector<VectorXd> base_seeds;
  double x2_all = 0, p_all = 1, x2_train = 0, x2_test = 0, gap_before = 0;
  double p_noise = 1;   // gap::noise_p_value of the baseline's residual: the within-noise test
  bool lr_evidence = false;   // the best candidate's likelihood ratio overrules a within-noise baseline
  std::vector<CandidateResult> cands;
  std::string effect = "none", kind = "none";
  double confidence = 0;
  int best = -1;
  std::vector<std::string> indistinguishable;
  // --evaluate: a named magnitude's seed mean judged on the same rows, after the diagnosis (it changes nothing)
  struct Hypothesis {
    std::string name;
    double magnitude = 0, chi2_train = 0, chi2_test = 0, gap_after = 0;
    double run_seconds = 0;   // its runs' recorded wall times (not in the diagnosis's run_seconds)
    std::vector<std::string> runs;
    VectorXd mean;            // its seed mean of the rows
  };
  std::vector<Hypothesis> hypotheses;
  // every run the diagnosis made, by cache id: what it was and its values of the rows (uncensored)
  struct RunTag {
    std::string candidate;   // "baseline" or a candidate's name
    double magnitude = 0;
    int seed = 0;            // the packing seed's index (0 = the scenario's seed)
    VectorXd rows;
  };
  std::map<std::string, RunTag> tags;
  double wall_s = 0;                // the diagnosis's wall time, up to its verdict (--evaluate runs excluded)
  std::set<std::string> run_ids;   // every run the diagnosis used (--evaluate's are in hypotheses[].runs)
  double run_seconds = 0;          // their wall times summed, as recorded when each ran (cached or not)
  // the median recorded wall time of the baseline's runs: run_seconds in units of it is the diagnosis's
  // cost on any host (the VM's hosts differ by 3-5x in speed: docs/performance.md)
  double baseline_run_seconds = 0;
  std::vector<std::string> baseline_runs;   // the baseline on each seed
};

// The scenario of one run: the base with `ov`, the common overrides (the load cap unless `capped` is
// false) and the packing seed.
std::string seeded(const Settings& s, const std::vector<std::pair<std::string, std::string>>& ov, int seed_index, bool capped = true) {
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
  // leaves the range): seed 0's own response can run against the mean's. In selftest trial 7 (drag 0.88
  // hidden), drag at 0.26 and 0.5 Pa s settled seed 0 by 0.4 mm more at 20.6 kPa than seed 0 without
  // (z +2), the hidden drag's own packing by 0.1 mm; its search returned to 0 and the trial was named
  // none. The seed mean at that magnitude, rather than seed 0, then decides (the seed-mean step below).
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
  // mean fits the fitted rows better. The interval is then the picture's. (Until 2026-12-20, fifth
  // session, only where the promise would make the candidate admissible: the promise is local, and
  // selftest trial 7 with hold courses never ran drag's 0.515, promised 71.2 against the leader's 39.6,
  // while the hidden 0.88 fits 40.4.)
  // The picture is judged with the packings' spread in their response to the candidate added to the
  // noise (gap::with_response_spread, from the confirmation's seeds against the baseline's): away from
  // the magnitudes run on every seed it is seed 0's response, which departs from the mean's by that much.
  // Later rounds (--mean-steps 2+) are a line search on the seed means alone (gap::line_search_step);
  // a candidate's rounds end at the first after the first that does not step.
  //
  // Phase 5: each confirmed candidate's response model. The seed means the steps above compare are each
  // three packings' chaotic responses; one magnitude's mean can fit better than its neighbours' by
  // chance, and a search through them stops there (selftest trial 5: drag 0.431 against a true 0.725).
  // Every confirmed candidate gets a line through all its runs and the baseline's instead
  // (gap::fit_response, seed offsets and one slope per row), with the line's own prediction variance in
  // the noise, before the verdict compares them: a candidate the verdict would not name now is searched
  // as far as its rows point, like the one it would (until 2026-12-20, fifth session, the leader alone:
  // selftest trial 7 with hold courses named rolling resistance, fitted-row chi2 39.6, while drag stood
  // at 0.325 Pa s with 76.7 and the hidden 0.88 fits 40.4 on the same seeds). The line is local: its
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
      // bounds the minimum there. A line through runs below a response that bends points short
      // (trial 7: the chord 0.254-0.530 Pa s put drag at 0.52, true 0.88, where the seed means fit
      // 15.5 at 0.530 and 11.5 at 0.806), so one magnitude further is run, once (gap::bracket_step)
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
  // 35 rows once called a hold-time row at z 5.2 noise (trial 7, drag 0.88 Pa s hidden)
  // ... unless the best candidate's own evidence says otherwise: its fitted-row chi2 below the baseline's
  // by more than the likelihood ratio of one magnitude at p = 0.001 (10.83, chi2 scaled as in
  // `admissible`; with the screen's ~11 candidates about 1 % under no effect), and its held-out chi2
  // lower by at least 4. The omnibus test looks at the baseline alone: selftest trial 8 (creep 0.235
  // hidden) had p = 0.69 over 51 rows, while creep at 0.19 took the fitted rows' chi2 from 33.0 to 8.2
  // on 33 rows and the held-out rows' from 13.7 to 9.2 (the null trials' best drops: 6.2 and 0)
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

// predictions.csv: one line per run, its values of the rows (the observations first, then the baseline's
// seeds, then the candidates' runs in name, magnitude and seed order); noise.csv: the rows' noise
// covariance (step 3), under the same row names
void write_predictions_csv(const fs::path& out, const Diagnosis& d) {
  std::string names;
  for (const auto& f : d.features) {
    char b[96];
    char at[32] = "";
    if (f.observable == "course_share") std::snprintf(at, sizeof at, ":%.4gms", 1e3 * f.window_s);   // one per time
    const std::string what = !f.region.empty()      ? f.observable + ":" + f.region
                             : !f.statistic.empty() ? f.observable + ":" + f.statistic
                                                    : f.observable + at;
    std::snprintf(b, sizeof b, "%s%s%s@%.4g", names.empty() ? "" : ",", what.c_str(), f.held_out ? "(held out)" : "", f.load_kPa);
    names += b;
  }
  std::ostringstream o;
  o << "run,candidate,magnitude,seed," << names << "\n";
  const auto line = [&](const std::string& id, const std::string& who, double eta, const std::string& seed, const VectorXd& y) {
    o << id << "," << who << "," << std::setprecision(10) << eta << "," << seed;
    for (Eigen::Index k = 0; k < y.size(); ++k) o << "," << std::setprecision(8) << y[k];
    o << "\n";
  };
  line("observed", "observed", 0, "", d.observed);
  std::vector<std::pair<std::string, const Diagnosis::RunTag*>> runs;
  for (const auto& [id, tag] : d.tags) runs.push_back({id, &tag});
  std::stable_sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) {
    const bool ab = a.second->candidate == "baseline", bb = b.second->candidate == "baseline";
    if (ab != bb) return ab;
    if (a.second->candidate != b.second->candidate) return a.second->candidate < b.second->candidate;
    if (a.second->magnitude != b.second->magnitude) return a.second->magnitude < b.second->magnitude;
    return a.second->seed < b.second->seed;
  });
  for (const auto& [id, tag] : runs) line(id, tag->candidate, tag->magnitude, std::to_string(tag->seed), tag->rows);
  write_atomic(out / "predictions.csv", o.str());
  std::ostringstream c;
  c << names << "\n";
  const Eigen::MatrixXd cov = d.noise.covariance();
  for (Eigen::Index i = 0; i < cov.rows(); ++i)
    for (Eigen::Index j = 0; j < cov.cols(); ++j) c << std::setprecision(8) << cov(i, j) << (j + 1 < cov.cols() ? "," : "\n");
  write_atomic(out / "noise.csv", c.str());
}

void write_gap_json(const fs::path& out, const Settings& st, const gap::Observations& obs, const Diagnosis& d) {
  JsonWriter j;
  j.begin_object();
  j.field("schema", std::string("demlab.gap/1"));
  j.field("software_version", std::string(DEMLAB_VERSION));
  j.field("commit", std::string(demlab::git_commit()));
  j.field("created_utc", utc_now());
  j.field("observed", fs::absolute(obs.path).string());
  j.field("observed_source", obs.source);
  j.key("observed_warnings").begin_array();
  for (const auto& w : obs.warnings) j.value(w);
  j.end_array();
  j.field("scenario", fs::absolute(st.scenario_path).string());
  j.field("seeds", st.seeds);
  j.field("holdout", st.holdout_spec);
  j.field("wall_time_s", d.wall_s);
  // the cost whether or not the runs came from the cache: the runs' own wall times
  j.field("runs", static_cast<int>(d.run_ids.size()));
  j.field("run_seconds", d.run_seconds);
  j.key("baseline_runs").begin_array();
  for (const auto& id : d.baseline_runs) j.value(id);
  j.end_array();
  j.field("baseline_run_seconds", d.baseline_run_seconds);
  j.field("cost_in_baseline_runs", d.baseline_run_seconds > 0 ? d.run_seconds / d.baseline_run_seconds : std::nan(""));
  // where
  j.key("where").begin_object();
  j.field("chi2", d.x2_all);
  j.field("n_rows", static_cast<int>(d.features.size()));
  j.field("p_value", d.p_all);
  j.field("omnibus_p_value", d.p_noise);
  j.field("within_noise", d.p_noise > 0.01);
  j.key("by_stage").begin_array();
  // the shares are of the rows' marginal z^2 (independent rows), which add up to 1 over the groups;
  // chi2 with the covariance does not split by rows
  const gap::Noise marginal(d.noise.sigma);
  const double x2_marginal = gap::chi2(d.observed - d.base_mean, marginal, std::vector<bool>(d.features.size(), true));
  // one group of rows (a stage and observable, or a region): its count, mean residual, rms z,
  // largest |z| and share of the marginal chi2
  const VectorXd resid = d.observed - d.base_mean;
  const auto group_fields = [&](const std::vector<bool>& m) {
    int cnt = 0;
    double mean = 0, maxz = 0;
    for (std::size_t k = 0; k < m.size(); ++k) {
      if (!m[k]) continue;
      const auto i = static_cast<Eigen::Index>(k);
      ++cnt;
      mean += resid[i];
      maxz = std::max(maxz, std::fabs(resid[i] / d.noise.sigma[i]));
    }
    j.field("rows", cnt);
    j.field("mean_residual", mean / cnt);
    j.field("rms_z", gap::rms_z(resid, d.noise, m));
    j.field("max_abs_z", maxz);
    j.field("chi2_share", x2_marginal > 0 ? gap::chi2(resid, marginal, m) / x2_marginal : 0.0);
  };
  const auto mask = [&](const std::function<bool(const gap::Feature&)>& in) {
    std::vector<bool> m(d.features.size());
    for (std::size_t k = 0; k < m.size(); ++k) m[k] = in(d.features[k]);
    return m;
  };
  for (const std::string stage : {"elastic", "approach", "failure"}) {
    for (const std::string obsname : {"settlement", "hold_time", "early_share", "course_share", "course_spread", "failure_load", "shear_strain",
                                       "g2_share", "chain_statistic"}) {
      const std::vector<bool> m = mask([&](const gap::Feature& f) { return f.stage == stage && f.observable == obsname; });
      if (std::none_of(m.begin(), m.end(), [](bool x) { return x; })) continue;
      j.begin_object();
      j.field("stage", stage);
      j.field("observable", obsname);
      j.field("unit", std::string(obsname == "settlement" ? "mm" : obsname == "hold_time" ? "s" : obsname == "early_share" || obsname == "course_share" || obsname == "course_spread" ? "1" : obsname == "shear_strain" ? "%" : obsname == "g2_share" ? "1" : obsname == "chain_statistic" ? "-" : "kPa"));
      group_fields(m);
      j.end_object();
    }
  }
  j.end_array();
  // by region of the box: the field observations' rows (core/fields.hpp, core/photoelastic.hpp), over
  // all their loads, one entry per region and observable
  j.key("regions").begin_array();
  for (const std::string obsname : {"shear_strain", "g2_share"})
    for (const gap::Region& reg : gap::regions()) {
      const std::vector<bool> m = mask([&](const gap::Feature& f) { return f.observable == obsname && f.region == reg.name; });
      const std::vector<bool> out = mask([&](const gap::Feature& f) { return f.observable == obsname && f.region == reg.name && f.held_out; });
      if (std::none_of(m.begin(), m.end(), [](bool x) { return x; })) continue;
      j.begin_object();
      j.field("region", std::string(reg.name));
      j.key("x_over_B").begin_array().value(reg.x_from).value(reg.x_to).end_array();
      j.key("depth_over_B").begin_array().value(reg.depth_from).value(reg.depth_to).end_array();
      j.field("observable", obsname);
      j.field("unit", std::string(obsname == "shear_strain" ? "%" : "1"));
      j.field("held_out_rows", static_cast<int>(std::count(out.begin(), out.end(), true)));
      group_fields(m);
      j.end_object();
    }
  j.end_array();
  if (obs.fields.empty() && obs.images.empty()) {
    j.field("regions_note", std::string("no field observations (fields.h5: strain grids or photoelastic images) were given; residuals are by stage and observable only"));
  } else {
    const auto at_loads = [](const auto& list) {
      std::string s;
      for (const auto& f : list) {
        char b[32];
        std::snprintf(b, sizeof b, " %.4g", f->load_kPa);
        s += b;
      }
      return s;
    };
    std::string note = "regions from";
    if (!obs.fields.empty()) note += " the maximum shear strain of " + std::to_string(obs.fields.size()) + " field observation(s) at" + at_loads(obs.fields) + " kPa";
    if (!obs.images.empty())
      note += std::string(obs.fields.empty() ? "" : " and") + " the G² shares of " + std::to_string(obs.images.size()) + " photoelastic image(s) at" +
              at_loads(obs.images) + " kPa";
    j.field("regions_note", note + " (" + (obs.fields.empty() ? obs.images.front()->file : obs.fields.front()->file) + ")");
  }
  j.key("rows").begin_array();
  for (std::size_t k = 0; k < d.features.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    const auto& f = d.features[k];
    j.begin_object();
    j.field("observable", f.observable);
    j.field("load_kPa", f.load_kPa);
    if (!f.step_loads_kPa.empty()) j.field("load_from_kPa", f.load_from_kPa);   // a row over a group of steps
    if (f.observable == "course_share") j.field("time_s", f.window_s);
    if (f.observable == "course_spread") j.field("grid_s", f.window_s);
    if (f.observable == "shear_strain") j.field("region", f.region).field("field", f.field->name);
    if (f.observable == "g2_share") j.field("region", f.region).field("image", f.image->name);
    if (f.observable == "chain_statistic") j.field("statistic", f.statistic);
    j.field("stage", f.stage);
    j.field("held_out", f.held_out);
    j.field("observed", d.observed[i]);
    j.field("sigma", d.noise.sigma[i]);
    j.field("baseline", d.base_mean[i]);
    j.field("z", (d.observed[i] - d.base_mean[i]) / d.noise.sigma[i]);
    if (d.best >= 0) j.field("best", d.cands[d.best].prediction[i]);
    j.end_object();
  }
  j.end_array();
  j.end_object();
  // ranking: the verdict's order (its best candidate; confirmed, then the other refits; admissible
  // first, each by held-out chi2), then the rest by what leads the refits (gap::lead_order)
  std::vector<int> rank(d.cands.size());
  for (std::size_t c = 0; c < rank.size(); ++c) rank[c] = static_cast<int>(c);
  std::sort(rank.begin(), rank.end(), [&](int a, int b) {
    if ((a == d.best) != (b == d.best)) return a == d.best;
    const auto &x = d.cands[a], &y = d.cands[b];
    if (x.refit != y.refit) return x.refit;
    if (x.confirmed != y.confirmed) return x.confirmed;
    if (x.refit && x.admissible != y.admissible) return x.admissible;
    if (x.refit) return x.chi2_test < y.chi2_test;
    return x.lead_rank < y.lead_rank;
  });
  j.key("ranking").begin_array();
  for (int c : rank) {
    const auto& x = d.cands[c];
    j.begin_object();
    j.field("effect", x.cand.name);
    j.field("kind", x.cand.kind);
    j.field("key", x.cand.key);
    j.field("unit", x.cand.unit);
    j.field("baseline", x.cand.baseline);
    j.key("score").begin_object();
    j.field("lm", x.score.lm);
    j.field("p_value", x.score.p_value);
    j.field("lm_without_hold_time", x.score_static.lm);
    j.field("projected", x.score.projected);
    j.field("gain_within_range", x.gain);
    j.field("screen_chi2_drop", x.screen_drop);
    j.field("one_step_magnitude", x.cand.baseline + x.score.step);
    j.field("explained_share", x.score.explained);
    j.field("signature_cosine", x.score.cosine);
    j.end_object();
    j.field("refit", x.refit);
    j.field("confirmed", x.confirmed);
    j.field("admissible", x.admissible);
    if (x.refit) {
      j.key("parameters").begin_object().field("magnitude", x.fitted).end_object();
      j.key("interval").begin_array().value(x.profile.lo).value(x.profile.hi).end_array();
      j.field("explained_share", x.explained_test);
      j.field("heldout_error", x.gap_after);
      j.field("heldout_chi2", x.chi2_test);
      j.field("fit_chi2", x.chi2_train);
      j.field("delta_aic", x.delta_aic);
      j.key("evaluated").begin_array();
      for (const auto& e : x.evaluated) j.value(e.first);
      j.end_array();
      j.key("evaluated_all_seeds").begin_array();
      for (double e : x.all_seeds) j.value(e);
      j.end_array();
      if (x.confirmed && std::isfinite(x.confirmed_at)) j.field("confirmed_at", x.confirmed_at);
      j.key("seed_mean_steps").begin_array();
      for (const auto& m : x.mean_steps) {
        j.begin_object().field("rule", m.rule).field("magnitude", m.magnitude).field("promised_fit_chi2", m.promised_fit_chi2).field("run", m.run);
        if (m.run) j.field("fit_chi2", m.fit_chi2).field("kept", m.kept);
        j.end_object();
      }
      j.end_array();
      if (x.response_model) {
        j.key("response_model").begin_object().field("runs", x.response_runs).field("dof", x.response_dof).field("magnitude_before", x.before_model);
        j.key("window").begin_array().value(x.response_window.first).value(x.response_window.second).end_array();
        j.key("steps").begin_array();
        for (const auto& m : x.leader_steps) {
          j.begin_object().field("magnitude", m.magnitude).field("promised_fit_chi2", m.promised_fit_chi2).field("gain", m.gain).field("run", m.run).field("rule", m.rule);
          if (m.rule == "bracket")
            j.field("model_minimum", m.model_minimum).field("edge", m.edge).field("edge_fit_chi2", m.edge_fit_chi2).field("fit_chi2", m.fit_chi2).field("window", m.window);
          j.end_object();
        }
        j.end_array();
        j.end_object();
      } else if (!x.response_model_not_used.empty()) {
        j.field("response_model_not_used", x.response_model_not_used);
      }
    } else {
      j.key("parameters").begin_object().field("magnitude", x.cand.baseline + x.score.step).end_object();
      j.key("interval").begin_array().end_array();
      j.field("explained_share", x.score.explained);
      j.key("heldout_error").null();
    }
    j.key("runs").begin_array();
    for (const auto& id : x.runs) j.value(id);
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.key("diagnosis").begin_object();
  j.field("effect", d.effect);
  j.field("kind", d.kind);
  j.key("parameters").begin_object();
  if (d.best >= 0 && d.effect != "none" && d.effect != "unexplained") {
    const auto& b = d.cands[d.best];
    j.field("magnitude", b.fitted);
    j.field("unit", b.cand.unit);
    j.field("baseline", b.cand.baseline);
    j.key("interval").begin_array().value(b.profile.lo).value(b.profile.hi).end_array();
  }
  j.end_object();
  j.field("confidence", d.confidence);
  j.field("likelihood_ratio_evidence", d.lr_evidence);
  j.key("indistinguishable_from").begin_array();
  for (const auto& s : d.indistinguishable) j.value(s);
  j.end_array();
  if (d.best >= 0) j.field("best_candidate", d.cands[d.best].cand.name);
  j.end_object();
  const int n_out = static_cast<int>(std::count(d.test.begin(), d.test.end(), true));
  j.key("gap_before").begin_object().field("heldout_rms_z", d.gap_before).field("heldout_chi2", d.x2_test).field("rows", n_out).field("excess_rms_z", gap::excess_rms_z(d.x2_test, n_out)).end_object();
  if (!d.hypotheses.empty()) {
    j.key("hypotheses").begin_array();
    for (const auto& h : d.hypotheses) {
      j.begin_object().field("effect", h.name).field("magnitude", h.magnitude).field("fit_chi2", h.chi2_train);
      j.field("heldout_chi2", h.chi2_test).field("heldout_rms_z", h.gap_after);
      j.field("shrink", shrink_of(d.gap_before, h.gap_after));
      j.field("run_seconds", h.run_seconds);
      j.key("runs").begin_array();
      for (const auto& id : h.runs) j.value(id);
      j.end_array().end_object();
    }
    j.end_array();
  }
  j.key("gap_after").begin_object();
  if (d.best >= 0) {
    const auto& b = d.cands[d.best];
    j.field("effect", b.cand.name);
    j.field("heldout_rms_z", b.gap_after);
    j.field("heldout_chi2", b.chi2_test);
    j.field("shrink", shrink_of(d.gap_before, b.gap_after));
    j.field("excess_rms_z", gap::excess_rms_z(b.chi2_test, n_out));
    j.field("excess_shrink", gap::excess_shrink(d.x2_test, b.chi2_test, n_out));
  }
  j.end_object();
  j.end_object();
  write_atomic(out / "gap.json", j.str() + "\n");
}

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

Settings read_settings(const Args& a, const std::string& default_cap) {
  Settings s;
  s.scenario_path = a.option("--scenario", "");
  if (s.scenario_path.empty()) throw InputError("demlab gap: --scenario BASE.toml is required");
  s.base = scn::load_scenario(s.scenario_path);
  s.base_text = read_file(s.scenario_path);
  s.base_dir = fs::absolute(s.scenario_path).parent_path().string();
  const std::string eff = a.option("--effects", "");
  if (!eff.empty()) {
    std::stringstream ss(eff);
    std::string item;
    const auto& voc = gap::vocabulary();
    while (std::getline(ss, item, ',')) {
      if (std::find(voc.begin(), voc.end() - 2, item) == voc.end() - 2) {
        std::string list;
        for (auto it = voc.begin(); it != voc.end() - 2; ++it) list += (list.empty() ? "" : ", ") + *it;
        throw InputError("demlab gap: --effects: unknown candidate '" + item + "'; known: " + list);
      }
      s.effects.push_back(item);
    }
  }
  const std::string hyp = a.option("--evaluate", "");
  if (!hyp.empty()) {
    std::stringstream ss(hyp);
    std::string item;
    const auto cat = gap::catalogue(s.base);
    while (std::getline(ss, item, ',')) {
      const auto eq = item.find('=');
      const std::string name = item.substr(0, eq);
      const auto c = std::find_if(cat.begin(), cat.end(), [&](const gap::Candidate& x) { return x.name == name; });
      if (eq == std::string::npos || c == cat.end())
        throw InputError("demlab gap: --evaluate '" + item + "': give NAME=VALUE with NAME a candidate this scenario allows (demlab gap --help)");
      char* end = nullptr;
      const std::string v = item.substr(eq + 1);
      const double value = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(value))
        throw InputError("demlab gap: --evaluate '" + item + "': '" + v + "' is not a number");
      if (value < c->lo || value > c->hi)
        throw InputError("demlab gap: --evaluate '" + item + "': outside " + name + "'s range " + std::to_string(c->lo) + " to " + std::to_string(c->hi) + " " + c->unit);
      if (!s.effects.empty() && std::find(s.effects.begin(), s.effects.end(), name) == s.effects.end())
        throw InputError("demlab gap: --evaluate '" + item + "': " + name + " is not among --effects");
      s.hypotheses.push_back({name, value});
    }
  }
  s.holdout_spec = a.option("--holdout", "");
  s.holdout = gap::parse_holdout(s.holdout_spec);
  if (s.holdout_spec.empty()) s.holdout_spec = gap::kDefaultHoldoutSpec;   // parsed as Holdout{}, reported by name
  s.seeds = static_cast<int>(a.integer("--seeds", 3));
  s.leaders = static_cast<int>(a.integer("--leaders", 3));
  // every leader by default: which refit carries over best is not told reliably by seed 0 alone (on the
  // README's example friction 0.344, true 0.341, was left unconfirmed behind polydispersity on its
  // seed-0 held-out chi2, and stiffness was named)
  s.confirm = static_cast<int>(a.integer("--confirm", s.leaders));
  s.mean_steps = static_cast<int>(a.integer("--mean-steps", 1));
  if (s.mean_steps < 0 || s.mean_steps > 5) throw InputError("demlab gap: --mean-steps " + std::to_string(s.mean_steps) + "; allowed 0-5");
  s.leader_steps = static_cast<int>(a.integer("--leader-steps", 2));
  if (s.leader_steps < 0 || s.leader_steps > 5) throw InputError("demlab gap: --leader-steps " + std::to_string(s.leader_steps) + "; allowed 0-5");
  if (s.seeds < 1 || s.seeds > 50) throw InputError("demlab gap: --seeds " + std::to_string(s.seeds) + "; allowed 1-50");
  if (s.leaders < 1 || s.leaders > 20) throw InputError("demlab gap: --leaders " + std::to_string(s.leaders) + "; allowed 1-20");
  if (s.confirm < 1 || s.confirm > s.leaders) throw InputError("demlab gap: --confirm must be 1..--leaders");
  // --max-kPa P | auto | none; `auto` is resolved against the observations (set_auto_cap)
  s.cap_spec = a.option("--max-kPa", default_cap);
  if (s.cap_spec != "auto" && s.cap_spec != "none") {
    const double cap = number_option(a, "--max-kPa", 0.0);
    if (!(cap > 0)) throw InputError("demlab gap: --max-kPa must be > 0 kPa, auto or none");
    set_load_cap(s, cap);
  }
  return s;
}

ExecConfig exec_config(const Args& a, const std::string& self) {
  ExecConfig c;
  c.executor = a.option("--executor", "local");
  if (c.executor != "local" && c.executor != "slurm") throw InputError("demlab gap: --executor '" + c.executor + "'; use local or slurm");
  c.jobs = static_cast<int>(a.integer("--jobs", std::max(1u, std::thread::hardware_concurrency())));
  c.threads = static_cast<int>(a.integer("--threads", std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / c.jobs)));
  c.retries = static_cast<int>(a.integer("--retries", 1));
  c.partition = a.option("--partition", "");
  c.self = self;
  c.job_name = "gap";
  c.figures = false;
  return c;
}

void print_diagnosis(const Diagnosis& d, const fs::path& out) {
  std::printf("demlab gap: baseline chi2 %.1f on %zu rows (p = %.3g; with the largest |z|, p = %.3g); held-out gap %.2f (rms z)\n", d.x2_all,
              d.features.size(), d.p_all, d.p_noise, d.gap_before);
  // the field observations' regions, when there are any: where in the box the baseline misses
  for (const std::string obsname : {"shear_strain", "g2_share"}) {
    std::string regions;
    for (const gap::Region& reg : gap::regions()) {
      std::vector<bool> m(d.features.size());
      int cnt = 0;
      for (std::size_t k = 0; k < d.features.size(); ++k) cnt += (m[k] = d.features[k].observable == obsname && d.features[k].region == reg.name);
      if (!cnt) continue;
      char b[96];
      std::snprintf(b, sizeof b, "%s %s %.2f (%d row%s)", regions.empty() ? "" : ",", reg.name, gap::rms_z(d.observed - d.base_mean, d.noise, m), cnt,
                    cnt == 1 ? "" : "s");
      regions += b;
    }
    if (!regions.empty())
      std::printf("demlab gap: by region of the box (%s, the baseline's rms z):%s\n", obsname == "shear_strain" ? "shear strain" : "G² share of the photoelastic images",
                  regions.c_str());
  }
  std::printf("  %-20s %9s %9s %12s %10s %10s %12s %9s\n", "candidate", "LM", "p", "fitted", "fit chi2", "out chi2", "held-out z", "shrink");
  for (const auto& x : d.cands) {
    if (!x.refit) continue;
    std::printf("  %-20s %9.2f %9.2g %12.4g %10.1f %10.1f %12.2f %8.0f%%%s\n", x.cand.name.c_str(), x.score.lm, x.score.p_value, x.fitted,
                x.chi2_train, x.chi2_test, x.gap_after,
                100.0 * shrink_of(d.gap_before, x.gap_after), x.confirmed ? "" : "  (seed 0 only)");
  }
  for (const auto& h : d.hypotheses)
    std::printf("  %-20s %9s %9s %12.4g %10.1f %10.1f %12.2f %8.0f%%  (--evaluate)\n", h.name.c_str(), "", "", h.magnitude, h.chi2_train,
                h.chi2_test, h.gap_after, 100.0 * shrink_of(d.gap_before, h.gap_after));
  std::printf("demlab gap: diagnosis: %s (%s), confidence %.2f; %s/gap.json, report.html\n", d.effect.c_str(), d.kind.c_str(), d.confidence,
              out.string().c_str());
  if (d.baseline_run_seconds > 0)
    std::printf("demlab gap: cost: %zu runs, %.0f run-s = %.1f baseline runs of %.0f s; %.0f s here\n", d.run_ids.size(), d.run_seconds,
                d.run_seconds / d.baseline_run_seconds, d.baseline_run_seconds, d.wall_s);
}

int gap_report(const fs::path& out) {
  if (run_plot_script({"gap", out.string()}, true) != 0) {
    std::fprintf(stderr, "demlab gap: warning: report.html not drawn (needs python3-matplotlib)\n");
    return 1;
  }
  return 0;
}

// ------------------------------------------------------------------------------------------------
// selftest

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

int cmd_gap_selftest(const Args& a, const std::string& self) {
  Settings st = read_settings(a, "none");
  if (st.cap_spec == "auto")
    throw InputError("demlab gap selftest: --max-kPa auto would give every trial its own runs; give a load in kPa (the trials share their baseline and screening runs)");
  const int trials = static_cast<int>(a.integer("--trials", 10));
  const long seed = a.integer("--seed", 1);
  const double noise = number_option(a, "--noise-mm", 0.03);
  const fs::path out = a.option("--out", "results/gap-selftest");
  const std::string only_spec = a.option("--only", "");
  const fs::path cache_dir = a.option("--cache", (out / "cache").string());
  const bool judge_truth = !a.flag("--no-truth");
  // --fields F1,F2: field observations too, at these fractions of the hidden run's failure load
  const std::string fields_spec = a.option("--fields", "");
  const double field_noise = number_option(a, "--field-noise", 0.05);
  // --hold-course E: each hold's time course too, every reading with an error of E mm
  const bool with_course = a.has("--hold-course");
  const double course_error = number_option(a, "--hold-course", 0.0);
  ExecConfig ec = exec_config(a, self);
  a.reject_unknown();
  std::vector<double> field_fractions;
  {
    std::stringstream ss(fields_spec);
    for (std::string item; std::getline(ss, item, ',');) {
      char* e = nullptr;
      const double f = std::strtod(item.c_str(), &e);
      if (item.empty() || *e != '\0' || !(f > 0 && f <= 1))
        throw InputError("demlab gap selftest: --fields " + fields_spec + ": '" + item + "' is not a fraction 0 < F <= 1 of the failure load");
      field_fractions.push_back(f);
    }
  }
  if (!(field_noise >= 0)) throw InputError("demlab gap selftest: --field-noise must be >= 0 (% strain)");
  if (with_course && (a.option("--hold-course", "").empty() || !(course_error >= 0)))
    throw InputError("demlab gap selftest: --hold-course needs each reading's error in mm, a number >= 0 (e.g. --hold-course 0.005)");
  if (!st.hypotheses.empty())
    throw InputError("demlab gap selftest: --evaluate is not an option of the selftest: it judges every trial's hidden cause at its true magnitude itself (--no-truth skips that)");
  if (trials < 1 || trials > 1000) throw InputError("demlab gap selftest: --trials " + std::to_string(trials) + "; allowed 1-1000");
  // --only I,J,...: run just these trials of the N drawn (the draws do not depend on which are run),
  // so a long selftest can be split over machines or sessions and its trials compared one by one
  std::vector<int> only;
  {
    std::stringstream ss(only_spec);
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const long t = std::strtol(item.c_str(), &end, 10);
      if (item.empty() || *end || t < 0 || t >= trials)
        throw InputError("demlab gap selftest: --only '" + only_spec + "': '" + item + "' is not a trial number 0-" + std::to_string(trials - 1));
      if (std::find(only.begin(), only.end(), static_cast<int>(t)) == only.end()) only.push_back(static_cast<int>(t));
    }
    if (only.empty())
      for (int t = 0; t < trials; ++t) only.push_back(t);
    std::sort(only.begin(), only.end());
  }
  if (!(noise >= 0)) throw InputError("demlab gap selftest: --noise-mm must be >= 0");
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
      // chi2 over every row, or one row far out: the hold row of drag 0.88 (trial 7) alone was z 5.2,
      // while chi2 over all 35 rows gave p = 0.04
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

// `demlab gap fields RUN_DIR --loads P1,P2 [--fringe-kPa F|auto] --out FILE.h5`: field observations
// from a demlab run
int cmd_gap_fields(const Args& a) {
  if (a.positional_count() < 2) throw InputError("demlab gap fields: needs RUN_DIR, a demlab results folder");
  const std::string run = a.positional(1, "RUN_DIR");
  const std::string loads_spec = a.option("--loads", "");
  const std::string out = a.option("--out", "");
  gap::FieldsSpec spec;
  spec.cell_mm = number_option(a, "--cell-mm", 5.0);
  spec.sigma_percent = number_option(a, "--sigma", 0.05);
  const std::string fringe = a.option("--fringe-kPa", "");
  spec.pixel_mm = number_option(a, "--pixel-mm", 0.25);
  a.reject_unknown();
  if (out.empty()) throw InputError("demlab gap fields: --out FILE.h5 is required (an observation folder's fields.h5)");
  spec.photoelastic = !fringe.empty();
  if (!fringe.empty() && fringe != "auto") {
    char* e = nullptr;
    const double f = std::strtod(fringe.c_str(), &e);
    if (*e != '\0' || !(f > 0) || !std::isfinite(f))
      throw InputError("demlab gap fields: --fringe-kPa " + fringe + ": needs the grains' fringe value in kPa (> 0), or auto");
    spec.fringe_kPa = f;
  }
  std::vector<double> loads;
  std::stringstream ss(loads_spec);
  for (std::string item; std::getline(ss, item, ',');) {
    char* e = nullptr;
    const double p = std::strtod(item.c_str(), &e);
    if (item.empty() || *e != '\0' || !(p > 0)) throw InputError("demlab gap fields: --loads " + loads_spec + ": '" + item + "' is not a load in kPa");
    loads.push_back(p);
  }
  gap::write_fields(run, loads, spec, out);
  const auto fields = gap::read_strain_fields(out);
  for (const auto& f : fields) {
    int with = 0;
    for (Eigen::Index i = 0; i < f->strain.size(); ++i) with += std::isfinite(f->strain(i));
    std::printf("demlab gap fields: %s: %s at %.4g kPa, %zu x %zu cells of %.3g mm (%d with a value)", out.c_str(), f->name.c_str(), f->load_kPa,
                f->depth_mm.size(), f->x_mm.size(), f->cell_mm, with);
    for (const gap::Region& r : gap::regions()) {
      int cells = 0;
      const double m = gap::region_mean(f->strain, *f, r, nullptr, &cells);
      if (cells) std::printf("; %s %.3g %%", r.name, m);
    }
    std::printf("\n");
  }
  for (const auto& im : gap::read_photoelastic_images(out)) {
    std::printf("demlab gap fields: %s: photoelastic %s at %.4g kPa, %zu x %zu pixels of %.3g mm, fringe value %.4g kPa; G² shares", out.c_str(),
                im->name.c_str(), im->load_kPa, im->depth_mm.size(), im->x_mm.size(), im->pixel_mm, im->fringe_kPa);
    for (const gap::Region& r : gap::regions()) {
      int px = 0;
      const double sh = gap::g2_share(im->g2, *im, r, nullptr, &px);
      if (px) std::printf("; %s %.3f", r.name, sh);
    }
    std::printf("\n");
  }
  return 0;
}

// `demlab gap observations OBS [--holdout SPEC]`: the rows an observation folder gives the diagnosis,
// read and checked as `demlab gap` reads them, without running anything
int cmd_gap_observations(const Args& a) {
  if (a.positional_count() < 2) throw InputError("demlab gap observations: needs OBS, an observation folder");
  const std::string dir = a.positional(1, "OBS");
  const std::string spec = a.option("--holdout", "last=0.333");
  a.reject_unknown();
  const gap::Observations obs = gap::read_observations(dir);
  for (const auto& w : obs.warnings) std::fprintf(stderr, "demlab gap observations: warning: %s\n", w.c_str());
  const std::vector<gap::Feature> f = gap::make_features(obs, gap::parse_holdout(spec));
  // the steps after the zero (the placement's hold is never compared) with readings
  const auto with_course = obs.curve.course.empty() ? std::ptrdiff_t{0}
                                                    : std::count_if(obs.curve.course.begin() + 1, obs.curve.course.end(),
                                                                    [](const gap::HoldCourse& h) { return !h.time_s.empty(); });
  std::printf("demlab gap observations: %s (%s): %zu load steps (%td with a hold course), %zu field(s), %zu photoelastic image(s), %s; %zu rows, --holdout %s\n",
              dir.c_str(), obs.source.c_str(), obs.curve.load_kPa.size(), with_course, obs.fields.size(), obs.images.size(),
              obs.chains ? "chain statistics" : "no chain statistics", f.size(), spec.c_str());
  std::printf("  %-16s %-22s %10s %12s %10s  %s\n", "observable", "region / statistic", "load kPa", "observed", "sigma_obs", "use");
  for (const auto& x : f) {
    char at[40];
    std::snprintf(at, sizeof at, "at %.4g ms", 1e3 * x.window_s);
    if (x.observable == "course_spread") std::snprintf(at, sizeof at, "on a %.4g ms grid", 1e3 * x.window_s);
    const std::string what = !x.region.empty()                                                          ? x.region
                             : !x.statistic.empty()                                                     ? x.statistic
                             : x.observable == "course_share" || x.observable == "course_spread" ? at
                                                                                                         : "";
    std::printf("  %-16s %-22s %10.4g %12.5g %10.3g  %s\n", x.observable.c_str(), what.c_str(), x.load_kPa, x.observed, x.sigma_obs,
                x.held_out ? "held out" : "fitted");
  }
  return 0;
}

}  // namespace

int cmd_gap(const Args& a) {
  const std::string self = fs::canonical("/proc/self/exe").string();
  if (a.positional_count() > 0) {
    const std::string sub = a.positional(0, "selftest");
    if (sub == "fields") return cmd_gap_fields(a);
    if (sub == "observations") return cmd_gap_observations(a);
    if (sub != "selftest") throw InputError("demlab gap: unknown subcommand '" + sub + "'; use selftest, fields or observations");
    return cmd_gap_selftest(a, self);
  }
  const std::string observed = a.option("--observed", "");
  if (observed.empty()) throw InputError("demlab gap: --observed OBS is required (a folder with load_settlement.csv)");
  Settings st = read_settings(a, "auto");
  const fs::path out = a.option("--out", "results/gap");
  ExecConfig ec = exec_config(a, self);
  const fs::path cache_dir = a.option("--cache", (out / "cache").string());
  a.reject_unknown();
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

}  // namespace demlab::cli
