// The load-controller's failure criterion on recorded curves: LIGGGHTS case a (the reference run of
// tests/data/liggghts/results/case_a_detail.csv) must fail at 61.80 kPa, between 59.84 and 61.80,
// and nowhere before; a local collapse that re-seats is not a failure; the settlement limit is.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/loading.hpp"

namespace {

using demlab::ctl::FailureCriterion;
using demlab::ctl::LoadRecord;
using demlab::ctl::StepRecord;

StepRecord step(int k, double p, double s_mm, bool conv, double ratio = 1.0, bool stopped = false) {
  StepRecord r;
  r.index = k;
  r.load_kPa = p;
  r.settlement_m = s_mm * 1e-3;
  r.converged = conv;
  r.force_ratio = ratio;
  r.stopped = stopped;
  r.chunks = conv ? 5 : 60;
  return r;
}

TEST(FailureCriterion, LiggghtsCaseAFailsAtItsPlunge) {
  std::ifstream f(std::string(DEMLAB_LIGGGHTS_DATA_DIR) + "/results/case_a_detail.csv");
  ASSERT_TRUE(f) << "tests/data/liggghts/results/case_a_detail.csv missing";
  std::string line;
  std::getline(f, line);
  LoadRecord rec;
  int k = 0;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::vector<double> c;
    for (std::string v; std::getline(ss, v, ',');) c.push_back(std::stod(v));
    // load, settlement, from contact, z, F target, F mean last chunk, dz last chunk um, chunks, ...
    const bool converged = c[7] < 60;
    rec.add(step(k, c[0], c[2], converged, c[5] / c[4]));
    if (k < 5) {
      EXPECT_FALSE(rec.verdict().detected);
    }
    ++k;
  }
  ASSERT_TRUE(rec.verdict().detected);
  EXPECT_NEAR(rec.verdict().load_after_kPa, 61.803, 1e-9);
  EXPECT_NEAR(rec.verdict().load_before_kPa, 59.841, 1e-9);
  EXPECT_EQ(rec.verdict().step_index, k - 1);
  EXPECT_NE(rec.verdict().reason.find("38 %"), std::string::npos) << rec.verdict().reason;
  EXPECT_TRUE(rec.finished());
}

TEST(FailureCriterion, ReseatedCollapseIsNotAFailure) {
  LoadRecord rec;
  double s = 0;
  for (int k = 0; k < 10; ++k) rec.add(step(k, 5 + 2 * k, s += 0.1, true));
  rec.add(step(10, 25, s += 4.0, true));  // +4 mm but back in equilibrium (LIGGGHTS full scale, 69.65 kPa)
  EXPECT_FALSE(rec.verdict().detected);
  rec.add(step(11, 27, s += 0.1, false, 0.99));  // capped while creeping on trend: still no failure
  EXPECT_FALSE(rec.verdict().detected);
  EXPECT_FALSE(rec.finished());
}

TEST(FailureCriterion, BlownUpIncrementWithoutEquilibriumIsAFailure) {
  FailureCriterion c;
  c.increment_factor = 5;
  LoadRecord rec(c);
  double s = 0;
  for (int k = 0; k < 6; ++k) rec.add(step(k, 5 + 2 * k, s += 0.1, true));
  rec.add(step(6, 17, s += 0.45, false, 0.95));  // 4.5x the trend: not yet
  EXPECT_FALSE(rec.verdict().detected);
  rec.add(step(7, 19, s += 0.6, false, 0.95));   // 6x: failure between the last converged load and 19
  ASSERT_TRUE(rec.verdict().detected);
  EXPECT_DOUBLE_EQ(rec.verdict().load_before_kPa, 15.0);
  EXPECT_DOUBLE_EQ(rec.verdict().load_after_kPa, 19.0);
  EXPECT_NEAR(rec.verdict().settlement_mm, s - 0.1, 1e-9);  // from the end of step 0
}

TEST(FailureCriterion, SettlementLimitAndPostFailureSteps) {
  FailureCriterion c;
  c.post_failure_steps = 2;
  LoadRecord rec(c);
  rec.add(step(0, 5, 0.1, true));
  rec.add(step(1, 7, 0.2, true));
  rec.add(step(2, 9, 3.0, false, 0.5));  // plunging: the grains carry half the target
  ASSERT_TRUE(rec.verdict().detected);
  EXPECT_FALSE(rec.finished());  // two more steps wanted after the failure
  rec.add(step(3, 11, 6.0, false, 0.9));
  EXPECT_FALSE(rec.finished());
  rec.add(step(4, 13, 9.0, false, 0.9));
  EXPECT_TRUE(rec.finished());
  EXPECT_DOUBLE_EQ(rec.verdict().load_after_kPa, 9.0);  // the first failure stays the verdict

  LoadRecord lim(c);  // a hold stopped at the settlement limit is a failure and ends the run at once
  lim.add(step(0, 5, 0.1, true));
  lim.add(step(1, 7, 13.0, false, 0.9, /*stopped=*/true));
  ASSERT_TRUE(lim.verdict().detected);
  EXPECT_NE(lim.verdict().reason.find("stop limit"), std::string::npos);
  EXPECT_TRUE(lim.finished());
}

TEST(LoadRecord, ReplayedIndexIsRecordedOnceAndTruncateReassesses) {
  LoadRecord rec;
  EXPECT_TRUE(rec.add(step(0, 5, 0.5, true)));
  EXPECT_FALSE(rec.add(step(0, 5, 0.5, true)));
  EXPECT_EQ(rec.steps().size(), 1u);
  rec.add(step(1, 7, 0.7, true));
  rec.add(step(2, 9, 20, false, 0.1));
  EXPECT_TRUE(rec.verdict().detected);
  rec.truncate(2);
  EXPECT_FALSE(rec.verdict().detected);
  EXPECT_NEAR(rec.relative_settlement_mm(1), 0.2, 1e-12);
  EXPECT_EQ(demlab::ctl::csv_header().rfind("step,load_kPa,settlement_mm", 0), 0u);
}

}  // namespace
