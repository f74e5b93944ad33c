// The diagnosis of one observation against a response library's emulator (docs/gap-library.md,
// "Decision levels"): for every candidate the likelihood of the observed rows over its magnitude, its
// evidence integrated over the range the library covers (uniform prior), the magnitude's estimate and
// interval; the posterior over `none` and the candidates; and the verdict, decided by the stated
// levels below and nothing else. Pure: no files and no runs.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/gap.hpp"
#include "emulator/emulator.hpp"

namespace demlab::gap::inference {

// The decision levels, fixed before any scoring (docs/gap-library.md).
struct Levels {
  double evidence_ratio = 10;    // Jeffreys' "strong": a candidate is named over `none`, and over a rival, only above it
  double fit_alpha = 1e-3;       // a model whose rows (fitted and held out) lie outside the noise at this level does not explain them
  double edge_fraction = 0.01;   // a best magnitude within this share of the span from its far end is pinned to the range
  double interval = 0.90;        // the magnitude's equal-tailed posterior interval
  int grid = 401;                // magnitudes the likelihood is evaluated at, across each candidate's span
};

// The observation as the statistics see it: its rows, their own variance (measurement and floor), which
// rows are fitted, and its failure interval (the failure_load row is compared as an interval).
struct Observed {
  Eigen::VectorXd y;
  Eigen::VectorXd rest_var;                // sigma_obs^2 + floor^2 per row
  std::vector<bool> fitted;                // the rest are held out
  std::vector<std::string> observable;     // each row's observable (Feature::observable)
  int failure_row = -1;                    // the failure_load row, -1 when there is none
  FailureInterval failure;                 // detected: within [min, max]; not detected: beyond max_load_kPa
  double max_load_kPa = 0;                 // the highest load the observation applied
};

struct CandidateFit {
  std::string name;
  double log_evidence = 0;   // log of the mean likelihood over the span
  double posterior = 0;
  double best = 0, lo = 0, hi = 0;   // the likelihood's maximum and the interval
  double chi2_fit = 0;               // at the best magnitude, on the fitted rows
  double chi2_all = 0, p_all = 1;    // and on every row, the fit test (dof: rows - 1)
  long dof_all = 0;
  double chi2_heldout = 0;
  bool at_edge = false;
  std::vector<double> grid, loglik;  // the profile, for the report
};

struct Result {
  double log_evidence_none = 0, posterior_none = 0;
  double chi2_fit_none = 0, chi2_heldout_none = 0;
  double chi2_all_none = 0, p_all_none = 1;   // the baseline's fit test on every row (dof: rows)
  long n_fit = 0, n_heldout = 0, n_all = 0;
  std::vector<CandidateFit> cands;   // by evidence, highest first
  std::string verdict = "none";      // a candidate's name, "ambiguous", "none" or "unexplained"
  std::vector<std::string> rivals;   // ambiguous: the best and those within the evidence ratio of it
  std::string separating_observable; // ambiguous: the observable whose predictions differ most between the first two
  std::string reason;                // the level that decided, in one sentence
  double gap_before = 0, gap_after = 0;   // held-out excess rms z at the baseline and at the verdict's fit
  double chi2_heldout_after = 0;          // the held-out chi2 at the verdict's fit (the best candidate's, or the baseline's)
};

Result diagnose(const emulator::Emulator& emu, const Observed& obs, const Levels& lv = {});

// One candidate's fit (an index into emu.candidates()): its profile, evidence, magnitude and interval.
CandidateFit fit_candidate(const emulator::Emulator& emu, std::size_t c, const Observed& obs, const Levels& lv = {});

// Whether candidate c at magnitude eta is told from the baseline on these rows 9 times in 10: the
// noise-free observation (the emulator's mean at eta; its failure within half a ladder step `step_kPa`
// of the mean's) gives c a log evidence ratio L over `none` with L - 1.28 sqrt(2 L) >= log K, since a
// noisy observation's log ratio scatters about L with variance about 2 L. The detection limit of a
// direction is the smallest change from the baseline value at which it is.
bool detectable(const emulator::Emulator& emu, std::size_t c, double eta, const Observed& obs, double step_kPa, const Levels& lv = {});

// The log-likelihood of the observed rows (fitted ones when `fitted_only`) under a prediction; the
// Gaussian rows with the packing, emulator and observation's covariance, the failure interval by the
// probability the predicted failure load falls in it. chi2 is the Gaussian part's r^T C^-1 r plus the
// failure row's z^2 (the goodness-of-fit statistic), `rows` the number of rows it counts.
struct Likelihood {
  double loglik = 0, chi2 = 0;
  long rows = 0;
  std::vector<double> chi2_at_scales;   // chi2 at each packing scale the likelihood averages over
  // the fit test's p-value on `dof` degrees of freedom, averaged over the packing scale as the
  // likelihood is (the noise's scale is itself estimated from few seeds)
  double p_value(long dof) const;
};
Likelihood likelihood(const emulator::Prediction& p, const Observed& obs, bool fitted_only, bool held_out_only = false);

}  // namespace demlab::gap::inference
