// The gap diagnosis's driver (docs/gap.md): it runs the DEM cases the statistics of core/ ask for and
// writes what they conclude. The baseline on K packing seeds (the noise), a screening run per
// candidate (sensitivity, score test with friction and stiffness recalibration projected out), 1-D
// refits of the leaders on the fitted rows, confirmation on every seed, the held-out gap before and
// after, and the verdict. Every DEM run is a case folder in the cache (named by a hash of its resolved
// scenario), run by the sweep executors (exec/executor.hpp); a second invocation reuses every finished
// run. The selftest (selftest.hpp) drives the same diagnosis on pseudo-observations. As in
// GrainLearning, this simulation driver is kept apart from the inference in core/, which runs on
// made-up data in tests.
#pragma once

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

#include "exec/executor.hpp"
#include "exec/plot_script.hpp"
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

namespace demlab::gap::driver {

namespace fs = std::filesystem;
using Eigen::VectorXd;
using exec::CaseStatus;
using exec::ExecConfig;
using exec::MoreCases;
using exec::case_status;
using exec::execute_cases;
using exec::run_case_dir;
using exec::run_plot_script;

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
    const auto t_start = std::chrono::steady_clock::now();
    std::size_t done_at_start = std::string::npos;
    // the time left at the pace of the runs finished in this invocation (cached ones took none)
    const auto eta = [&](std::size_t done, std::size_t total) -> std::string {
      const std::size_t fresh = done - std::min(done, done_at_start);
      if (fresh == 0 || done >= total) return "";
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() / static_cast<double>(fresh) *
                       static_cast<double>(total - done);
      char b[48];
      std::snprintf(b, sizeof b, ", about %dh%02dm left", static_cast<int>(s / 3600), static_cast<int>(std::fmod(s, 3600.0) / 60));
      return b;
    };
    auto bar = [&] {
      std::size_t done = 0, running = 0, failed = 0;
      const std::size_t total = seen.size();   // grows as chains ask for more runs
      for (const auto& id : seen) {
        const std::string& st = state_[id].status;
        done += st == "done";
        running += st == "running";
        failed += st == "failed";
      }
      if (done_at_start == std::string::npos) done_at_start = done;
      const int w = 30;
      const int filled = total ? static_cast<int>(w * done / total) : w;
      std::fprintf(stderr, "%s[%s%s] %zu/%zu runs done, %zu running%s%s  %s%s", isatty(2) ? "\r" : "", std::string(filled, '#').c_str(),
                   std::string(w - filled, '.').c_str(), done, total, running, failed ? (", " + std::to_string(failed) + " failed").c_str() : "",
                   eta(done, total).c_str(), phase.c_str(), isatty(2) ? "   " : "\n");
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

// The case text of one run: the base scenario with `ov` applied and packing seed `seed_index`; the
// load cap applied unless `capped` is false (the baseline's seeds run to their own failure).
std::string seeded(const Settings& s, const std::vector<std::pair<std::string, std::string>>& ov, int seed_index, bool capped = true);
VectorXd mean_of(const std::vector<VectorXd>& v);
// 1 - after / before: how far a gap shrinks (0 when there was none before)
double shrink_of(double before, double after);
double median_of(std::vector<double> v);
// The whole diagnosis of `obs` against the baseline `st`, running what it needs through `cache`.
Diagnosis diagnose(const Settings& st, const gap::Observations& obs, RunCache& cache);
void write_predictions_csv(const fs::path& out, const Diagnosis& d);
void write_gap_json(const fs::path& out, const Settings& st, const gap::Observations& obs, const Diagnosis& d);
// --max-kPa P: the candidates' runs stop at P (the baseline's do not)
void set_load_cap(Settings& s, double cap);
// --max-kPa auto: 1.25 x the highest load the observations speak of
void set_auto_cap(Settings& s, const gap::Observations& obs);
void print_diagnosis(const Diagnosis& d, const fs::path& out);
// report.html and the figures of a diagnosis folder (scripts/plot/demlab_plot.py); its exit status
int gap_report(const fs::path& out);

// `demlab gap`: reads the observation folder, diagnoses it, writes gap.json, predictions.csv,
// noise.csv and report.html into `out`, and prints the verdict.
int run_diagnosis(Settings st, const std::string& observed, const fs::path& out, const ExecConfig& ec, const fs::path& cache_dir);

// `demlab gap fields`: field observations of a results folder at `loads`, written to `out`, then summarised.
int write_field_observations(const std::string& run, const std::vector<double>& loads, const gap::FieldsSpec& spec, const std::string& out);
// `demlab gap observations`: the rows an observation folder gives the diagnosis, printed
int print_observation_rows(const std::string& dir, const std::string& holdout_spec);

}  // namespace demlab::gap::driver
