// The sim-to-real gap diagnosis, free of processes and files of runs: observations, the observable
// vector a run is compared on, the noise model, the candidate catalogue, and the statistics of
// docs/gap.md (score test with recalibration projected out, 1-D refits, held-out gap, the verdict).
// The orchestration (running the DEM cases, caching them, the report) is gap/driver/.
#pragma once

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace demlab::scn {
struct Scenario;
}

namespace demlab::gap {

struct StrainField;       // core/fields.hpp
struct ChainStatistics;   // core/fields.hpp
struct PhotoelasticImage; // core/photoelastic.hpp

// ---------------------------------------------------------------------------------------------
// Observations and runs

// One load step's hold as a time course: readings of how far the footing has gone down since the step
// began [mm], at times since it began [s] (increasing). A lab's displacement transducer logged over the
// hold gives it; a demlab run records one reading per hold chunk (results.h5, /hold_course).
struct HoldCourse {
  std::vector<double> time_s, drop_mm;
};

// The share of a hold's final drop (its last reading) that it had reached at time t [s]: the readings
// interpolated linearly from (0 s, 0 mm), 1 at and after the last reading (the hold was at rest). NaN
// when the course has no readings or its final drop is not positive.
double course_share_at(const HoldCourse& h, double t_s);

// The spread of a hold course in time: t75 / t25, the times at which it reaches three quarters and one
// quarter of its final drop, read on a grid of `grid_s` (course_share_at at its multiples, linear between
// them and from (0 s, 0)). Read on one grid, an observation and a run with finer readings of its own
// are compared at one resolution. It does not depend on how fast the course is, only on its shape: an
// exponential approach to rest read finely gives ln 4 / ln(4/3) = 4.82 whatever its time constant, a
// course with a long tail (a bed that keeps creeping) more. NaN when the course has no readings, its
// final drop is not positive, or grid_s <= 0.
double course_spread_of(const HoldCourse& h, double grid_s);

struct Curve {
  std::vector<double> load_kPa;
  std::vector<double> settlement_mm;   // from the first listed load (the paper's zero)
  std::vector<double> sigma_mm;        // measurement sigma per point, empty when not given
  // How long each load step was held before the hold rule was met [s] (the time the settlement took to
  // come to rest; the first entry, the zero's, is unused). Column hold_s of an observation, or for a
  // demlab results folder the steps of its sim_time_s. Empty when not given.
  std::vector<double> hold_s;
  double hold_resolution_s = 0;        // a demlab run's hold chunk [s] (sim_time_s / chunks); 0 if unknown
  // Whether each step's hold came to rest (column converged, 0/1, of a demlab results folder); empty
  // when not given (every step counts as at rest).
  std::vector<char> at_rest;
  // How far the footing went down in the first `first_chunk_s` seconds of each step's hold [mm] (column
  // first_chunk_mm; the first entry, the zero's, is unused), and that window [s]: column first_chunk_s
  // of an observation, or for a demlab results folder its hold chunk (hold_resolution_s). Empty / 0
  // when not given.
  std::vector<double> first_chunk_mm;
  double first_chunk_s = 0;
  // Each step's hold course (one per entry of load_kPa; a step without readings has an empty one), and
  // the base window of its course-share rows [s]: first_chunk_s when given, else the median time of the
  // steps' first readings. An observation's hold_course.csv (columns load_kPa, time_s, drop_mm; one
  // row per reading) or a demlab results folder's /hold_course. Empty / 0 when not given.
  std::vector<HoldCourse> course;
  double course_base_s = 0;
};

struct FailureInterval {
  bool known = false;                  // an interval was given / the run reports on failure
  bool detected = false;               // failure happened within the loads applied
  double min_kPa = 0, max_kPa = 0;     // between these loads (when detected)
};

struct Observations {
  std::string path;                    // the folder
  std::string source;                  // "observations" | "demlab run"
  Curve curve;
  FailureInterval failure;
  // Field observations (fields.h5 in the folder, when there is one): each gives a row per region of the
  // box with enough cells (core/fields.hpp)
  std::vector<std::shared_ptr<const StrainField>> fields;
  std::shared_ptr<const ChainStatistics> chains;   // fields.h5's /chains: a row per statistic and load
  std::vector<std::shared_ptr<const PhotoelasticImage>> images;   // fields.h5's /photoelastic: a row per region
  // What looks wrong but is not an error, one sentence each naming the file and line: the CLI prints
  // them and gap.json keeps them (observed_warnings)
  std::vector<std::string> warnings;
};

// Reads an observation folder: load_settlement.csv with columns load_kPa, settlement_mm[, sigma_mm]
// (any order, other columns ignored), and the failure interval from failure.json
// ({"failure_kPa_min": a, "failure_kPa_max": b}, or {"failure": "none", "max_load_kPa": c}) or, for a
// demlab results folder, from summary.json; and field observations from fields.h5 when the folder has
// one. InputError naming the file, line and column otherwise.
Observations read_observations(const std::string& dir);

// The steps of a curve without `converged` whose settlement jumps like a plunge: an increment above
// max(1 mm, 10 x the median increment). An independent code's curve often ends with its failing step
// (the LIGGGHTS reference case a: +8.6 mm at 61.8 kPa after steps of about 0.1 mm), which would be
// compared as a settlement at rest. Indices into the curve; empty when `at_rest` is given.
std::vector<std::size_t> plunge_steps(const Curve& c);

// A finished demlab run (a results folder): its curve and failure.
struct RunResult {
  std::string dir;                     // the results folder, for messages
  Curve curve;
  FailureInterval failure;
  double last_load_kPa = 0;
  double wall_time_s = 0;
};
RunResult read_run(const std::string& dir);
// The columns of a results folder's load_settlement.csv that the diagnosis reads (load_kPa, settlement_mm,
// converged, chunks, sim_time_s, first_chunk_mm) and that the one in `dir` lacks, comma-separated; ""
// when it has them all. A run written by an older demlab lacks some: the run cache redoes it.
std::string missing_run_columns(const std::string& dir);

// ---------------------------------------------------------------------------------------------
// The observable vector

struct Feature {
  std::string observable;   // "settlement" [mm] | "hold_time" [s] | "early_share" [1] | "course_share" [1] | "course_spread" [1] | "failure_load" [kPa] | "shear_strain" [%] | "g2_share" [1] | "chain_statistic" [its own]
  double load_kPa = 0;      // settlement: the load; hold_time, early_share, course_share, course_spread: the group's last load; failure_load: the interval's midpoint
  double load_from_kPa = 0; // hold_time, early_share, course_share, course_spread: the group's first load
  std::vector<double> step_loads_kPa;   // hold_time, early_share, course_share, course_spread: the loads of the steps it is taken over
  std::vector<double> step_values;      // and the observed value at each of them (its interquartile mean is `observed`)
  double window_s = 0;                  // early_share: the observations' first window [s]; course_share: the time its share is read at [s];
                                        // course_spread: the grid its courses are read on [s] (the base window)
  std::string region;                   // shear_strain, g2_share: the region of the box (fields.hpp regions())
  std::shared_ptr<const StrainField> field;   // shear_strain: the field observation it is a region mean of
  std::shared_ptr<const PhotoelasticImage> image;   // g2_share: the photoelastic image it is a region's share of
  std::string statistic;                // chain_statistic: its name (fields.hpp chain_statistic_names())
  std::string stage;        // "elastic" | "approach" | "failure"
  bool held_out = false;
  double observed = 0;
  double sigma_obs = 0;     // measurement sigma (0 when not given)
};

// The features: the settlement at every observed load step after the first whose hold came to rest (a
// step marked converged = 0 is the collapse the test stopped on: its settlement is where the stop rule
// fired, and the failure load row carries it); when the observations give
// hold times, one hold-time row for the fitted and one for the held-out steps up to the observed failure
// (each of at least 3 steps), the interquartile mean of their holds, which a single collapse does not
// move; when the observations give each hold's first-window drop (first_chunk_mm), one early-share row
// for the fitted and one for the held-out steps up to the observed failure (each of at least 3 steps):
// the interquartile mean over their steps of the share of a step's settlement that came in that first
// window, over the steps whose settlement increment is at least 0.02 mm and twice its measurement
// sigma (below that the share is noise); when the observations give hold courses (hold_course.csv),
// course-share rows at 2, 4 and 8 times the course's base window W (course_base_s), again one for the
// fitted and one for the held-out steps at each: the interquartile mean over the same steps of the
// share of the step's final drop reached by then (course_share_at), which follows the tail of the
// settlement where a viscous liquid slows it, long after the first window (a dry bed is at 0.98 of
// its drop after 4 chunks of the reduced box, one under 0.88 Pa s at 0.68); with them, course-spread
// rows, one for the fitted and one for the held-out steps: the interquartile mean over the same steps of
// course_spread_of on the grid of W, the course's shape whatever its pace (a viscous liquid's approach
// to rest and a bed that keeps creeping can reach the same shares at 2, 4 and 8 windows: the reduced
// box under 0.88 Pa s spreads 6.9-7.6, with CDT rolling resistance 10-15, dry 3.4-3.8); the failure load
// when an interval is known; and for every field observation, one shear_strain row per region of the box with at least 3 observed cells (the
// cells' mean; held out when its load is among the held-out steps' or above); for every photoelastic
// image, one g2_share row per region with at least 3 pixels (the share of the image's G² in it; held
// out by the same rule); and a chain_statistic row per statistic and load of fields.h5's /chains (held
// out by the same rule).
//
// Which features the fit does not see. Default: the last third of the observed load steps ("last=0.333";
// the failure load is fitted, since some effects show nowhere else). Items: last=F (fraction of the load steps), above=P (kPa),
// an observable name (settlement, hold_time, early_share, course_share, course_spread, failure_load, shear_strain, g2_share, chain_statistic), or none.
struct Holdout {
  double last_fraction = 1.0 / 3.0;
  double above_kPa = -1;               // < 0: unused
  std::vector<std::string> observables;  // none by default: the failure load is fitted
};
Holdout parse_holdout(const std::string& spec);   // InputError on a bad item; "" gives Holdout{}
inline constexpr const char* kDefaultHoldoutSpec = "last=0.333";   // how Holdout{} is reported

std::vector<Feature> make_features(const Observations& obs, const Holdout& h);

// The value of every feature for one run: settlement interpolated at the feature's load and measured
// from the run's settlement at the first observed load; beyond the run's last load its last settlement
// (the run stopped at failure); failure load = the midpoint of its interval, or its last load when it
// did not fail (censored); hold time = the interquartile mean of the run's holds at the row's loads,
// its failing step left out (its last 3 holds when it failed before them); early share = the
// interquartile mean of the run's shares at the row's step loads (the steps whose increment is
// positive and whose hold came to rest; its last 3 such steps when it failed before them); course
// share = the same over course_share_at of the run's own courses at the row's time (its readings are
// at its own chunk ends, so a candidate with a shorter time step is read at the same time); course
// spread = the same over course_spread_of on the row's grid. InputError
// when the observations have hold times, first-window drops or hold courses and the run has none, or when the
// run's hold chunk is not within a factor of 2 of the observations' window (the run's own chunk is
// used: a stiffer candidate's shorter time step shortens it).
Eigen::VectorXd predict(const std::vector<Feature>& f, const RunResult& run, double first_load_kPa);
// The failure-load rows of `y` (predicted from `run`) as a run capped at `cap_kPa` would report them: a
// failure beyond the last ladder load at or below the cap is not seen, and the run counts as failing
// at that load (the capped runs' own rule). So an uncapped baseline, whose spread between seeds sets
// the noise, compares with capped candidates on the same footing. No change when cap_kPa <= 0.
void censor_at(Eigen::VectorXd& y, const std::vector<Feature>& f, const RunResult& run, double cap_kPa);

// The noise: sigma^2 = sigma_obs^2 + sigma_seed^2 + sigma_floor^2 (sigma_obs of a hold-time row is the
// standard error of the observation's interquartile mean, interquartile_mean_se), with sigma_seed the spread of the
// baseline over packing seeds (for a settlement, the largest over the settlement rows within 2 load
// steps: collapses come at random loads) and the floor 0.02 mm + 1 % of the observed settlement, or
// half a ladder step for the failure load, or for a hold time half the model's hold chunk and 5 % of
// the observed hold, or 0.02 for an early share (sigma_obs of an early-share row is the standard
// error of the observation's interquartile mean of its steps' shares).
Eigen::VectorXd noise_sigma(const std::vector<Feature>& f, const std::vector<Eigen::VectorXd>& seed_runs,
                            double ladder_step_kPa, double hold_resolution_s = 0);

// The noise of the observable vector as a covariance. `sigma` is each row's marginal standard deviation,
// `cov` the covariance (n x n; empty: the rows are independent, cov = diag(sigma^2)). Built from a
// sigma vector, it is the independent model, so every statistic below takes either.
struct Noise {
  Eigen::VectorXd sigma;
  Eigen::MatrixXd cov;
  Noise() = default;
  Noise(Eigen::VectorXd s) : sigma(std::move(s)) {}   // NOLINT(google-explicit-constructor): independent rows
  Noise(Eigen::VectorXd s, Eigen::MatrixXd c) : sigma(std::move(s)), cov(std::move(c)) {}
  Eigen::Index size() const { return sigma.size(); }
  Eigen::MatrixXd covariance() const { return cov.size() ? cov : Eigen::MatrixXd(sigma.cwiseAbs2().asDiagonal()); }
};

// The noise_sigma model with the settlement rows correlated as an accumulated settlement is (docs/gap.md,
// Method step 3): a packing's settlement at a load is the sum of its settlement increments up to it,
// and between packings those increments are nearly independent (over 12 packings of the reduced box,
// the increments of 18 steps to 32 kPa correlate by 0.01 on average; the settlements themselves by up
// to 0.99 between neighbouring loads). So half the seeds' variance of a settlement row is a random walk
// in the load, V (the running sum of the seeds' variance of each increment, averaged over +-5 steps),
// whose covariance between two rows is V at the lower load; the other half is noise_sigma's pooled
// variance, independent between rows (a collapse is a jump, which a Gaussian walk makes a very
// unlikely increment). A packing that settles less early on then counts about once, not at every load
// after. The measurement sigma and the floor stay independent between rows, and hold-time and
// failure-load rows independent of all others; except that the early-share, course-share and
// course-spread rows of one group of steps (the fitted, or the held-out) are averages over the same
// steps: their variance without the floors is correlated as their observed values are from step to
// step (Pearson's r over the steps they share, at least 5), so one hold course counts once and not
// once per row (shares of one hold course at 2, 4 and 8 windows are nearly the same average: measured
// correlations 0.87-0.97 from step to step, docs/gap-log.md).
Noise noise_model(const std::vector<Feature>& f, const std::vector<Eigen::VectorXd>& seed_runs, double ladder_step_kPa,
                  double hold_resolution_s = 0);

// The noise of a seed-mean picture (seed_mean_picture): `noise` with, added to its diagonal, the spread
// between the packings of their response to a candidate, the sample variance over the seeds of
// moved_k - baseline_k (the same seed's run with and without the candidate), pooled over the settlement
// rows as the seeds' own variance is. Away from the magnitudes run on every seed the picture is seed 0's
// response, and seed 0's response departs from the mean's by about that much: a packing settles under
// a fluid by an amount of its own that hardly depends on the viscosity, so without this spread seed 0's
// settlement rows outweigh the hold times that carry the viscosity (a measured case: docs/gap-log.md).
Noise with_response_spread(const Noise& noise, const std::vector<Feature>& f, const std::vector<Eigen::VectorXd>& baseline,
                           const std::vector<Eigen::VectorXd>& moved);

// The interquartile mean: the mean of the values between the 25th and 75th percentiles (the median of
// 1-3 values). NaN for none.
double interquartile_mean(std::vector<double> v);
// Its standard error from the values' own scatter (Tukey-McLaughlin: the winsorized standard deviation
// over (1 - 2g) sqrt(n), g the fraction trimmed at each end; for 2-3 values the median's, 1.2533 s /
// sqrt(n)); 0 for fewer than 2. A hold-time row's measurement sigma.
double interquartile_mean_se(std::vector<double> v);

// ---------------------------------------------------------------------------------------------
// Candidates

struct Candidate {
  std::string name;          // the vocabulary of gap.json: rolling_resistance, buoyancy, ...
  std::string kind;          // "effect" | "parameter"
  std::string unit;
  std::string key;           // the scenario key(s) it sets, for the report
  double baseline = 0;       // its value in the base scenario (0 for an absent effect)
  double lo = 0, hi = 0;     // the range a fit may use
  double screen = 0;         // the magnitude of the screening run
  double trial_lo = 0, trial_hi = 0;  // the selftest's draw range
  // scenario overrides (key, TOML literal) that set the magnitude
  std::function<std::vector<std::pair<std::string, std::string>>(double)> overrides;
};

// A magnitude as a TOML float literal for a scenario override ("0.59", "1.0", "2.197e+07").
std::string toml_float(double v);

// Every candidate the base scenario allows (polydispersity needs lattice grains). Names in order:
// rolling_resistance, buoyancy, fluid_drag, adhesion, viscoelastic_creep, polydispersity, loading_rate,
// friction, wall_friction, stiffness, restitution.
std::vector<Candidate> catalogue(const scn::Scenario& base);
const std::vector<std::string>& vocabulary();   // the above plus "none" and "unexplained"

// ---------------------------------------------------------------------------------------------
// Statistics

// r^T C_m^-1 r over the rows in `mask`, C_m the noise covariance restricted to them (1/sigma^2 weights when
// the rows are independent).
double chi2(const Eigen::VectorXd& r, const Noise& noise, const std::vector<bool>& mask);
// The weight matrix of that chi2: C_m^-1 in the masked rows and columns, zero elsewhere; throws
// std::invalid_argument when C_m is not positive definite.
Eigen::MatrixXd weight_matrix(const Noise& noise, const std::vector<bool>& mask);
// sqrt(chi2 / rows): the rms of the whitened residual.
double rms_z(const Eigen::VectorXd& r, const Noise& noise, const std::vector<bool>& mask);
// Upper tail of the chi-square distribution with k degrees of freedom.
double chi2_sf(double x, int k);
// The p-value of "r is noise of this model" from two tests, Bonferroni-combined: chi2 over all rows
// (a gap spread over many rows) and the largest marginal |z| = |r_k| / sigma_k against its n rows (a
// gap in one or two rows, such as the hold time, that chi2 over 35 rows dilutes):
// min(1, 2 min(p_chi2, min(1, n P(|Z| > max|z|)))).
double noise_p_value(const Eigen::VectorXd& r, const Noise& noise);

// The score test of one candidate (science.md 6.3) on the rows in `mask`: residual r, its sensitivity
// s (per unit of magnitude), and the recalibration directions S_theta projected out first.
struct Score {
  double lm = 0;             // g^2 / I, chi-square(1) when the candidate is absent
  double p_value = 1;
  double step = 0;           // one-step magnitude change g / I
  double explained = 0;      // lm / X^2 of the residual
  double cosine = 0;         // of the projected signature with the residual (weighted)
  Eigen::VectorXd signature; // the projected sensitivity
  bool projected = false;    // false when the fitted rows are too few to project the recalibration out
};
Score score_test(const Eigen::VectorXd& r, const Eigen::VectorXd& s, const Eigen::MatrixXd& s_theta,
                 const Noise& noise, const std::vector<bool>& mask);

// The chi2 reduction the score's linear model reaches within a candidate's range [lo, hi] from its
// baseline: lm when the one-step magnitude lies inside the range, lm t (2 - t) when the range cuts
// the step to the fraction t, and 0 when the step points out of the range (a candidate at its lower
// bound cannot lower the magnitude). So a score whose linear estimate no magnitude can reach does not
// lead the refits.
double gain_within_range(const Score& s, double baseline, double lo, double hi);

// Which candidates lead the refits: by the score's reachable gain (gain_within_range), ties broken by
// screen_drop, the fitted-row chi2 at the baseline minus at the screening run (same seed, nothing
// projected out). Ties arise on one fitted row, where every candidate's linear model fits it exactly
// (the paper's experiment): then the candidates whose screening run already moved that row towards
// the observation lead, ahead of those whose linear model extrapolates to the other side. Returns the
// candidates' indices, leaders first.
std::vector<int> lead_order(const std::vector<double>& gain, const std::vector<double>& screen_drop);

// Weighted cosine between two signatures.
double signature_cosine(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Noise& noise,
                        const std::vector<bool>& mask);

// A 1-D fit from evaluated magnitudes: y(eta) is interpolated linearly between the evaluated points
// (and held at the end values outside them); chi2 on `mask` is minimised on a fine grid over [lo, hi].
struct Profile {
  double best = 0, chi2_min = 0;
  double lo = 0, hi = 0;           // the chi2 <= chi2_min + max(1, chi2_min/dof) interval
  std::vector<double> grid, chi2;  // the profile, for the report
};
Profile fit_profile(const std::vector<std::pair<double, Eigen::VectorXd>>& evaluated, const Eigen::VectorXd& observed,
                    const Noise& noise, const std::vector<bool>& mask, double lo, double hi);
Eigen::VectorXd interpolate(const std::vector<std::pair<double, Eigen::VectorXd>>& evaluated, double eta);
// Whether `eta` is one of the evaluated magnitudes (to rounding: 1e-12 relative).
bool has_magnitude(const std::vector<std::pair<double, Eigen::VectorXd>>& evaluated, double eta);

// The held-out gap above the noise: sqrt(max(0, chi2/n - 1)), 0 for a model that is right (whose rms z
// is 1). The rms z shrink of a gap already near the noise cannot reach 60 % (1 - 1/1.59 = 37 %).
double excess_rms_z(double chi2, long n);
// 1 - excess after / excess before on n rows; NaN (undefined, JSON null) when there was no excess
// before: a gap within the noise has nothing above it to shrink.
double excess_shrink(double chi2_before, double chi2_after, long n);

// The seed-mean picture of a 1-D search made on seed 0 (docs/gap.md, Method step 8). `seed0` holds the
// seed-0 runs of the search, `mean` the seed means at the magnitudes run on every seed (the baseline and
// the confirmation), whose seed-0 runs must be in `seed0`. At each seed-0 magnitude the picture is that
// run moved by the seed-mean-minus-seed-0 difference, interpolated linearly in the magnitude between
// the magnitudes run on every seed and held at the ends; at those magnitudes it is the seed mean itself.
// So a seed whose response to the candidate differs from the mean's (a steeper or flatter sensitivity)
// no longer decides the magnitude by itself: the seed mean's own slope between the baseline and the
// confirmation corrects it.
std::vector<std::pair<double, Eigen::VectorXd>> seed_mean_picture(const std::vector<std::pair<double, Eigen::VectorXd>>& seed0,
                                                                  const std::vector<std::pair<double, Eigen::VectorXd>>& mean);

// Where a leader is confirmed on every seed: at its fitted magnitude, or, when its seed-0 search came back
// to within 2 % of the range of its baseline, at the screen's one-step magnitude baseline + step (the
// screening magnitude when that step is not finite, leaves [lo, hi] or is itself that close to the
// baseline), so that the seed mean, not seed 0 alone, judges the candidate.
double confirmation_magnitude(double fitted, double baseline, double step, double lo, double hi, double screen);

// The next magnitude for the seed mean: the minimum of the chi2 profile over the picture on `mask`;
// when that is an end of the picture and the range goes on, one Gauss-Newton step on the slope of the
// end segment, at most as far again from `baseline` as that end (the range's own ends bound it).
double seed_mean_step(const std::vector<std::pair<double, Eigen::VectorXd>>& picture, const Eigen::VectorXd& observed,
                      const Noise& noise, const std::vector<bool>& mask, double lo, double hi, double baseline);

// The half-width of a one-magnitude interval from the linear model: 1 / sqrt(s^T W s) on the rows in
// `mask` (W the noise's weight matrix there, s the sensitivity per unit of magnitude), scaled by
// sqrt(max(1, chi2_min / dof)) as the profile's threshold is. Infinite when s carries no information.
// The profile of fit_profile interpolates between single runs, whose chaotic run-to-run scatter makes
// it jagged: its interval can be far narrower than the noise allows, while this one follows from the
// noise and the sensitivity alone (the Fisher information of a linear model).
double linear_half_width(const Eigen::VectorXd& s, const Noise& noise, const std::vector<bool>& mask, double chi2_min, long dof);

// Which of several one-magnitude fits fit their rows about as well as the best one: the likelihood
// ratio at p = 0.001, (chi2 - min chi2) / c <= 10.83, with c = max(1, min chi2 / dof) scaling for
// scatter the sigmas underrate (quasi-likelihood). `dof` is the rows fitted minus one.
std::vector<bool> fits_about_as_well(const std::vector<double>& chi2_fit, long dof);

// Whether two held-out chi2 cannot be told apart: within max(2, 10 % of the lower), the resolution at
// which the verdict lists candidates as indistinguishable.
bool heldout_tie(double a, double b);

// The verdict's order of candidates given their fitted-row and held-out chi2 and which are admissible
// (fits_about_as_well): the admissible ones first, each group by held-out chi2, except that the first
// place goes to the admissible candidate with the lowest fitted-row chi2 among those whose held-out chi2
// ties with the lowest (heldout_tie). The held-out rows, a third of the steps, choose when they can;
// when they cannot, the fitted rows are the remaining evidence: two held-out chi2 within the tie
// level say nothing about which of the two is right, the fitted rows still may.
std::vector<std::size_t> verdict_order(const std::vector<double>& chi2_fit, const std::vector<double>& chi2_heldout,
                                       const std::vector<bool>& admissible);

// The next magnitude to run in a 1-D search once the profile's minimum sits on a run already made:
// from chi2 at the evaluated magnitudes, the vertex of the parabola through the lowest point and its
// two neighbours (Brent's parabolic step), or, when that vertex lies outside their bracket or within
// `tol` of a run, the midpoint of the wider half of the bracket. NaN when the lowest point is an end
// point (the profile, not this step, decides whether to step outwards: its minimum lies inside the
// evaluated range, and a step outwards once took friction 0.364 to 0.303, fitted-row chi2 15.3 -> 6.4
// on seed 0 with the held-out chi2 12 -> 474, against a true 0.341) or its bracket is narrower than
// 2 tol: there is nothing left to refine inside the bracket.
double refine_step(std::vector<std::pair<double, double>> chi2_at, double tol);

// A candidate's own evidence against the baseline: its fitted-row chi2 below the baseline's by more than
// 10.83 (the likelihood ratio of one magnitude at p = 0.001), scaled by max(1, its chi2 / dof) as
// fits_about_as_well scales, and its held-out chi2 lower by at least 4.
bool own_evidence(double fit_base, double fit, long dof, double heldout_base, double heldout);

// Whether the best candidate explains a gap outside the noise: the held-out rows must confirm it when
// they can, i.e. when they reject the baseline (chi2 p <= 0.01 on their n_heldout rows): its held-out
// chi2 lower by at least 4 and either a shrink of at least 0.5 or its own held-out chi2 within noise.
// Held-out rows that the baseline already predicts within noise cannot confirm anything; then they
// need only not contradict (the candidate's held-out chi2 within noise too) a candidate that either
// lowers them by 4 or whose fitted rows are decisive by themselves (the likelihood ratio of
// own_evidence). An observation that fails far above the baseline's packings has held-out rows beyond
// the baseline's failure that compare the packings' last settlements at rest, whose spread fits
// anything: demanding a held-out drop there would turn a cause its fitted rows show plainly into `none`.
bool explains_gap(double fit_base, double fit, long dof, double heldout_base, double heldout, int n_heldout, double shrink);

// A line search on the magnitudes run on every seed, from their seed means (magnitude, mean): when the
// lowest fitted-row chi2 is bracketed, the minimum of the profile through the seed means between its
// two neighbours (fit_profile: the mean interpolated linearly in the magnitude), promising that chi2;
// when it is an end, a step outwards as far again as its neighbour (clamped to [lo, hi]), promising
// half the drop that the line through those two points' chi2 would give. NaN (and no promise) when the
// step would land within `tol` of a magnitude already run. Used by the seed-mean steps after the first
// (--mean-steps >= 2), where the picture's seed-0 runs no longer reach: on the README's example friction
// 0.410 and 0.59 fit with chi2 32.7 and 72.5, and the true 0.341, never run on seed 0, with 8.9. (A
// parabola through the three chi2 values put its vertex at 0.45 there: 0.23 fits far worse, and chi2
// is no parabola in the magnitude when the response bends.)
struct LineStep {
  double eta = std::numeric_limits<double>::quiet_NaN();
  double promise = std::numeric_limits<double>::quiet_NaN();
};
LineStep line_search_step(const std::vector<std::pair<double, Eigen::VectorXd>>& means, const Eigen::VectorXd& observed, const Noise& noise,
                          const std::vector<bool>& mask, double lo, double hi, double tol);

// The leader's response model (docs/gap.md, Method step 9): every run of one candidate and the
// baseline's, pooled. Row k of a run at magnitude eta on packing seed s is a_sk + b_k t + e, with
// t = (eta - center) / scale, a_sk one offset per seed and per row, b_k one slope per row shared by the
// seeds, fitted by least squares. So the seed mean's response is a line through all the runs rather
// than an interpolation between single ones, so one packing's chaotic departure at one magnitude
// cannot decide where the search stops.
struct ResponseRun {
  double eta = 0;
  int seed = 0;   // the packing seed's index, 0 .. seeds - 1
  Eigen::VectorXd rows;
};
struct ResponseModel {
  int seeds = 0, runs = 0, dof = 0;   // dof: runs - seeds - 1
  double center = 0, scale = 1;
  Eigen::MatrixXd coef;               // (seeds + 1) x rows: the seeds' offsets, then the slope (per unit t)
  Eigen::VectorXd resid_var;          // per row, the residual variance about the line (0 when dof < 1)
  Eigen::MatrixXd xtx_inv;            // (X^T X)^-1 of the design
  std::vector<double> magnitudes;     // the distinct magnitudes fitted, ascending
  // the seed mean at eta (the mean of the seeds' offsets plus the slope)
  Eigen::VectorXd predict(double eta) const;
  // the noise of observed - predict(eta): `base` plus the prediction's own variance, resid_var times the
  // leverage of the seed mean at eta, on the diagonal
  Noise noise_at(const Noise& base, double eta) const;
};
// Throws std::invalid_argument when the runs do not pin the line down: fewer than two distinct
// magnitudes, a seed index outside 0 .. seeds - 1 or a seed with no run, rows of differing length.
ResponseModel fit_response(const std::vector<ResponseRun>& runs, int seeds, double center, double scale);
// The chi2 profile of the model's seed mean on `mask` over [a, b], with the prediction's variance in
// the noise at every magnitude; the interval as fit_profile's (chi2 <= min + max(1, min / dof)).
Profile response_profile(const ResponseModel& m, const Eigen::VectorXd& observed, const Noise& noise, const std::vector<bool>& mask,
                         double a, double b);

// The window of the leader's response model around `at` (docs/gap.md, Method step 9): the magnitudes
// run on every seed next to the one nearest `at`, on either side ([that one, its neighbour] at either
// end). Throws std::invalid_argument for no magnitudes.
std::pair<double, double> window_around(std::vector<double> at_every_seed, double at);

// The bracket of the leader's magnitude (docs/gap.md, Method step 9): `at_every_seed` are the
// magnitudes run on every packing seed (the baseline's included), `minimum` the response model's
// minimum. When the magnitude run on every seed nearest the minimum (the edge) is the outermost on the
// side away from the baseline and the minimum lies at or beyond it, no run bounds the minimum on that
// side: `step` is one step past the edge, as far again as the edge's neighbour on the baseline's side
// (`inner`), clipped to [lo, hi]. `step` is NaN when the minimum is bracketed (a run beyond the edge, or
// the minimum more than `tol` inside it), the edge is the baseline, or the range leaves no room (within
// `tol` of the limit).
struct Bracket {
  double step = std::numeric_limits<double>::quiet_NaN();
  double edge = std::numeric_limits<double>::quiet_NaN();
  double inner = std::numeric_limits<double>::quiet_NaN();
  bool made() const { return std::isfinite(step); }
};
Bracket bracket_step(const std::vector<double>& at_every_seed, double minimum, double baseline, double lo, double hi, double tol);

}  // namespace demlab::gap
