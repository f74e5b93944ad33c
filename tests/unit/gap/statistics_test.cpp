// The gap diagnosis's statistics without DEM runs: chi-square tails, the score test on a linear model
// with a known answer, profile fits and searches, the verdict's rules, and the observation noise model.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/gap.hpp"
#include "support/input_errors.hpp"
#include "scenario/scenario.hpp"
#include "scenario/sweep.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json_read.hpp"

#include "unit/gap/gap_test_support.hpp"

namespace demlab::gap {
namespace {

TEST(Stats, ChiSquareTailMatchesKnownQuantiles) {
  EXPECT_NEAR(chi2_sf(3.841458820694124, 1), 0.05, 1e-9);
  EXPECT_NEAR(chi2_sf(18.307038053275146, 10), 0.05, 1e-9);
  EXPECT_NEAR(chi2_sf(0.0, 4), 1.0, 0);
  EXPECT_NEAR(chi2_sf(100.0, 3), 0.0, 1e-20);
}

// The held-out gap above the noise, sqrt(max(0, chi2/n - 1)), and its shrink: a model that is right
// (chi2 = n) has none left; a gap within the noise before has nothing to shrink, so its shrink is
// undefined, not 0 % (which a summary would count as a failure to shrink).
TEST(Stats, ExcessShrinkIsUndefinedWithoutAnExcessBefore) {
  EXPECT_NEAR(excess_rms_z(40.0, 10), std::sqrt(3.0), 1e-12);
  EXPECT_EQ(excess_rms_z(8.0, 10), 0.0);
  EXPECT_NEAR(excess_shrink(40.0, 20.0, 10), 1.0 - 1.0 / std::sqrt(3.0), 1e-12);
  EXPECT_EQ(excess_shrink(40.0, 9.0, 10), 1.0);        // after within the noise: all of the excess gone
  EXPECT_LT(excess_shrink(20.0, 40.0, 10), 0.0);       // worse after: a negative shrink, not clipped
  EXPECT_TRUE(std::isnan(excess_shrink(8.0, 4.0, 10)));
  EXPECT_TRUE(std::isnan(excess_shrink(10.0, 40.0, 10)));
}

// y = eta * s + theta * t + noise: the score test must find eta, and not be fooled by theta.
TEST(Stats, ScoreTestRecoversAnEffectAndProjectsOutRecalibration) {
  const int n = 40;
  Eigen::VectorXd s(n), t(n), sigma = Eigen::VectorXd::Constant(n, 0.1);
  for (int k = 0; k < n; ++k) {
    s[k] = std::sin(0.3 * k);   // the effect's signature
    t[k] = 0.05 * k;            // what recalibration does (a linear drift)
  }
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0.0, 0.1);
  Eigen::VectorXd r = 0.7 * s + 2.0 * t;
  for (int k = 0; k < n; ++k) r[k] += nd(rng);
  std::vector<bool> all(n, true);
  Eigen::MatrixXd theta(n, 1);
  theta.col(0) = t;
  const Score sc = score_test(r, s, theta, sigma, all);
  EXPECT_NEAR(sc.step, 0.7, 0.05);
  EXPECT_LT(sc.p_value, 1e-10);
  // a candidate whose signature is the recalibration direction itself explains nothing new
  const Score same = score_test(r, t * 3.0, theta, sigma, all);
  EXPECT_LT(same.lm, 1e-6);
  // pure noise: the statistic is chi-square(1), small
  Eigen::VectorXd noise(n);
  for (int k = 0; k < n; ++k) noise[k] = nd(rng);
  EXPECT_GT(score_test(noise, s, theta, sigma, all).p_value, 1e-3);
}

TEST(Stats, WithOneFittedRowNothingIsProjectedOut) {
  // the paper's experiment fits one row (its failure load): projecting two recalibration directions
  // out of one row leaves every signature zero, and every candidate would score 0
  Eigen::VectorXd r(1), s(1), sigma(1);
  r << 45.0, s << 460.0, sigma << 15.0;
  Eigen::MatrixXd theta(1, 2);
  theta << 197.0, 1.6e-6;
  const Score sc = score_test(r, s, theta, sigma, {true});
  EXPECT_FALSE(sc.projected);
  EXPECT_NEAR(sc.lm, 9.0, 1e-9);   // (45/15)^2: one row is fitted exactly by any signature
  EXPECT_NEAR(sc.step, 45.0 / 460.0, 1e-12);
  // with rows to spare, it is
  Eigen::VectorXd r3(3), s3(3), sig3 = Eigen::VectorXd::Constant(3, 1.0);
  r3 << 1, 2, 3, s3 << 1, 0, 1;
  Eigen::MatrixXd th3(3, 2);
  th3 << 1, 0, 0, 1, 1, 1;
  EXPECT_TRUE(score_test(r3, s3, th3, sig3, {true, true, true}).projected);
}

TEST(Stats, GainWithinRangeCountsOnlyWhatTheRangeAllows) {
  Score sc;
  sc.lm = 100, sc.step = 0.5;
  EXPECT_DOUBLE_EQ(gain_within_range(sc, 0.0, 0.0, 2.0), 100.0);   // the step lies inside
  EXPECT_DOUBLE_EQ(gain_within_range(sc, 0.0, 0.0, 0.25), 75.0);   // cut to half: 100 * 0.5 * 1.5
  sc.step = -0.5;
  EXPECT_DOUBLE_EQ(gain_within_range(sc, 0.0, 0.0, 2.0), 0.0);     // at its lower bound, it cannot go lower
  sc.lm = 0;
  EXPECT_DOUBLE_EQ(gain_within_range(sc, 0.3, 0.0, 2.0), 0.0);
}

TEST(Stats, LeadersByReachableGainTiesByTheScreeningRun) {
  EXPECT_EQ(lead_order({0.0, 12.0, 2.7}, {-5.0, 8.0, 30.0}), (std::vector<int>{1, 2, 0}));
  // one fitted row: every reachable linear gain is the whole chi2; the screening runs break the tie
  EXPECT_EQ(lead_order({9.0, 9.0, 9.0, 0.0}, {-1.0, 8.9, 8.7, -3.0}), (std::vector<int>{1, 2, 0, 3}));
  EXPECT_THROW(lead_order({1.0}, {}), std::invalid_argument);
}

TEST(Stats, ProfileFindsTheMinimumBetweenEvaluatedPoints) {
  const int n = 5;
  Eigen::VectorXd sigma = Eigen::VectorXd::Constant(n, 0.1), obs(n);
  auto model = [&](double eta) {
    Eigen::VectorXd y(n);
    for (int k = 0; k < n; ++k) y[k] = eta * (k + 1);
    return y;
  };
  obs = model(0.3);
  std::vector<std::pair<double, Eigen::VectorXd>> ev = {{0.0, model(0.0)}, {0.5, model(0.5)}, {1.0, model(1.0)}};
  const Profile p = fit_profile(ev, obs, sigma, std::vector<bool>(n, true), 0.0, 2.0);
  // the model is linear in eta, so the interpolation between 0 and 0.5 is exact: chi2 = 5500 (eta - 0.3)^2
  // (sum of (k + 1)^2 = 55, over sigma^2 = 0.01), and the chi2 + 1 interval is 0.3 -+ 1/sqrt(5500)
  EXPECT_NEAR(p.best, 0.3, 1e-6);
  const double half = 1.0 / std::sqrt(5500.0);   // 0.01348
  EXPECT_NEAR(p.lo, 0.3 - half, 1e-3);
  EXPECT_NEAR(p.hi, 0.3 + half, 1e-3);
}

TEST(Stats, SeedMeanStepCorrectsASeedWhoseResponseIsNotTheMeans) {
  // seed 0 responds to the candidate 30 % less steeply than the seed mean, and sits 0.2 above it; the
  // observations are the seed mean's response at 0.7, beyond the search's runs (0, 0.4, 0.5)
  const int n = 6;
  const Eigen::VectorXd sigma = Eigen::VectorXd::Constant(n, 0.05);
  const auto mean_at = [&](double eta) {
    Eigen::VectorXd y(n);
    for (int k = 0; k < n; ++k) y[k] = 1.0 + 0.3 * k + eta * (k + 1);
    return y;
  };
  const auto seed0_at = [&](double eta) {
    Eigen::VectorXd y(n);
    for (int k = 0; k < n; ++k) y[k] = 1.2 + 0.3 * k + 0.7 * eta * (k + 1);
    return y;
  };
  const std::vector<bool> all(n, true);
  const std::vector<std::pair<double, Eigen::VectorXd>> seed0 = {{0.0, seed0_at(0.0)}, {0.4, seed0_at(0.4)}, {0.5, seed0_at(0.5)}};
  const std::vector<std::pair<double, Eigen::VectorXd>> mean = {{0.0, mean_at(0.0)}, {0.5, mean_at(0.5)}};
  const auto pic = seed_mean_picture(seed0, mean);
  ASSERT_EQ(pic.size(), 3u);
  for (const auto& [eta, y] : pic) EXPECT_LT((y - mean_at(eta)).cwiseAbs().maxCoeff(), 1e-12) << eta;   // exact: both are linear
  // the seed-0 search with the baseline's constant shift stops at its end, 0.5: 29 % short of 0.7
  std::vector<std::pair<double, Eigen::VectorXd>> shifted;
  for (const auto& [eta, y] : seed0) shifted.push_back({eta, y + (mean_at(0.0) - seed0_at(0.0))});
  EXPECT_NEAR(fit_profile(shifted, mean_at(0.7), sigma, all, 0.0, 2.0).best, 0.5, 1e-9);
  // the picture's minimum is its end too, and the Gauss-Newton step on the mean's slope reaches 0.7
  EXPECT_NEAR(seed_mean_step(pic, mean_at(0.7), sigma, all, 0.0, 2.0, 0.0), 0.7, 1e-9);
  // at most as far again from the baseline as the end: observations at 1.6 give 1.0; the range bounds it too
  EXPECT_NEAR(seed_mean_step(pic, mean_at(1.6), sigma, all, 0.0, 2.0, 0.0), 1.0, 1e-9);
  EXPECT_NEAR(seed_mean_step(pic, mean_at(1.6), sigma, all, 0.0, 0.8, 0.0), 0.8, 1e-9);
  // inside the runs: the profile's minimum (its grid spacing 0.5/400)
  EXPECT_NEAR(seed_mean_step(pic, mean_at(0.3), sigma, all, 0.0, 2.0, 0.0), 0.3, 2e-3);
  // below the runs, stepping down towards the range's lower end (a parameter lowered from 0.5)
  const std::vector<std::pair<double, Eigen::VectorXd>> down0 = {{0.3, seed0_at(0.3)}, {0.4, seed0_at(0.4)}, {0.5, seed0_at(0.5)}};
  const auto pic_down = seed_mean_picture(down0, {{0.5, mean_at(0.5)}, {0.3, mean_at(0.3)}});
  EXPECT_NEAR(seed_mean_step(pic_down, mean_at(0.2), sigma, all, 0.0, 1.0, 0.5), 0.2, 1e-9);
  // a magnitude run on every seed needs its seed-0 run
  EXPECT_THROW(seed_mean_picture(seed0, {{0.45, mean_at(0.45)}}), std::invalid_argument);
}

// The packings' spread in their response to a candidate joins a seed-mean picture's noise: a row where
// seed 0's response is its own (a packing that settles under a fluid by an amount of its own) no longer
// outweighs the rows where every packing responds alike.
TEST(Stats, ARowThePackingsRespondToEachInTheirOwnWayWeighsLessInThePicture) {
  std::vector<Feature> f(3);
  for (auto& x : f) x.observable = "hold_time";
  const gap::Noise noise(Eigen::VectorXd::Constant(3, 0.05));
  // row 0: each packing jumps by its own amount at any magnitude (+1.0, -0.2, -0.2; mean +0.2), and
  // seed 0's run at 0.5 comes out at +0.4 instead; rows 1-2: every packing's response is the magnitude
  const auto seed_at = [](int k, double eta) {
    Eigen::VectorXd y(3);
    const double jump = eta == 0 ? 0.0 : k == 0 ? (eta == 0.5 ? 0.4 : 1.0) : -0.2;
    y << jump, eta, 2 * eta;
    return y;
  };
  std::vector<Eigen::VectorXd> base, moved;
  for (int k = 0; k < 3; ++k) base.push_back(seed_at(k, 0)), moved.push_back(seed_at(k, 0.25));
  const gap::Noise pn = with_response_spread(noise, f, base, moved);
  EXPECT_NEAR(pn.cov(0, 0), 0.0025 + 0.48, 1e-12);   // + the sample variance of {1.0, -0.2, -0.2}
  EXPECT_NEAR(pn.cov(1, 1), 0.0025, 1e-12);          // responses alike: nothing added
  EXPECT_NEAR(pn.sigma[2], 0.05, 1e-12);
  Eigen::VectorXd mean_base = Eigen::VectorXd::Zero(3), mean_moved = Eigen::VectorXd::Zero(3);
  for (int k = 0; k < 3; ++k) mean_base += base[k] / 3.0, mean_moved += moved[k] / 3.0;
  const auto pic = seed_mean_picture({{0.0, seed_at(0, 0)}, {0.25, seed_at(0, 0.25)}, {0.5, seed_at(0, 0.5)}},
                                     {{0.0, mean_base}, {0.25, mean_moved}});
  Eigen::VectorXd observed(3);
  observed << 0.2, 0.7, 1.4;   // the mean response at 0.7
  const std::vector<bool> all(3, true);
  // with the baseline's noise seed 0's row 0 at 0.5 (0.6 off) holds the picture inside its runs (0.46)
  EXPECT_LT(seed_mean_step(pic, observed, noise, all, 0.0, 2.0, 0.0), 0.5);
  // with the response spread the rows that respond alike decide: the end, and one step beyond it
  EXPECT_NEAR(seed_mean_step(pic, observed, pn, all, 0.0, 2.0, 0.0), 0.7, 0.05);
  EXPECT_THROW(with_response_spread(noise, f, base, {moved[0]}), std::invalid_argument);
}

TEST(Stats, AFitMuchWorseThanTheBestIsNotAdmissible) {
  // 19.1 against 134.5 on 18 fitted rows: the best fits well, so the scale c = 1
  EXPECT_EQ(fits_about_as_well({19.1, 134.5}, 17), (std::vector<bool>{true, false}));
  // within the p = 0.001 likelihood ratio of one magnitude
  EXPECT_EQ(fits_about_as_well({15.0, 25.8, 25.9}, 17), (std::vector<bool>{true, true, false}));
  // both fit poorly (75, 112 on 17 rows): scaled by 75/16, the difference is 7.9
  EXPECT_EQ(fits_about_as_well({112.0, 75.0}, 16), (std::vector<bool>{true, true}));
  EXPECT_TRUE(fits_about_as_well({}, 5).empty());
}

TEST(Stats, TheVerdictBreaksAHeldOutTieByTheFittedRows) {
  using V = std::vector<std::size_t>;
  // three candidates: the first's held-out chi2 is lower by 0.12, a tie, and the second fits the fitted
  // rows better
  EXPECT_EQ(verdict_order({12.16, 11.69, 17.74}, {10.44, 10.56, 16.86}, {true, true, true}), (V{1, 0, 2}));
  // not a tie: 33.9 held out against 38.6, though the second fits the fitted rows better (75 against 112)
  EXPECT_EQ(verdict_order({112.0, 75.0}, {33.9, 38.6}, {true, true}), (V{0, 1}));
  // an inadmissible fit never takes the first place, however its rows come out
  EXPECT_EQ(verdict_order({19.1, 134.5}, {25.7, 17.4}, {true, false}), (V{0, 1}));
  EXPECT_EQ(verdict_order({134.5, 19.1}, {25.0, 25.7}, {false, true}), (V{1, 0}));
  // the tie is with the lowest held-out chi2, not a chain of ties: 30 ties with 28.5, 31.6 only with 30
  EXPECT_EQ(verdict_order({20.0, 19.0, 10.0}, {28.5, 30.0, 31.6}, {true, true, true}), (V{1, 0, 2}));
  // the tolerance grows to 10 % of the lower held-out chi2
  EXPECT_TRUE(heldout_tie(40.0, 43.9));
  EXPECT_FALSE(heldout_tie(40.0, 44.1));
  EXPECT_TRUE(heldout_tie(5.0, 6.9));
  EXPECT_FALSE(heldout_tie(5.0, 7.1));
  EXPECT_TRUE(verdict_order({}, {}, {}).empty());
  EXPECT_THROW(verdict_order({1.0}, {1.0, 2.0}, {true}), std::invalid_argument);
}

TEST(Stats, RefineStepNarrowsTheBracketAroundTheLowestRun) {
  // a non-linear response: chi2 = (eta - 0.183)^2 scaled, steeper above the minimum; runs at 0.03, 0.2, 0.5
  const auto f = [](double eta) { return eta < 0.183 ? 400 * (eta - 0.183) * (eta - 0.183) : 4000 * (eta - 0.183) * (eta - 0.183); };
  std::vector<std::pair<double, double>> at = {{0.5, f(0.5)}, {0.03, f(0.03)}, {0.2, f(0.2)}};   // any order
  const double tol = 0.02;
  // iterating the step reaches the minimum to within the tolerance; every step stays inside the
  // bracket and at least tol from every run made so far
  double best = 0.2;
  for (int k = 0; k < 12; ++k) {
    const double x = refine_step(at, tol);
    if (!std::isfinite(x)) break;
    for (const auto& e : at) EXPECT_GE(std::fabs(x - e.first), tol) << "step " << k;
    EXPECT_GT(x, 0.03);
    EXPECT_LT(x, 0.5);
    at.push_back({x, f(x)});
    if (f(x) < f(best)) best = x;
  }
  EXPECT_NEAR(best, 0.183, 2 * tol);
  EXPECT_LT(f(best), f(0.2));
  // an exact parabola: one step lands on its vertex
  const auto g = [](double eta) { return 3.0 + 50 * (eta - 0.41) * (eta - 0.41); };
  EXPECT_NEAR(refine_step({{0.1, g(0.1)}, {0.5, g(0.5)}, {0.9, g(0.9)}}, 0.01), 0.41, 1e-12);
  // nothing to refine: the lowest run at an end (the profile steps outwards), too few runs, a
  // bracket narrower than 2 tol
  EXPECT_FALSE(std::isfinite(refine_step({{0.364, 1.0}, {0.44, 2.0}, {0.59, 3.0}}, 0.02)));
  EXPECT_FALSE(std::isfinite(refine_step({{0.1, 3.0}, {0.5, 2.0}, {0.9, 1.0}}, 0.01)));
  EXPECT_FALSE(std::isfinite(refine_step({{0.1, 2.0}, {0.5, 1.0}}, 0.01)));
  EXPECT_FALSE(std::isfinite(refine_step({{0.49, 2.0}, {0.5, 1.0}, {0.51, 2.0}}, 0.01)));
}

// The later seed-mean steps: a line search on the seed means' chi2. From an end it steps outwards as
// far again (friction on the README's example: 0.59 and 0.41 fit with 72.5 and 32.7), within the range;
// once bracketed, the parabola's vertex.
TEST(Stats, LineSearchStepsOutwardsFromAnEndThenToTheProfilesMinimum) {
  const double tol = 0.02;
  // one row whose seed mean is 1 + 2 eta, observed at eta = 0.34 (sigma 0.1): chi2 = 400 (eta - 0.34)^2
  const auto mean_at = [](double eta) { return Eigen::VectorXd::Constant(1, 1 + 2 * eta); };
  const Eigen::VectorXd observed = mean_at(0.34);
  const Noise noise(Eigen::VectorXd::Constant(1, 0.1));
  const std::vector<bool> all(1, true);
  const auto chi2_at = [](double eta) { return 400 * (eta - 0.34) * (eta - 0.34); };
  const auto points = [&](std::vector<double> etas) {
    std::vector<std::pair<double, Eigen::VectorXd>> v;
    for (double e : etas) v.push_back({e, mean_at(e)});
    return v;
  };
  // from an end, outwards as far again, promising half the line's drop
  LineStep s = line_search_step(points({0.59, 0.41}), observed, noise, all, 0.0, 1.0, tol);
  EXPECT_NEAR(s.eta, 0.23, 1e-12);
  EXPECT_NEAR(s.promise, chi2_at(0.41) - 0.5 * (chi2_at(0.59) - chi2_at(0.41)) < 0 ? 0.0 : chi2_at(0.41) - 0.5 * (chi2_at(0.59) - chi2_at(0.41)), 1e-9);
  // upwards too, and the range's end bounds it
  s = line_search_step(points({0.0, 0.1, 0.2}), observed, noise, all, 0.0, 0.25, tol);
  EXPECT_NEAR(s.eta, 0.25, 1e-12);
  // bracketed: the profile's minimum through the means, the truth here (the mean is linear)
  s = line_search_step(points({0.23, 0.41, 0.59}), observed, noise, all, 0.0, 1.0, tol);
  EXPECT_NEAR(s.eta, 0.34, 0.36 / 400);
  EXPECT_LT(s.promise, 0.01);
  // a magnitude given twice counts once; at the range's end already, or with one point, nothing
  s = line_search_step(points({0.59, 0.41, 0.41}), observed, noise, all, 0.0, 1.0, tol);
  EXPECT_NEAR(s.eta, 0.23, 1e-12);
  EXPECT_FALSE(std::isfinite(line_search_step(points({0.0, 0.2}), observed, noise, all, 0.0, 0.2, tol).eta));
  EXPECT_FALSE(std::isfinite(line_search_step(points({0.5}), observed, noise, all, 0.0, 1.0, tol).eta));
}

// The leader's response model: seed offsets and one slope per row through every run. On exact data
// it is the truth; with a chaotic scatter per run it finds the magnitude better than the runs one by one
// do, and its prediction's variance grows away from the runs.
TEST(Stats, TheResponseModelIsALineThroughEveryRunWithSeedOffsets) {
  const int seeds = 3, rows = 6;
  const double truth = 0.72;
  Eigen::VectorXd slope(rows), off0(rows);
  for (int k = 0; k < rows; ++k) slope[k] = 0.5 + 0.3 * k, off0[k] = 1.0 + 0.1 * k;
  const auto exact = [&](double eta, int s) -> Eigen::VectorXd { return off0 + Eigen::VectorXd::Constant(rows, 0.2 * s) + slope * eta; };
  std::vector<ResponseRun> runs;
  for (int s = 0; s < seeds; ++s) runs.push_back({0.0, s, exact(0.0, s)}), runs.push_back({0.43, s, exact(0.43, s)});
  for (double e : {0.32, 0.37, 0.5}) runs.push_back({e, 0, exact(e, 0)});
  const ResponseModel m = fit_response(runs, seeds, 0.0, 1.0);
  EXPECT_EQ(m.runs, 9);
  EXPECT_EQ(m.dof, 5);
  EXPECT_EQ(m.magnitudes.size(), 5u);
  EXPECT_LT((m.coef.row(seeds).transpose() - slope).norm(), 1e-10);
  EXPECT_LT(m.resid_var.norm(), 1e-20);
  const Eigen::VectorXd mean_at_truth = off0 + Eigen::VectorXd::Constant(rows, 0.2) + slope * truth;
  EXPECT_LT((m.predict(truth) - mean_at_truth).norm(), 1e-10);
  const Noise noise(Eigen::VectorXd::Constant(rows, 0.05));
  const std::vector<bool> all(rows, true);
  const Profile p = response_profile(m, mean_at_truth, noise, all, 0.0, 1.0);
  EXPECT_NEAR(p.best, truth, 1.0 / 200 + 1e-12) << "an extrapolation of the line, beyond every run";
  EXPECT_LT(p.chi2_min, 0.01);
  EXPECT_LE(p.lo, truth);
  EXPECT_GE(p.hi, truth);

  // a chaotic scatter of 0.15 per run (three times the noise): over 200 draws, the model's magnitude
  // against the best single run's (the lowest chi2 among the magnitudes run on every seed, as the
  // seed-mean step keeps) and the interpolation through seed 0's runs
  std::mt19937 rng(7);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> err_model, err_runs;
  int covered = 0;
  for (int draw = 0; draw < 200; ++draw) {
    std::vector<ResponseRun> rr;
    std::map<double, std::vector<Eigen::VectorXd>> by_eta;
    const auto add = [&](double eta, int s) {
      Eigen::VectorXd y = exact(eta, s);
      for (int k = 0; k < rows; ++k) y[k] += 0.15 * z(rng);
      rr.push_back({eta, s, y});
      by_eta[eta].push_back(y);
    };
    for (int s = 0; s < seeds; ++s) add(0.0, s), add(0.43, s), add(0.48, s);
    for (double e : {0.32, 0.37, 0.5}) add(e, 0);
    Eigen::VectorXd obs = mean_at_truth;
    for (int k = 0; k < rows; ++k) obs[k] += 0.05 * z(rng);
    const ResponseModel mm = fit_response(rr, seeds, 0.0, 1.0);
    const Noise chaos(Eigen::VectorXd::Constant(rows, std::hypot(0.05, 0.15)));
    const Profile pp = response_profile(mm, obs, chaos, all, 0.0, 1.0);
    err_model.push_back(std::fabs(pp.best - truth));
    covered += pp.lo <= truth && truth <= pp.hi;
    double best = 0, best_chi2 = 1e300;
    for (const auto& [eta, ys] : by_eta) {
      if (ys.size() < static_cast<std::size_t>(seeds)) continue;
      Eigen::VectorXd mean = Eigen::VectorXd::Zero(rows);
      for (const auto& y : ys) mean += y / static_cast<double>(seeds);
      const double c = chi2(obs - mean, chaos, all);
      if (c < best_chi2) best_chi2 = c, best = eta;
    }
    err_runs.push_back(std::fabs(best - truth));
  }
  std::sort(err_model.begin(), err_model.end());
  std::sort(err_runs.begin(), err_runs.end());
  EXPECT_LT(err_model[100], 0.5 * err_runs[100]) << "median errors: model " << err_model[100] << ", best run " << err_runs[100];
  EXPECT_LT(err_model[100], 0.1 * truth);
  EXPECT_GT(covered, 120) << "the interval holds the truth in " << covered << " of 200 draws";

  // the prediction's variance grows away from the runs: at 0.43 it is below the scatter's, at 1.0 above
  {
    std::vector<ResponseRun> rr = runs;
    for (std::size_t k = 0; k < rr.size(); ++k) rr[k].rows[0] += (k % 2 ? 0.1 : -0.1);
    const ResponseModel mm = fit_response(rr, seeds, 0.0, 1.0);
    ASSERT_GT(mm.resid_var[0], 0.0);
    const double near = mm.noise_at(noise, 0.43).sigma[0], far = mm.noise_at(noise, 1.0).sigma[0];
    EXPECT_GT(near, 0.05);
    EXPECT_GT(far, near);
    EXPECT_NEAR(mm.noise_at(noise, 1.0).sigma[1], 0.05, 1e-9) << "a row the line fits exactly adds nothing";
    Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(rows, rows) * 0.0025;
    cov(0, 1) = cov(1, 0) = 0.001;
    const Noise nc(Eigen::VectorXd::Constant(rows, 0.05), cov);
    const Noise at = mm.noise_at(nc, 1.0);
    EXPECT_DOUBLE_EQ(at.cov(0, 1), 0.001) << "the prediction's variance is on the diagonal only";
    EXPECT_NEAR(at.cov(0, 0), far * far, 1e-12);
  }

  // runs that do not pin the line down
  EXPECT_THROW(fit_response({{0.4, 0, exact(0.4, 0)}, {0.4, 1, exact(0.4, 1)}}, 2, 0.0, 1.0), std::invalid_argument) << "one magnitude";
  EXPECT_THROW(fit_response({{0.0, 0, exact(0.0, 0)}, {0.4, 0, exact(0.4, 0)}}, 2, 0.0, 1.0), std::invalid_argument) << "seed 1 has no run";
  EXPECT_THROW(fit_response({{0.0, 0, exact(0.0, 0)}, {0.4, 2, exact(0.4, 2)}}, 2, 0.0, 1.0), std::invalid_argument) << "seed 2 of 2";
  EXPECT_THROW(fit_response({{0.0, 0, exact(0.0, 0)}, {0.4, 0, Eigen::VectorXd::Zero(2)}}, 1, 0.0, 1.0), std::invalid_argument) << "rows";
  EXPECT_THROW(fit_response(runs, seeds, 0.0, 0.0), std::invalid_argument) << "scale 0";
}

// The leader's bracket: a minimum at the outermost magnitude run on every seed, away from the
// baseline, gets one step beyond it (as far again as its neighbour); a minimum with a run beyond it,
// inside towards the baseline or at the range's limit gets none. On a response that bends (settlement
// rows that saturate, hold rows that keep growing, as drag's do) the line through the runs below
// points short, and the line beyond the edge, through the edge and the bracket's step, lands near the
// truth.
TEST(Stats, AnUnbracketedMinimumIsRunOneStepFurther) {
  const double tol = 0.03;
  const auto step = [&](const std::vector<double>& every, double minimum, double baseline, double lo, double hi) {
    return bracket_step(every, minimum, baseline, lo, hi, tol).step;
  };
  const Bracket b = bracket_step({0.0, 0.254, 0.53}, 0.52, 0.0, 0.0, 1.5, tol);
  EXPECT_NEAR(b.step, 0.806, 1e-12);
  EXPECT_EQ(b.edge, 0.53);
  EXPECT_EQ(b.inner, 0.254);
  EXPECT_NEAR(step({0.0, 0.3}, 0.45, 0.0, 0.0, 1.5), 0.6, 1e-12) << "a minimum beyond the outermost run";
  EXPECT_NEAR(step({0.59, 0.41}, 0.40, 0.59, 0.1, 0.9), 0.23, 1e-12) << "below the baseline";
  EXPECT_NEAR(step({0.41, 0.59, 0.75}, 0.40, 0.59, 0.1, 0.9), 0.23, 1e-12) << "a run on the baseline's other side does not bound it";
  EXPECT_NEAR(step({0.59, 0.41}, 0.40, 0.59, 0.3, 0.9), 0.3, 1e-12) << "clipped to the range's lower limit";
  EXPECT_NEAR(step({0.0, 0.9}, 0.9, 0.0, 0.0, 1.5), 1.5, 1e-12) << "clipped to the range's upper limit";
  EXPECT_NEAR(step({0.5}, 0.5, 0.0, 0.0, 1.5), 1.0, 1e-12) << "the baseline itself not in the list: it is the inner neighbour";
  EXPECT_TRUE(std::isnan(step({0.0, 0.254, 0.53, 0.806}, 0.52, 0.0, 0.0, 1.5))) << "a run beyond";
  EXPECT_TRUE(std::isnan(step({0.0, 0.53, 0.54}, 0.53, 0.0, 0.0, 1.5))) << "a run beyond, closer than tol";
  EXPECT_TRUE(std::isnan(step({0.59, 0.41, 0.25}, 0.40, 0.59, 0.1, 0.9))) << "a run beyond, below the baseline";
  EXPECT_TRUE(std::isnan(step({0.0, 0.53}, 0.3, 0.0, 0.0, 1.5))) << "inside, towards the baseline";
  EXPECT_TRUE(std::isnan(step({0.41, 0.59}, 0.60, 0.59, 0.1, 0.9))) << "at the baseline";
  EXPECT_TRUE(std::isnan(step({0.0, 1.49}, 1.49, 0.0, 0.0, 1.5))) << "no room left";
  EXPECT_TRUE(std::isnan(step({}, 0.5, 0.0, 0.0, 1.5)));
  EXPECT_TRUE(std::isnan(step({0.0, 0.5}, std::nan(""), 0.0, 0.0, 1.5)));
  EXPECT_FALSE(Bracket{}.made());

  // the window around a magnitude: its neighbours among those run on every seed
  EXPECT_EQ(window_around({0.53, 0.0, 0.806, 0.254}, 0.8), (std::pair<double, double>{0.53, 0.806}));
  EXPECT_EQ(window_around({0.53, 0.0, 0.806, 0.254}, 0.5), (std::pair<double, double>{0.254, 0.806}));
  EXPECT_EQ(window_around({0.53, 0.0, 0.806, 0.254}, -1.0), (std::pair<double, double>{0.0, 0.254}));
  EXPECT_EQ(window_around({0.4}, 0.3), (std::pair<double, double>{0.4, 0.4}));
  EXPECT_THROW(window_around({}, 0.3), std::invalid_argument);

  const int seeds = 3, settle = 4, holds = 2;
  const double truth = 0.88;
  const auto response = [&](double eta, int s) {
    Eigen::VectorXd y(settle + holds);
    for (int k = 0; k < settle; ++k) y[k] = 0.1 * s + (1.0 + 0.5 * k) * (1.0 - std::exp(-eta / 0.25));
    for (int k = 0; k < holds; ++k) y[settle + k] = 0.1 * s + (0.6 + 0.2 * k) * eta;
    return y;
  };
  Eigen::VectorXd observed = Eigen::VectorXd::Zero(settle + holds);
  for (int s = 0; s < seeds; ++s) observed += response(truth, s) / seeds;
  const Noise noise(Eigen::VectorXd::Constant(settle + holds, 0.05));
  const std::vector<bool> all(settle + holds, true);
  const auto minimum_on = [&](const std::vector<double>& etas) {
    std::vector<ResponseRun> runs;
    for (double e : etas)
      for (int s = 0; s < seeds; ++s) runs.push_back({e, s, response(e, s)});
    const ResponseModel m = fit_response(runs, seeds, 0.0, 1.5);
    const double w = etas.back() - etas.front();
    return response_profile(m, observed, noise, all, std::max(0.0, etas.front() - 0.5 * w), etas.back() + 0.5 * w).best;
  };
  const double chord = minimum_on({0.254, 0.53});
  EXPECT_LT(chord, 0.7) << "the line through the runs below points short";
  const Bracket made = bracket_step({0.0, 0.254, 0.53}, chord, 0.0, 0.0, 1.5, tol);
  ASSERT_TRUE(made.made());
  const double beyond = minimum_on({made.edge, made.step});
  EXPECT_LT(std::fabs(beyond - truth), 0.5 * std::fabs(chord - truth)) << "chord " << chord << ", beyond the edge " << beyond;
}

// A baseline within noise by the omnibus test, and a candidate that takes the fitted rows from 33.0 to 8.2
// on 33 rows and the held-out rows from 13.7 to 9.2: its own evidence names it.
TEST(Stats, ACandidatesOwnEvidenceNeedsALikelihoodRatioAndTheHeldOutRows) {
  EXPECT_TRUE(own_evidence(33.0, 8.2, 32, 13.7, 9.2));
  EXPECT_FALSE(own_evidence(11.8, 5.7, 31, 9.9, 9.2)) << "a drop of 6.1 is within chance";
  EXPECT_FALSE(own_evidence(33.0, 8.2, 32, 13.7, 10.0)) << "the held-out rows must agree (a drop of 3.7)";
  EXPECT_FALSE(own_evidence(120.0, 100.0, 20, 30.0, 10.0)) << "chi2 / dof = 5 scales the drop of 20 to 4";
  EXPECT_TRUE(own_evidence(160.0, 100.0, 20, 30.0, 10.0));
}

// The verdict's last test, once the baseline is outside the noise: held-out rows that reject the
// baseline must confirm the candidate; held-out rows it already predicts must only not contradict one
// whose fitted rows are decisive
TEST(Stats, TheHeldOutRowsConfirmACandidateOnlyWhereTheyCan) {
  // held-out rows beyond the baseline's failure, which the packings' spread fits whatever the candidate
  EXPECT_TRUE(explains_gap(91.2, 13.6, 45, 7.1, 3.3, 24, 0.32));
  EXPECT_FALSE(explains_gap(20.0, 13.6, 45, 7.1, 3.3, 24, 0.32)) << "a fitted-row drop of 6.4 is not decisive";
  EXPECT_FALSE(explains_gap(91.2, 13.6, 45, 7.1, 60.0, 24, -1.0)) << "held-out chi2 60 on 24 rows contradicts it";
  // the README example: held-out rows that reject the baseline (52.1 on 8) and a candidate lowering them
  EXPECT_TRUE(explains_gap(69.2, 17.1, 13, 52.1, 17.7, 8, 0.42));
  // there the fitted rows alone do not do: the held-out drop must be 4
  EXPECT_FALSE(explains_gap(69.2, 17.1, 13, 52.1, 49.0, 8, 0.03)) << "a held-out drop of 3.1 where they can judge";
  // held-out 32.9 on 10 rows after a shrink of 45 %: still rejected
  EXPECT_FALSE(explains_gap(60.0, 17.0, 17, 80.0, 32.9, 10, 0.45));
  EXPECT_TRUE(explains_gap(60.0, 17.0, 17, 80.0, 32.9, 10, 0.55)) << "a shrink of half the gap does";
}

// A leader's confirmation runs at its fitted magnitude; back at its baseline, at the screen's one-step
// magnitude, or the screening magnitude when that step is unusable.
TEST(Stats, ConfirmationMagnitudeProbesALeaderWhoseSearchCameBack) {
  // a range of 0-2, screened at 0.5, the score test's one-step magnitude 0.259
  EXPECT_DOUBLE_EQ(confirmation_magnitude(0.344, 0.0, 0.259, 0.0, 2.0, 0.5), 0.344);   // fitted away from the baseline
  EXPECT_DOUBLE_EQ(confirmation_magnitude(0.0, 0.0, 0.259, 0.0, 2.0, 0.5), 0.259);     // back: the one-step magnitude
  EXPECT_DOUBLE_EQ(confirmation_magnitude(0.03, 0.0, 0.259, 0.0, 2.0, 0.5), 0.259);    // within 2 % of the range counts as back
  EXPECT_DOUBLE_EQ(confirmation_magnitude(0.0, 0.0, -0.3, 0.0, 2.0, 0.5), 0.5);        // the step leaves the range
  EXPECT_DOUBLE_EQ(confirmation_magnitude(0.0, 0.0, 0.01, 0.0, 2.0, 0.5), 0.5);        // the step is too small to tell
  EXPECT_DOUBLE_EQ(confirmation_magnitude(0.0, 0.0, std::nan(""), 0.0, 2.0, 0.5), 0.5);
  // a parameter with its baseline inside the range: friction 0.59 in 0.05-1.2, stepping down
  EXPECT_DOUBLE_EQ(confirmation_magnitude(0.59, 0.59, -0.2, 0.05, 1.2, 0.44), 0.39);
}

// Noise or not: chi2 over all rows catches a gap spread over many, the largest |z| one in a single row.
TEST(Stats, NoisePValueSeesAGapSpreadOutOrInOneRow) {
  const Eigen::VectorXd sigma = Eigen::VectorXd::Ones(35);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(35);
  EXPECT_DOUBLE_EQ(noise_p_value(r, sigma), 1.0);
  r[3] = 5.2;   // one row at z 5.2 (chi2 27 on 35 rows alone would be p = 0.83)
  EXPECT_GT(chi2_sf(27.04, 35), 0.8);
  EXPECT_NEAR(noise_p_value(r, sigma), 2.0 * 35.0 * std::erfc(5.2 / std::sqrt(2.0)), 1e-12);
  EXPECT_LT(noise_p_value(r, sigma), 1e-4);
  r.setConstant(1.3);   // every row a little out: chi2 59 on 35 rows, p = 0.006, no row beyond 1.3
  EXPECT_NEAR(noise_p_value(r, sigma), 2.0 * chi2_sf(35 * 1.69, 35), 1e-12);
  EXPECT_LT(noise_p_value(r, sigma), 0.02);
  r.setConstant(0.9);   // noise: neither test fires
  EXPECT_GT(noise_p_value(r, sigma), 0.5);
}

// The noise of settlements that accumulate: when packings differ by independent settlement increments
// (a random walk in the load, as 12 packings of the reduced box nearly do), noise_model's covariance
// is half the walk's variance at the lower of two loads, its chi2 rejects no more often than its level
// says (half the seed variance stays independent between rows, for the collapses, so on a pure walk it
// is conservative), and a packing that settled less at the first step counts about once. The
// independent model's chi2, on the same residuals, rejects far more often than its level says.
TEST(Noise, AnAccumulatedSettlementIsARandomWalkInTheLoad) {
  const Observations o = synthetic(21, 100);   // 20 settlement rows, loads 10..105, and the failure load
  const auto f = make_features(o, Holdout{});
  const Eigen::Index n = static_cast<Eigen::Index>(f.size()), ns = n - 1;
  ASSERT_EQ(f[static_cast<std::size_t>(ns)].observable, "failure_load");
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  const double step_sd = 0.05;   // mm per load step
  const auto walk = [&] {
    Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
    double s = 0;
    for (Eigen::Index k = 0; k < ns; ++k) y[k] = (s += step_sd * g(rng));
    y[ns] = 50.0 + 5.0 * g(rng);
    return y;
  };
  std::vector<Eigen::VectorXd> seeds;
  for (int k = 0; k < 400; ++k) seeds.push_back(walk());
  const Noise noise = noise_model(f, seeds, 5.0);
  const Noise independent(noise_sigma(f, seeds, 5.0));
  ASSERT_EQ(noise.cov.rows(), n);
  // the covariance of rows 4 and 15 is half the variance at row 4 (5 steps: 0.0125 mm^2); the failure
  // load is independent of the settlements
  EXPECT_NEAR(noise.cov(4, 15), 0.5 * 5 * step_sd * step_sd, 0.15 * 0.5 * 5 * step_sd * step_sd);   // half of it is the walk
  EXPECT_DOUBLE_EQ(noise.cov(4, 15), noise.cov(15, 4));
  EXPECT_LT(noise.cov(4, 15), noise.cov(15, 15));
  EXPECT_DOUBLE_EQ(noise.cov(ns, 3), 0.0);
  for (Eigen::Index k = 1; k < ns; ++k) EXPECT_GT(noise.cov(k, k), noise.cov(k - 1, k - 1)) << "the seed variance does not fall with the load";

  // calibration on fresh packings measured with the floor's independent noise
  std::vector<bool> all(static_cast<std::size_t>(n), true);
  const Noise floor_only = noise_model(f, std::vector<Eigen::VectorXd>(2, Eigen::VectorXd::Zero(n)), 5.0);
  int reject = 0, reject_independent = 0;
  const int trials = 2000;
  for (int t = 0; t < trials; ++t) {
    Eigen::VectorXd r = walk();
    r[ns] -= 50.0;
    for (Eigen::Index k = 0; k < n; ++k) r[k] += floor_only.sigma[k] * g(rng);
    reject += chi2_sf(chi2(r, noise, all), static_cast<int>(n)) < 0.05;
    reject_independent += chi2_sf(chi2(r, independent, all), static_cast<int>(n)) < 0.05;
  }
  EXPECT_LE(reject / double(trials), 0.05);
  EXPECT_GT(reject_independent / double(trials), 0.12);

  // one early offset that persists: chi2 near that of the first row alone, not of all 20
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  r.head(ns).setConstant(-0.1);
  const double first = 0.01 / noise.cov(0, 0);
  EXPECT_LT(chi2(r, noise, all), 2 * first);
  EXPECT_GT(chi2(r, independent, all), 2.5 * chi2(r, noise, all));   // 9.5 against 3.4 here
}

// The weight matrix is the inverse of the covariance of the masked rows, zero elsewhere; a covariance
// that is not positive definite is refused.
TEST(Noise, WeightMatrixInvertsTheMaskedCovariance) {
  Eigen::MatrixXd c(3, 3);
  c << 2, 1, 0.5, 1, 2, 1, 0.5, 1, 2;
  const Noise noise(c.diagonal().cwiseSqrt(), c);
  const Eigen::MatrixXd w = weight_matrix(noise, {true, false, true});
  Eigen::Matrix2d sub;
  sub << 2, 0.5, 0.5, 2;
  const Eigen::Matrix2d inv = sub.inverse();
  EXPECT_NEAR(w(0, 0), inv(0, 0), 1e-12);
  EXPECT_NEAR(w(0, 2), inv(0, 1), 1e-12);
  EXPECT_DOUBLE_EQ(w(1, 1), 0.0);
  EXPECT_DOUBLE_EQ(w(0, 1), 0.0);
  const Eigen::Vector3d r(1.0, 5.0, -1.0);
  EXPECT_NEAR(chi2(r, noise, {true, false, true}), Eigen::Vector2d(1, -1).dot(inv * Eigen::Vector2d(1, -1)), 1e-12);
  // a sigma vector is the independent model
  EXPECT_NEAR(chi2(r, Noise(Eigen::Vector3d(1, 2, 4)), {true, true, true}), 1 + 6.25 + 1.0 / 16, 1e-12);
  Eigen::MatrixXd bad = c;
  bad(0, 1) = bad(1, 0) = 3;   // |correlation| > 1
  EXPECT_THROW(weight_matrix(Noise(c.diagonal().cwiseSqrt(), bad), {true, true, true}), std::invalid_argument);
}

// The linear model's interval for one magnitude: 1 / sqrt(s^T C^-1 s), widened as the profile's
// threshold is when the fit's chi2 per degree of freedom exceeds 1.
TEST(Statistics, TheLinearHalfWidthIsTheFisherInformationsInverseRoot) {
  const std::vector<bool> all{true, true};
  const Eigen::Vector2d s(1.0, 2.0);
  EXPECT_NEAR(linear_half_width(s, Noise(Eigen::Vector2d(1.0, 1.0)), all, 0.5, 1), 1.0 / std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(linear_half_width(s, Noise(Eigen::Vector2d(1.0, 1.0)), all, 4.0, 1), 2.0 / std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(linear_half_width(s, Noise(Eigen::Vector2d(1.0, 1.0)), {true, false}, 0.5, 1), 1.0, 1e-12) << "the masked row carries nothing";
  Eigen::Matrix2d c;
  c << 1.0, 0.5, 0.5, 1.0;   // two rows that share half their noise tell less than two independent ones
  EXPECT_NEAR(linear_half_width(Eigen::Vector2d(1.0, 1.0), Noise(Eigen::Vector2d(1.0, 1.0), c), all, 0.5, 1), std::sqrt(0.75), 1e-12);
  EXPECT_TRUE(std::isinf(linear_half_width(Eigen::Vector2d::Zero(), Noise(Eigen::Vector2d(1.0, 1.0)), all, 0.5, 1)));
}

}  // namespace
}  // namespace demlab::gap
