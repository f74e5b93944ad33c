// The hold course as an observable: each load step's settlement over its hold, read from an
// observation's hold_course.csv or a run's results.h5, the course-share rows at 2, 4 and 8 base
// windows and the course-spread rows (t75 / t25 on the grid of the base window). The shares are checked
// against an exponential approach to rest, d(t) = D (1 - exp(-t/tau)), the course of a viscously damped
// step, whose share at any time is known in closed form; the spread against it and a logarithmic creep.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "core/gap.hpp"
#include "h5/results_file.hpp"
#include "support/input_errors.hpp"

namespace demlab::gap {
namespace {

namespace fs = std::filesystem;
using test::error_of;

void write(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

// An exponential course sampled at the ends of `chunks` chunks of `w` seconds.
HoldCourse exponential(double total_mm, double tau_s, double w, int chunks) {
  HoldCourse h;
  for (int i = 1; i <= chunks; ++i) {
    h.time_s.push_back(i * w);
    h.drop_mm.push_back(total_mm * (1 - std::exp(-i * w / tau_s)));
  }
  return h;
}

// The share of the final (last) reading an exponential course reaches at a reading time t.
double exact_share(double tau_s, double t, double t_last) { return (1 - std::exp(-t / tau_s)) / (1 - std::exp(-t_last / tau_s)); }

TEST(HoldCourse, TheShareIsTheCourseOverItsFinalDrop) {
  const double w = 0.003, tau = 0.006;
  const HoldCourse h = exponential(0.1, tau, w, 12);
  for (int i : {1, 2, 4, 8}) EXPECT_NEAR(course_share_at(h, i * w), exact_share(tau, i * w, 12 * w), 1e-12) << i << " chunks";
  // between readings the course is taken as linear: at 1.5 chunks the chord of chunks 1 and 2
  EXPECT_NEAR(course_share_at(h, 1.5 * w), 0.5 * (exact_share(tau, w, 12 * w) + exact_share(tau, 2 * w, 12 * w)), 1e-12);
  // before the first reading, from (0, 0)
  EXPECT_NEAR(course_share_at(h, 0.5 * w), 0.5 * exact_share(tau, w, 12 * w), 1e-12);
  EXPECT_EQ(course_share_at(h, 12 * w), 1.0);
  EXPECT_EQ(course_share_at(h, 1.0), 1.0) << "after the last reading the hold is at rest";
  EXPECT_EQ(course_share_at(h, 0.0), 0.0);
  EXPECT_TRUE(std::isnan(course_share_at(HoldCourse{}, w)));
  EXPECT_TRUE(std::isnan(course_share_at(exponential(-0.1, tau, w, 5), w))) << "a course that rose is no settlement";
  // a slower course has reached less at the same time
  EXPECT_LT(course_share_at(exponential(0.1, 2 * tau, w, 12), 4 * w), course_share_at(h, 4 * w));
}

TEST(HoldCourse, ReadFromAnObservationsCsvWithItsErrorsNamed) {
  const fs::path d = test::fresh_dir("gap", "course-csv");
  write(d / "load_settlement.csv", "load_kPa,settlement_mm\n5,0\n10,0.1\n15,0.2\n");
  write(d / "hold_course.csv", "load_kPa,time_s,drop_mm\n10,0.004,0.05\n10,0.008,0.1\n15,0.002,0.06\n15,0.004,0.1\n15,0.006,0.1\n");
  const Observations o = read_observations(d.string());
  ASSERT_EQ(o.curve.course.size(), 3u);
  EXPECT_TRUE(o.curve.course[0].time_s.empty()) << "the zero has no readings";
  EXPECT_EQ(o.curve.course[1].drop_mm, (std::vector<double>{0.05, 0.1}));
  EXPECT_EQ(o.curve.course[2].time_s.size(), 3u);
  EXPECT_DOUBLE_EQ(o.curve.course_base_s, 0.004) << "without first_chunk_s: the median of the first readings' times (0.004, 0.002)";
  write(d / "load_settlement.csv", "load_kPa,settlement_mm,first_chunk_mm,first_chunk_s\n5,0,0,0.003\n10,0.1,0.05,0.003\n15,0.2,0.06,0.003\n");
  EXPECT_DOUBLE_EQ(read_observations(d.string()).curve.course_base_s, 0.003) << "the first window when it is given";

  const auto bad = [&](const std::string& text) {
    write(d / "hold_course.csv", text);
    return error_of([&] { read_observations(d.string()); });
  };
  const std::string f = (d / "hold_course.csv").string();
  EXPECT_NE(bad("load_kPa,t,drop_mm\n10,0.004,0.05\n").find(f + ":1: the header needs columns load_kPa, time_s and drop_mm"), std::string::npos);
  EXPECT_NE(bad("load_kPa,time_s,drop_mm\n12,0.004,0.05\n").find(f + ":2: load_kPa = 12 is not a load step"), std::string::npos);
  EXPECT_NE(bad("load_kPa,time_s,drop_mm\n10,0.004,0.05\n10,0.004,0.06\n").find(f + ":3: time_s = 0.004 does not increase within the step at 10 kPa"),
            std::string::npos);
  EXPECT_NE(bad("load_kPa,time_s,drop_mm\n10,0,0.05\n").find(f + ":2: time_s = 0 must be > 0"), std::string::npos);
  EXPECT_NE(bad("load_kPa,time_s,drop_mm\n10,0.004,abc\n").find(f + ":2 drop_mm: 'abc' is not a number"), std::string::npos);
  EXPECT_NE(bad("load_kPa,time_s,drop_mm\n10,0.004\n").find(f + ":2: 2 columns"), std::string::npos);
  EXPECT_NE(bad("load_kPa,time_s,drop_mm\n").find(f + ": no readings"), std::string::npos);
}

TEST(HoldCourse, ReadFromARunsResultsFile) {
  const fs::path d = test::fresh_dir("gap", "course-h5");
  write(d / "load_settlement.csv", "step,load_kPa,settlement_mm,converged,chunks,sim_time_s,first_chunk_mm\n0,5,0,1,2,0.006,0\n1,10,0.1,1,3,0.015,0.05\n");
  write(d / "summary.json", "{\"complete\": true, \"failure\": {\"detected\": false}, \"last_load_kPa\": 10}");
  {
    h5::ResultsFile h(( d / "results.h5").string(), h5::ResultsFile::Mode::kCreate);
    for (int c = 1; c <= 2; ++c) h.append_row("/hold_course", {{"index", 0}, {"chunk", c}, {"time_s", 0.003 * c}, {"drop_mm", 0.01 * c}});
    for (int c = 1; c <= 3; ++c) h.append_row("/hold_course", {{"index", 1}, {"chunk", c}, {"time_s", 0.003 * c}, {"drop_mm", 0.1 - 0.1 / (c * c)}});
  }
  const RunResult r = read_run(d.string());
  ASSERT_EQ(r.curve.course.size(), 2u);
  EXPECT_EQ(r.curve.course[1].time_s.size(), 3u);
  EXPECT_DOUBLE_EQ(r.curve.course_base_s, 0.003) << "a run's base window is its hold chunk";
  EXPECT_NEAR(course_share_at(r.curve.course[1], 0.006), 0.075 / (0.1 - 0.1 / 9), 1e-12);
  // the same folder as observations reads its courses too
  EXPECT_EQ(read_observations(d.string()).curve.course.size(), 2u);
  {
    h5::ResultsFile h((d / "results.h5").string(), h5::ResultsFile::Mode::kAppend);
    h.append_row("/hold_course", {{"index", 7}, {"chunk", 1}, {"time_s", 0.003}, {"drop_mm", 0.0}});
  }
  EXPECT_NE(error_of([&] { read_run(d.string()); }).find("/hold_course/index row 5 = 7.000000 is not a step of load_settlement.csv (2 steps)"),
            std::string::npos);
  fs::remove(d / "results.h5");
  {
    h5::ResultsFile h((d / "results.h5").string(), h5::ResultsFile::Mode::kCreate);
    h.append_row("/hold_course", {{"index", 1}, {"chunk", 1}, {"time_s", 0.0}, {"drop_mm", 0.0}});
  }
  EXPECT_NE(error_of([&] { read_run(d.string()); }).find("/hold_course/time_s row 0 = 0.000000 must be > 0"), std::string::npos);
  fs::remove(d / "results.h5");
  EXPECT_TRUE(read_run(d.string()).curve.course.empty()) << "a run of an older demlab: no courses, no error";
}

// A course that keeps creeping, d(t) = D ln(1 + t / t0), read at the ends of `chunks` chunks of `w`.
HoldCourse logarithmic(double total_mm, double t0_s, double w, int chunks) {
  HoldCourse h;
  for (int i = 1; i <= chunks; ++i) {
    h.time_s.push_back(i * w);
    h.drop_mm.push_back(total_mm * std::log1p(i * w / t0_s));
  }
  return h;
}

TEST(HoldCourse, TheSpreadIsTheCoursesShapeNotItsPace) {
  // an exponential approach to rest read finely: t75 / t25 = ln 4 / ln(4/3), whatever its time constant
  const double tau = 0.006, fine = tau / 200;
  const double exp_spread = std::log(4.0) / std::log(4.0 / 3.0);
  EXPECT_NEAR(course_spread_of(exponential(0.1, tau, fine, 4000), fine), exp_spread, 2e-3 * exp_spread);
  EXPECT_NEAR(course_spread_of(exponential(0.1, 3 * tau, 3 * fine, 4000), 3 * fine), course_spread_of(exponential(0.1, tau, fine, 4000), fine), 1e-9)
      << "three times slower, read on a grid three times coarser: the same shape";
  // a course that keeps creeping spreads far more: share ln(1 + t/t0) / ln(1 + T/t0)
  const double t0 = 0.001, w = t0 / 20, last = 2000 * w;
  const double big = std::log1p(last / t0);
  const double t25 = t0 * std::expm1(0.25 * big), t75 = t0 * std::expm1(0.75 * big);
  const double creep = course_spread_of(logarithmic(0.1, t0, w, 2000), w);
  EXPECT_NEAR(creep, t75 / t25, 0.01 * t75 / t25);
  EXPECT_GT(creep, 2 * exp_spread);
  // read on one grid: a run with readings twice as fine over the same hold gives the observation's value
  const double w3 = 0.003;
  EXPECT_NEAR(course_spread_of(exponential(0.1, 2 * w3, 0.5 * w3, 24), w3), course_spread_of(exponential(0.1, 2 * w3, w3, 12), w3), 1e-12);
  // on a coarse grid, linear between its points and from (0, 0): tau = 2 w, read every w for 12 w
  {
    const HoldCourse h = exponential(0.1, 2 * w3, w3, 12);
    const double s1 = course_share_at(h, w3), s2 = course_share_at(h, 2 * w3), s3 = course_share_at(h, 3 * w3);
    ASSERT_TRUE(s1 > 0.25 && s2 < 0.75 && s3 > 0.75);
    EXPECT_NEAR(course_spread_of(h, w3), (2 + (0.75 - s2) / (s3 - s2)) / (0.25 / s1), 1e-12);
  }
  EXPECT_TRUE(std::isnan(course_spread_of(HoldCourse{}, w3)));
  EXPECT_TRUE(std::isnan(course_spread_of(exponential(-0.1, tau, w3, 5), w3))) << "a course that rose is no settlement";
  EXPECT_TRUE(std::isnan(course_spread_of(exponential(0.1, tau, w3, 5), 0.0))) << "no grid";
}

// 13 steps at 5..65 kPa, failure 60-65; courses with tau = 6 ms read every 3 ms for 12 chunks, except
// step 4 whose 0.01 mm is below the noise
Observations with_courses(double tau) {
  Observations o;
  for (int k = 0; k < 13; ++k) {
    o.curve.load_kPa.push_back(5.0 + 5.0 * k);
    o.curve.settlement_mm.push_back(0.1 * k);
    o.curve.course.push_back(k == 0 ? HoldCourse{} : exponential(k == 4 ? 0.01 : 0.1, tau, 0.003, 12));
  }
  o.curve.course_base_s = 0.003;
  o.failure = {true, true, 60, 65};
  return o;
}

TEST(HoldCourse, RowsAtTwoFourAndEightWindowsAndTheSpreadFittedAndHeldOut) {
  const double tau = 0.006, w = 0.003;
  const Observations o = with_courses(tau);
  const auto f = make_features(o, Holdout{});
  std::vector<Feature> c;
  for (const auto& x : f)
    if (x.observable == "course_share") c.push_back(x);
  ASSERT_EQ(c.size(), 6u) << "2, 4 and 8 windows, each a fitted and a held-out row";
  for (std::size_t i = 0; i < 6; ++i) {
    const double t = (i < 2 ? 2 : i < 4 ? 4 : 8) * w;
    EXPECT_DOUBLE_EQ(c[i].window_s, t);
    EXPECT_EQ(c[i].held_out, i % 2 == 1);
    EXPECT_NEAR(c[i].observed, exact_share(tau, t, 12 * w), 1e-12);
    EXPECT_NEAR(c[i].sigma_obs, 0.0, 1e-12) << "every step the same: no sampling error";
  }
  EXPECT_EQ(c[0].step_loads_kPa, (std::vector<double>{10, 15, 20, 30, 35, 40, 45})) << "25 kPa: its 0.01 mm is noise";
  EXPECT_EQ(c[1].step_loads_kPa, (std::vector<double>{50, 55, 60})) << "the step after the observed failure is left out";
  EXPECT_TRUE(make_features(o, parse_holdout("last=0.333,course_share"))[12].held_out) << "held out by name";

  // a run with a slower course (tau 12 ms) at the same loads; its shares are its own courses'
  RunResult run;
  const Observations slow = with_courses(2 * tau);
  run.curve = slow.curve;
  run.curve.at_rest.assign(13, 1);
  run.failure = {true, true, 60, 65};
  const Eigen::VectorXd y = predict(f, run, 5.0);
  for (std::size_t k = 0; k < f.size(); ++k)
    if (f[k].observable == "course_share") {
      EXPECT_NEAR(y[static_cast<Eigen::Index>(k)], exact_share(2 * tau, f[k].window_s, 12 * w), 1e-12);
      EXPECT_LT(y[static_cast<Eigen::Index>(k)], f[k].observed) << "slower, so less by then";
    }
  // a candidate with a shorter time step reads its courses at its own chunk ends: the same times
  run.curve.course.assign(13, HoldCourse{});
  for (std::size_t k = 1; k < 13; ++k) run.curve.course[k] = exponential(0.1, tau, 0.5 * w, 24);
  const Eigen::VectorXd y2 = predict(f, run, 5.0);
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k].observable == "course_share") {
      EXPECT_NEAR(y2[static_cast<Eigen::Index>(k)], f[k].observed, 1e-12);
    }
  }
  // the spread rows: one fitted, one held out, over the course-share rows' steps, read on the base window
  std::vector<std::size_t> spread;
  for (std::size_t k = 0; k < f.size(); ++k)
    if (f[k].observable == "course_spread") spread.push_back(k);
  ASSERT_EQ(spread.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const Feature& x = f[spread[i]];
    EXPECT_EQ(x.held_out, i == 1);
    EXPECT_DOUBLE_EQ(x.window_s, w);
    EXPECT_EQ(x.step_loads_kPa, c[i].step_loads_kPa);
    EXPECT_NEAR(x.observed, course_spread_of(exponential(0.1, tau, w, 12), w), 1e-12);
    EXPECT_NEAR(y2[static_cast<Eigen::Index>(spread[i])], x.observed, 1e-12) << "the finer run read on the same grid";
  }
  EXPECT_TRUE(make_features(o, parse_holdout("last=0.333,course_spread"))[spread[0]].held_out) << "held out by name";
  // a run whose courses keep creeping spreads more
  for (std::size_t k = 1; k < 13; ++k) run.curve.course[k] = logarithmic(0.1, 0.5 * w, w, 12);
  const Eigen::VectorXd y3 = predict(f, run, 5.0);
  for (std::size_t k : spread) EXPECT_GT(y3[static_cast<Eigen::Index>(k)], f[k].observed + 1.0);
  run.curve.course.clear();
  EXPECT_NE(error_of([&] { predict(f, run, 5.0); }).find("hold courses (hold_course.csv) but the run compared has none"), std::string::npos);

  // the noise floor is the early share's, 0.02; the spread's 5 % of the observed
  const std::vector<Eigen::VectorXd> same(2, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(f.size())));
  const Eigen::VectorXd s = noise_sigma(f, same, 5.0, w);
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k].observable == "course_share") {
      EXPECT_NEAR(s[static_cast<Eigen::Index>(k)], 0.02, 1e-12);
    }
    if (f[k].observable == "course_spread") {
      EXPECT_NEAR(s[static_cast<Eigen::Index>(k)], 0.05 * f[k].observed, 1e-12);
    }
  }
}

// The rows of one group of steps average the same steps' courses: a step that settles slowly is slow
// at every window. Their variance without the floors is correlated as their values are from step to
// step, so one course counts once and not once per row.
TEST(HoldCourse, TheRowsOfOneGroupOfStepsAreCorrelatedAsTheirSteps) {
  Observations o = with_courses(0.006);
  for (std::size_t k = 1; k < 13; ++k) o.curve.course[k] = exponential(k == 4 ? 0.01 : 0.1, 0.003 + 0.0007 * static_cast<double>(k), 0.003, 12);
  const auto f = make_features(o, Holdout{});
  const Eigen::Index n = static_cast<Eigen::Index>(f.size());
  const std::vector<Eigen::VectorXd> seeds(3, Eigen::VectorXd::Zero(n));
  const Noise noise = noise_model(f, seeds, 5.0, 0.003);
  const Eigen::MatrixXd c = noise.covariance();
  ASSERT_EQ(c.rows(), n);
  EXPECT_TRUE((c - c.transpose()).cwiseAbs().maxCoeff() < 1e-15);
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(c).info(), Eigen::Success) << "positive definite";
  std::vector<Eigen::Index> fitted, held;
  for (Eigen::Index k = 0; k < n; ++k) {
    const Feature& x = f[static_cast<std::size_t>(k)];
    if (x.observable == "course_share" || x.observable == "course_spread") (x.held_out ? held : fitted).push_back(k);
  }
  ASSERT_EQ(fitted.size(), 4u);
  ASSERT_EQ(held.size(), 4u);
  ASSERT_EQ(f[static_cast<std::size_t>(fitted[0])].step_values.size(), 7u) << "the fitted steps: 10-45 kPa without 25";
  // Pearson's r of two rows' step values, times the share of each row's variance that is not floor
  const auto expected = [&](Eigen::Index a, Eigen::Index b) {
    const auto& u = f[static_cast<std::size_t>(a)].step_values;
    const auto& w = f[static_cast<std::size_t>(b)].step_values;
    double mu = 0, mw = 0;
    for (std::size_t i = 0; i < u.size(); ++i) mu += u[i] / static_cast<double>(u.size()), mw += w[i] / static_cast<double>(w.size());
    double suw = 0, suu = 0, sww = 0;
    for (std::size_t i = 0; i < u.size(); ++i) suw += (u[i] - mu) * (w[i] - mw), suu += (u[i] - mu) * (u[i] - mu), sww += (w[i] - mw) * (w[i] - mw);
    const double sa = f[static_cast<std::size_t>(a)].sigma_obs, sb = f[static_cast<std::size_t>(b)].sigma_obs;
    return suw / std::sqrt(suu * sww) * sa * sb;
  };
  for (std::size_t i = 0; i < fitted.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) EXPECT_NEAR(c(fitted[i], fitted[j]), expected(fitted[i], fitted[j]), 1e-15) << i << ", " << j;
  // slower steps have reached less at every window and spread more: shares correlate positively with
  // one another, the spread negatively with them
  EXPECT_GT(c(fitted[0], fitted[1]) / std::sqrt(c(fitted[0], fitted[0]) * c(fitted[1], fitted[1])), 0.5);
  EXPECT_LT(c(fitted[0], fitted[3]), 0.0) << "the spread (the fourth row) against the share at 2 windows";
  // ... so a residual along all three shares counts less than three independent rows would
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  for (std::size_t i = 0; i < 3; ++i) r[fitted[i]] = std::sqrt(c(fitted[i], fitted[i]));
  std::vector<bool> mask(static_cast<std::size_t>(n), false);
  for (std::size_t i = 0; i < 3; ++i) mask[static_cast<std::size_t>(fitted[i])] = true;
  EXPECT_LT(chi2(r, noise, mask), 0.7 * chi2(r, Noise(noise.sigma), mask));
  // the held-out group has 3 steps (50-60 kPa): too few to estimate a correlation, and the groups and
  // the settlement rows stay independent of each other
  for (std::size_t i = 0; i < held.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) EXPECT_EQ(c(held[i], held[j]), 0.0);
    for (Eigen::Index k : fitted) EXPECT_EQ(c(held[i], k), 0.0);
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    if (f[static_cast<std::size_t>(k)].observable != "settlement") continue;
    for (Eigen::Index q : fitted) EXPECT_EQ(c(k, q), 0.0);
  }
}

}  // namespace
}  // namespace demlab::gap
