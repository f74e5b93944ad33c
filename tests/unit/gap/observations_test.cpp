// The gap diagnosis's inputs without DEM runs: observation files (and their errors), the observable
// vector and its hold-time and early-share rows, and the JSON reader.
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

TEST(Observations, ReadsColumnsByNameAndTheFailureInterval) {
  const fs::path d = temp_dir("obs");
  write(d / "load_settlement.csv", "settlement_mm,extra,load_kPa,sigma_mm\n0,x,5,0.01\n0.5,y,10,0.02\n1.1,z,15,0.02\n9,w,20,0.5\n");
  write(d / "failure.json", "{\"failure_kPa_min\": 15, \"failure_kPa_max\": 20}");
  const Observations o = read_observations(d.string());
  ASSERT_EQ(o.curve.load_kPa.size(), 4u);
  EXPECT_EQ(o.curve.load_kPa[2], 15);
  EXPECT_EQ(o.curve.settlement_mm[2], 1.1);
  EXPECT_EQ(o.curve.sigma_mm[3], 0.5);
  EXPECT_TRUE(o.failure.detected);
  EXPECT_EQ(o.failure.max_kPa, 20);
  // a spreadsheet's export: byte-order mark, CRLF line ends, spaces after the commas, a blank line
  write(d / "load_settlement.csv", "\xEF\xBB\xBFload_kPa, settlement_mm\r\n5, 0\r\n\r\n10, 0.5\r\n15, 1.1\r\n");
  const Observations x = read_observations(d.string());
  ASSERT_EQ(x.curve.load_kPa.size(), 3u);
  EXPECT_EQ(x.curve.settlement_mm[2], 1.1);
}

// The LIGGGHTS reference case a ends with its failing step (+8.6 mm at 61.8 kPa after steps of about
// 0.1 mm); without a converged column that row would be compared as a settlement at rest, so it is named
TEST(Observations, APlungeWithoutConvergedIsNamedAsAWarning) {
  const fs::path d = temp_dir("plunge");
  std::string csv = "load_kPa,settlement_mm\n";
  for (int k = 0; k < 10; ++k) csv += std::to_string(40.0 + 2 * k) + "," + std::to_string(3.0 + 0.1 * k + (k >= 6 ? 0.8 : 0.0)) + "\n";
  write(d / "load_settlement.csv", csv + "61.8,13.42\n");
  const Observations o = read_observations(d.string());
  ASSERT_EQ(o.warnings.size(), 1u) << "the re-seated 0.8 mm collapse at 52 kPa is data, the 8.5 mm plunge is not";
  EXPECT_NE(o.warnings[0].find("load_settlement.csv"), std::string::npos) << o.warnings[0];
  EXPECT_NE(o.warnings[0].find("61.8 kPa"), std::string::npos) << o.warnings[0];
  EXPECT_NE(o.warnings[0].find("converged = 0"), std::string::npos) << o.warnings[0];
  EXPECT_EQ(plunge_steps(o.curve), std::vector<std::size_t>{10});
  // marked as not at rest, it is the observer's statement, and nothing is said
  std::string marked = "load_kPa,settlement_mm,converged\n";
  for (int k = 0; k < 10; ++k) marked += std::to_string(40.0 + 2 * k) + "," + std::to_string(3.0 + 0.1 * k) + ",1\n";
  write(d / "load_settlement.csv", marked + "61.8,13.42,0\n");
  EXPECT_TRUE(read_observations(d.string()).warnings.empty());
}

TEST(Observations, BadFilesNameTheFileLineAndColumn) {
  const fs::path d = temp_dir("bad");
  EXPECT_NE(error_of([&] { read_observations((d / "nope").string()); }).find("not a folder"), std::string::npos);
  EXPECT_NE(error_of([&] { read_observations(d.string()); }).find("load_settlement.csv"), std::string::npos);
  write(d / "load_settlement.csv", "load,settlement\n1,2\n");
  EXPECT_NE(error_of([&] { read_observations(d.string()); }).find("load_kPa and settlement_mm"), std::string::npos);
  write(d / "load_settlement.csv", "load_kPa,settlement_mm\n5,0\n10,abc\n15,1\n");
  const std::string e = error_of([&] { read_observations(d.string()); });
  EXPECT_NE(e.find("load_settlement.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("settlement_mm"), std::string::npos) << e;
  write(d / "load_settlement.csv", "load_kPa,settlement_mm\n5,0\n4,1\n15,1\n");
  EXPECT_NE(error_of([&] { read_observations(d.string()); }).find("does not increase"), std::string::npos);
  write(d / "load_settlement.csv", "load_kPa,settlement_mm\n5,0\n10,1\n15,2\n");
  write(d / "failure.json", "{\"failure_kPa_min\": 30, \"failure_kPa_max\": 20}");
  EXPECT_NE(error_of([&] { read_observations(d.string()); }).find("min <= max"), std::string::npos);
  write(d / "failure.json", "{\"failure_kPa_min\": 30,");
  EXPECT_NE(error_of([&] { read_observations(d.string()); }).find("failure.json:1: invalid JSON"), std::string::npos);
}


TEST(Features, DefaultHoldoutIsTheLastThirdOfTheLoadSteps) {
  const Observations o = synthetic(10, 45);   // loads 5..50, failure 45-50
  const auto f = make_features(o, Holdout{});
  ASSERT_EQ(f.size(), 10u);                   // 9 settlements (step 0 is the zero) + failure load
  int held = 0;
  for (std::size_t k = 0; k < 9; ++k) held += f[k].held_out;
  EXPECT_EQ(held, 3);                         // ceil(9 / 3)
  EXPECT_TRUE(f[8].held_out && f[7].held_out && f[6].held_out && !f[5].held_out);
  EXPECT_FALSE(f[9].held_out) << "the failure load is fitted unless --holdout names it";
  EXPECT_EQ(f[9].observable, "failure_load");
  EXPECT_TRUE(make_features(o, parse_holdout("last=0.333,failure_load"))[9].held_out);
  EXPECT_DOUBLE_EQ(f[9].observed, 47.5);
  EXPECT_EQ(f[0].stage, "elastic");           // 10 kPa <= 22.5
  EXPECT_EQ(f[5].stage, "approach");          // 35 kPa
  EXPECT_EQ(f[8].stage, "failure");           // 50 kPa > 45
  const auto g = make_features(o, parse_holdout("above=30"));
  EXPECT_FALSE(g[4].held_out);                // 30 kPa
  EXPECT_TRUE(g[5].held_out);
  EXPECT_TRUE(g[9].held_out);                 // the failure load, 47.5 kPa, is above 30 too
  EXPECT_NE(error_of([] { parse_holdout("last=2"); }).find("last=F"), std::string::npos);
  EXPECT_NE(error_of([] { parse_holdout("bogus"); }).find("unknown item"), std::string::npos);
  EXPECT_NE(error_of([] { parse_holdout("last=abc"); }).find("last=F"), std::string::npos) << "a typo is not last=0";
  EXPECT_NE(error_of([] { parse_holdout("above=30kPa"); }).find("above=P"), std::string::npos);
}

TEST(Features, PredictInterpolatesAndCensors) {
  const Observations o = synthetic(5, 20);
  const auto f = make_features(o, Holdout{});
  RunResult run;
  run.curve.load_kPa = {5, 10, 20};
  run.curve.settlement_mm = {1.0, 2.0, 6.0};
  run.failure = {true, true, 10, 20};
  run.last_load_kPa = 20;
  const Eigen::VectorXd y = predict(f, run, 5.0);
  EXPECT_DOUBLE_EQ(y[0], 1.0);   // 10 kPa: 2 - 1
  EXPECT_DOUBLE_EQ(y[1], 3.0);   // 15 kPa: interpolated 4 - 1
  EXPECT_DOUBLE_EQ(y[3], 5.0);   // 25 kPa: beyond the run's last load -> its last settlement
  EXPECT_DOUBLE_EQ(y[4], 15.0);  // failure midpoint
  run.failure.detected = false;
  EXPECT_DOUBLE_EQ(predict(f, run, 5.0)[4], 20.0);  // censored at the last load
  // a run's collapse (converged = 0, where the stop rule fired) is no settlement at rest: the loads at
  // and beyond it are compared with the last settlement at rest, and the failure load carries the rest
  run.failure.detected = true;
  run.curve.at_rest = {1, 1, 0};
  const Eigen::VectorXd z = predict(f, run, 5.0);
  EXPECT_DOUBLE_EQ(z[0], 1.0);   // 10 kPa, at rest
  EXPECT_DOUBLE_EQ(z[1], 1.0);   // 15 kPa: towards the collapse, the last settlement at rest
  EXPECT_DOUBLE_EQ(z[3], 1.0);   // 25 kPa
  EXPECT_DOUBLE_EQ(z[4], 15.0);  // the failure load as before
}

// An uncapped baseline is compared as a capped run would report it: a failure beyond the cap's last
// ladder load becomes a hold there; one below it stays; settlements are untouched.
TEST(Features, CensorAtTheCapLikeACappedRun) {
  const Observations o = synthetic(5, 20);
  const auto f = make_features(o, Holdout{});
  RunResult run;
  run.curve.load_kPa = {5, 10, 20, 30, 40};
  run.curve.settlement_mm = {1.0, 2.0, 6.0, 7.0, 9.0};
  run.failure = {true, true, 30, 40};
  run.last_load_kPa = 40;
  Eigen::VectorXd y = predict(f, run, 5.0);
  ASSERT_DOUBLE_EQ(y[4], 35.0);
  const Eigen::VectorXd raw = y;
  censor_at(y, f, run, 25.0);   // the capped run would hold 20 kPa, its last load at or below 25
  EXPECT_DOUBLE_EQ(y[4], 20.0);
  EXPECT_EQ(y.head(4), raw.head(4));
  y = raw;
  censor_at(y, f, run, 40.0);   // seen below the cap
  EXPECT_DOUBLE_EQ(y[4], 35.0);
  y = raw;
  censor_at(y, f, run, 0.0);    // no cap
  EXPECT_DOUBLE_EQ(y[4], 35.0);
  run.failure.detected = false;   // held the whole ladder, capped at 30: holds 30
  y = predict(f, run, 5.0);
  censor_at(y, f, run, 30.0);
  EXPECT_DOUBLE_EQ(y[4], 30.0);
}

// The seed spread is pooled over +-2 load steps: a collapse one seed has at one load widens the band
// of its neighbours, not of rows further away, and not of the failure load.
TEST(Features, SeedSpreadIsPooledOverNeighbouringLoads) {
  const Observations o = synthetic(10, 45);
  const auto f = make_features(o, Holdout{});
  Eigen::VectorXd a = Eigen::VectorXd::Zero(10), b = Eigen::VectorXd::Zero(10);
  b[4] = 2.0;   // one seed collapses at row 4 (+2 mm), the other does not
  const Eigen::VectorXd s = noise_sigma(f, {a, b}, 2.0);
  const double spread = std::sqrt(2.0);   // sample sd of {0, 2}
  for (int k : {2, 3, 4, 5, 6}) EXPECT_GE(s[k], spread) << k;
  EXPECT_LT(s[1], 0.1);
  EXPECT_LT(s[7], 0.2);
  EXPECT_DOUBLE_EQ(s[9], std::hypot(5.0 / std::sqrt(12.0), 1.0));   // the failure load: its interval and half a step only
}

// Hold times: a demlab results folder gives them through its clock (sim_time_s, with the hold chunk
// from chunks); an observation folder through hold_s. They enter as one robust mean over the fitted
// steps and one over the held-out steps, each up to the observed failure.
TEST(HoldTimes, ReadFromTheRunClockOrGivenOneRowFittedOneHeldOut) {
  const fs::path d = temp_dir("hold");
  write(d / "load_settlement.csv", "step,load_kPa,settlement_mm,chunks,sim_time_s\n0,5,0,20,1.0\n1,10,0.1,5,1.5\n2,15,0.2,4,1.9\n");
  write(d / "summary.json", "{\"complete\": true, \"failure\": {\"detected\": false}, \"last_load_kPa\": 15}");
  const RunResult r = read_run(d.string());
  ASSERT_EQ(r.curve.hold_s.size(), 3u);
  EXPECT_DOUBLE_EQ(r.curve.hold_s[1], 0.5);
  EXPECT_NEAR(r.curve.hold_s[2], 0.4, 1e-12);
  EXPECT_NEAR(r.curve.hold_resolution_s, 0.1, 1e-12);   // 0.5 s / 5 chunks, 0.4 s / 4 chunks
  write(d / "load_settlement.csv", "step,load_kPa,settlement_mm,sim_time_s\n0,5,0,1.0\n1,10,0.1,0.9\n");
  EXPECT_NE(error_of([&] { read_run(d.string()); }).find("sim_time_s = 0.9 does not increase"), std::string::npos);
  write(d / "load_settlement.csv", "load_kPa,settlement_mm,hold_s\n5,0,0\n10,0.1,0\n");
  EXPECT_NE(error_of([&] { read_run(d.string()); }).find("hold_s = 0 must be > 0"), std::string::npos);

  // 13 steps, loads 5..65, failure 60-65: elastic <= 30 kPa (steps 1-5), approach 35-60 (6-11), failure 65
  // (12); the last third (4 steps: 50-65) held out
  Observations o = synthetic(13, 60);
  o.curve.hold_s.assign(13, 0.01);
  o.curve.hold_s[3] = 1.0;   // one collapse among the fitted holds
  o.curve.hold_s[12] = 5.0;  // the failure's own hold
  const auto f = make_features(o, Holdout{});
  std::vector<Feature> hold;
  for (const auto& x : f)
    if (x.observable == "hold_time") hold.push_back(x);
  ASSERT_EQ(hold.size(), 2u);
  EXPECT_FALSE(hold[0].held_out);
  EXPECT_DOUBLE_EQ(hold[0].load_from_kPa, 10);
  EXPECT_DOUBLE_EQ(hold[0].load_kPa, 45);
  EXPECT_EQ(hold[0].stage, "elastic");   // 5 of its 8 steps
  EXPECT_DOUBLE_EQ(hold[0].observed, 0.01) << "the interquartile mean ignores the one long hold";
  EXPECT_DOUBLE_EQ(hold[0].sigma_obs, 0.0) << "and so does its standard error (winsorized)";
  EXPECT_TRUE(hold[1].held_out);
  EXPECT_DOUBLE_EQ(hold[1].load_from_kPa, 50);
  EXPECT_DOUBLE_EQ(hold[1].load_kPa, 60) << "the hold after the observed failure is not a hold to rest";
  EXPECT_EQ(hold[1].stage, "approach");
  EXPECT_DOUBLE_EQ(hold[1].observed, 0.01);
  EXPECT_TRUE(make_features(o, parse_holdout("last=0.333,hold_time"))[12].held_out);

  // the model: its holds at the row's loads, its failing step left out; a run that failed before the
  // row's loads gives its last 3 holds
  RunResult run;
  for (int k = 0; k < 9; ++k) {
    run.curve.load_kPa.push_back(5.0 + 5.0 * k);
    run.curve.settlement_mm.push_back(0.1 * k);
    run.curve.hold_s.push_back(k < 6 ? 0.02 : 0.5);
  }
  run.curve.hold_s[8] = 9.0;   // the collapse at 45 kPa
  run.failure = {true, true, 40, 45};
  run.last_load_kPa = 45;
  const Eigen::VectorXd y = predict(f, run, 5.0);
  const std::size_t h0 = 12;   // 12 settlement rows come first
  EXPECT_DOUBLE_EQ(y[h0], (4 * 0.02 + 0.5) / 5);   // steps 1-7 (10-40 kPa), the middle 5 of 7
  EXPECT_DOUBLE_EQ(y[h0 + 1], 0.5);                 // 50-60 kPa: failed before; steps 5-7, median
  run.curve.hold_s.clear();
  EXPECT_NE(error_of([&] { predict(f, run, 5.0); }).find("hold times"), std::string::npos);

  // the noise floor: half the model's hold chunk, or 5 % of the observed hold
  const std::vector<Eigen::VectorXd> same(2, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(f.size())));
  const Eigen::VectorXd s = noise_sigma(f, same, 5.0, 0.004);
  EXPECT_DOUBLE_EQ(s[h0], 0.002);
  EXPECT_DOUBLE_EQ(noise_sigma(f, same, 5.0, 0.0)[h0], 0.0005);
}

// Early shares: the share of each step's settlement that came in the first hold chunk (first_chunk_mm
// over the step's increment), which viscous drag lowers and creep raises. A demlab results folder's
// window is its hold chunk; an observation folder states it (first_chunk_s). One robust mean over the
// fitted and one over the held-out steps, up to the observed failure, over the steps whose increment
// stands out of the measurement noise.
TEST(EarlyShare, OneRowFittedOneHeldOutOverTheStepsAboveTheNoise) {
  const fs::path d = temp_dir("early");
  write(d / "load_settlement.csv", "step,load_kPa,settlement_mm,chunks,sim_time_s,first_chunk_mm\n0,5,0,20,1.0,0.3\n1,10,0.1,5,1.5,0.05\n");
  write(d / "summary.json", "{\"complete\": true, \"failure\": {\"detected\": false}, \"last_load_kPa\": 10}");
  const RunResult r = read_run(d.string());
  EXPECT_NEAR(r.curve.first_chunk_s, 0.1, 1e-12) << "a run's window is its hold chunk";
  write(d / "load_settlement.csv", "load_kPa,settlement_mm,first_chunk_mm\n5,0,0\n10,0.1,0.05\n");
  EXPECT_NE(error_of([&] { read_run(d.string()); }).find("first_chunk_mm needs first_chunk_s"), std::string::npos);
  write(d / "load_settlement.csv", "load_kPa,settlement_mm,first_chunk_mm,first_chunk_s\n5,0,0,0.003\n10,0.1,0.05,0.004\n");
  EXPECT_NE(error_of([&] { read_run(d.string()); }).find("first_chunk_s = 0.004 differs"), std::string::npos);

  // 13 steps, loads 5..65, failure 60-65; the last third (50-65 kPa) held out. Increments 0.1 mm with
  // sigma 0.02 mm per reading (the increment's 0.028 mm: threshold 0.057 mm), except step 4 (0.04 mm)
  Observations o = synthetic(13, 60);
  o.curve.sigma_mm.assign(13, 0.02);
  for (int k = 4; k < 13; ++k) o.curve.settlement_mm[static_cast<std::size_t>(k)] -= 0.06;
  o.curve.first_chunk_mm.assign(13, 0.05);   // share 0.5
  o.curve.first_chunk_mm[4] = 0.04;          // share 1 on a 0.04 mm increment: below the noise, left out
  o.curve.first_chunk_mm[2] = 0.09;          // one outlier among the fitted steps (share 0.9)
  o.curve.first_chunk_s = 0.003;
  const auto f = make_features(o, Holdout{});
  std::vector<Feature> e;
  for (const auto& x : f)
    if (x.observable == "early_share") e.push_back(x);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_FALSE(e[0].held_out);
  EXPECT_EQ(e[0].step_loads_kPa, (std::vector<double>{10, 15, 20, 30, 35, 40, 45})) << "25 kPa: its 0.04 mm is noise";
  EXPECT_DOUBLE_EQ(e[0].observed, 0.5) << "the interquartile mean ignores the one outlier";
  EXPECT_TRUE(e[1].held_out);
  EXPECT_EQ(e[1].step_loads_kPa, (std::vector<double>{50, 55, 60})) << "the step after the observed failure is left out";
  EXPECT_DOUBLE_EQ(e[1].window_s, 0.003);
  const auto all_out = make_features(o, parse_holdout("last=0.333,early_share"));
  ASSERT_EQ(all_out[12].observable, "early_share") << "one group: every step is held out";
  EXPECT_TRUE(all_out[12].held_out);
  EXPECT_EQ(all_out[13].observable, "failure_load");

  // the model: its shares at the row's step loads; a run that failed before them gives its last 3
  RunResult run;
  for (int k = 0; k < 9; ++k) {
    run.curve.load_kPa.push_back(5.0 + 5.0 * k);
    run.curve.settlement_mm.push_back(0.2 * k);
    run.curve.first_chunk_mm.push_back(k < 5 ? 0.06 : 0.12);   // shares 0.3, then 0.6
  }
  run.curve.first_chunk_s = 0.003;
  run.curve.at_rest.assign(9, 1);
  run.curve.at_rest[8] = 0;   // the collapse at 45 kPa: no share
  run.failure = {true, true, 40, 45};
  run.last_load_kPa = 45;
  const std::size_t e0 = 12;   // after the 12 settlement rows (no hold times)
  const Eigen::VectorXd y = predict(f, run, 5.0);
  EXPECT_DOUBLE_EQ(y[e0], 0.45) << "the row's 7 loads: 45 kPa did not come to rest, of the other 6 (0.3 x 3, 0.6 x 3) the middle 4";
  EXPECT_DOUBLE_EQ(y[e0 + 1], 0.6) << "failed before 50 kPa: its last 3 steps at rest";
  run.curve.first_chunk_s = 0.002841;   // a stiffer candidate's shorter step: its own chunk is compared
  EXPECT_DOUBLE_EQ(predict(f, run, 5.0)[e0], 0.45);
  run.curve.first_chunk_s = 0.0061;     // beyond a factor of 2: not the same observable
  EXPECT_NE(error_of([&] { predict(f, run, 5.0); }).find("hold chunk"), std::string::npos);
  run.curve.first_chunk_mm.clear();
  EXPECT_NE(error_of([&] { predict(f, run, 5.0); }).find("first_chunk_mm"), std::string::npos);

  // the noise: the observation's own sampling error, the seeds' spread and a floor of 0.02
  const std::vector<Eigen::VectorXd> same(2, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(f.size())));
  EXPECT_NEAR(noise_sigma(f, same, 5.0, 0.003)[e0], std::hypot(0.02, e[0].sigma_obs), 1e-15);
  EXPECT_GT(e[0].sigma_obs, 0.0) << "the outlier is winsorized, not gone";
}

// A cached run from an older demlab lacks columns the diagnosis now reads; the cache redoes such runs.
TEST(EarlyShare, ARunWithoutTheColumnsTheDiagnosisReadsIsNamed) {
  const fs::path d = temp_dir("columns");
  write(d / "load_settlement.csv", "step,load_kPa,settlement_mm,converged,chunks,force_ratio,sim_time_s\n0,5,0,1,20,1,0.3\n");
  EXPECT_EQ(missing_run_columns(d.string()), "first_chunk_mm");
  write(d / "load_settlement.csv", "step,load_kPa,settlement_mm,converged,chunks,sim_time_s,first_chunk_mm\n0,5,0,1,20,0.3,0.1\n");
  EXPECT_EQ(missing_run_columns(d.string()), "");
  EXPECT_EQ(missing_run_columns((d / "nothing").string()), "load_settlement.csv");
}

// A demlab results folder as observations: the step it stopped on (converged = 0, the collapse) is not
// a settlement at rest, so it is no settlement row; the failure load row carries it.
TEST(Features, TheCollapseATestStoppedOnIsNoSettlementRow) {
  const fs::path d = temp_dir("rest");
  write(d / "load_settlement.csv",
        "step,load_kPa,settlement_mm,converged,chunks\n0,5,0,1,20\n1,10,0.1,1,5\n2,15,0.2,1,5\n3,20,0.3,1,6\n4,25,9.0,0,60\n");
  write(d / "summary.json", "{\"complete\": true, \"failure\": {\"detected\": true, \"load_before_kPa\": 20, \"load_after_kPa\": 25}}");
  const Observations o = read_observations(d.string());
  EXPECT_EQ(o.source, "demlab run");
  ASSERT_EQ(o.curve.at_rest.size(), 5u);
  const auto f = make_features(o, Holdout{});
  ASSERT_EQ(f.size(), 4u);   // 10, 15, 20 kPa and the failure load
  EXPECT_DOUBLE_EQ(f[2].load_kPa, 20);
  EXPECT_EQ(f[3].observable, "failure_load");
  EXPECT_DOUBLE_EQ(f[3].observed, 22.5);
  EXPECT_TRUE(f[2].held_out && !f[1].held_out) << "the last third of the 3 rows compared";
  write(d / "load_settlement.csv", "load_kPa,settlement_mm,converged\n5,0,1\n10,0.1,yes\n");
  EXPECT_NE(error_of([&] { read_observations(d.string()); }).find("converged = 'yes' must be 0 or 1"), std::string::npos);
}

TEST(HoldTimes, InterquartileMean) {
  EXPECT_TRUE(std::isnan(interquartile_mean({})));
  EXPECT_DOUBLE_EQ(interquartile_mean({3, 1, 100}), 3);
  EXPECT_DOUBLE_EQ(interquartile_mean({1, 2, 3, 100}), 2.5);          // drops 1 and 100
  EXPECT_DOUBLE_EQ(interquartile_mean({5, 5, 5, 5, 5, 5, 5, 90}), 5);  // drops the lowest and highest 2
}

TEST(HoldTimes, InterquartileMeanStandardError) {
  EXPECT_DOUBLE_EQ(interquartile_mean_se({}), 0.0);
  EXPECT_DOUBLE_EQ(interquartile_mean_se({7, 7, 7, 7, 7}), 0.0);
  // 1..8: winsorized {3,3,3,4,5,6,6,6}, s = sqrt(14/7), over (4/8) sqrt(8): exactly 1
  EXPECT_NEAR(interquartile_mean_se({8, 1, 7, 2, 6, 3, 5, 4}), 1.0, 1e-12);
  // it estimates the interquartile mean's own scatter: 12 normal holds, 4000 times over (and for
  // heavy-tailed holds, a Student t with 3 degrees of freedom, where the plain mean's error would be
  // far larger); the average estimate within 15 % of the scatter of the means
  std::mt19937_64 rng(7);
  for (const bool heavy : {false, true}) {
    std::normal_distribution<double> nd(10.0, 2.0);
    std::student_t_distribution<double> td(3.0);
    std::vector<double> means;
    double se = 0;
    const int reps = 4000;
    for (int r = 0; r < reps; ++r) {
      std::vector<double> v;
      for (int k = 0; k < 12; ++k) v.push_back(heavy ? 10.0 + 2.0 * td(rng) : nd(rng));
      means.push_back(interquartile_mean(v));
      se += interquartile_mean_se(v) / reps;
    }
    double m = 0, q = 0;
    for (double x : means) m += x / reps;
    for (double x : means) q += (x - m) * (x - m) / (reps - 1);
    EXPECT_NEAR(se / std::sqrt(q), 1.0, 0.15) << (heavy ? "t(3)" : "normal");
  }
}

TEST(JsonRead, ParsesNestedValuesAndReportsTheLine) {
  const JsonValue j = parse_json("{\"a\": {\"b\": [1, 2.5e3, true, null, \"x\\\"y\"]}, \"c\": -0.5, \"ok\": false}", "t.json");
  EXPECT_DOUBLE_EQ(j.number_or("c", 0), -0.5);
  EXPECT_FALSE(j.bool_or("ok", true));
  const JsonValue* b = j.at("a.b");
  ASSERT_TRUE(b && b->is_array());
  EXPECT_DOUBLE_EQ(b->items[1].number, 2500);
  EXPECT_EQ(b->items[4].string, "x\"y");
  EXPECT_EQ(j.at("a.z"), nullptr);
  EXPECT_NE(error_of([] { parse_json("{\n\"a\": 1,\n\"b\" 2}", "f.json"); }).find("f.json:3"), std::string::npos);
  EXPECT_NE(error_of([] { parse_json("[1, 2] x", "g.json"); }).find("after the JSON value"), std::string::npos);
}

}  // namespace
}  // namespace demlab::gap
