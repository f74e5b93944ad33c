// The library's plan: which runs a build makes, in which order, and the candidates' load cap.
#include <gtest/gtest.h>

#include "library/plan.hpp"

namespace demlab::gap::library {

namespace {
Candidate cand(const std::string& name, double base, double lo, double hi) {
  Candidate c;
  c.name = name;
  c.baseline = base, c.lo = lo, c.hi = hi;
  return c;
}
}  // namespace

TEST(LibraryPlan, AnAbsentEffectRunsUpOnlyAParameterBothWays) {
  EXPECT_EQ(directions(cand("buoyancy", 0, 0, 873)), (std::vector<int>{+1}));
  EXPECT_EQ(directions(cand("friction", 0.59, 0.05, 1.2)), (std::vector<int>{+1, -1}));
  EXPECT_EQ(directions(cand("at_top", 1.0, 0.0, 1.0)), (std::vector<int>{-1}));
}

TEST(LibraryPlan, MagnitudesAreANinthAThirdAndAllOfTheSpan) {
  const Candidate f = cand("friction", 0.59, 0.05, 1.2);
  const auto up = magnitudes(f, +1), down = magnitudes(f, -1);
  ASSERT_EQ(up.size(), 3u);
  EXPECT_NEAR(up[0], 0.59 + 0.61 / 9, 1e-12);
  EXPECT_NEAR(up[1], 0.59 + 0.61 / 3, 1e-12);
  EXPECT_EQ(up[2], 1.2);   // the range's end exactly
  EXPECT_NEAR(down[0], 0.59 - 0.54 / 9, 1e-12);
  EXPECT_EQ(down[2], 0.05);
  EXPECT_THROW(magnitudes(f, 0), std::invalid_argument);
}

TEST(LibraryPlan, BaselineFirstThenSeedMajor) {
  const std::vector<Candidate> cat = {cand("buoyancy", 0, 0, 873), cand("friction", 0.59, 0.05, 1.2)};
  const auto p = plan(cat, 3);
  // 3 baseline runs, then per seed 3 + 6 candidate points
  ASSERT_EQ(p.size(), 3u + 3u * 9u);
  for (int s = 0; s < 3; ++s) EXPECT_TRUE(p[static_cast<std::size_t>(s)].is_baseline());
  for (std::size_t k = 3; k < p.size(); ++k) {
    EXPECT_FALSE(p[k].is_baseline());
    EXPECT_EQ(p[k].seed, static_cast<int>((k - 3) / 9)) << "run " << k;   // seed 0's points, then seed 1's
  }
  EXPECT_THROW(plan(cat, 0), std::invalid_argument);
  // more baseline seeds: the baseline on seeds 0-8 first, the candidates still on seeds 0-2 only
  const auto q = plan(cat, 3, 9);
  ASSERT_EQ(q.size(), 9u + 3u * 9u);
  for (int s = 0; s < 9; ++s) EXPECT_TRUE(q[static_cast<std::size_t>(s)].is_baseline() && q[static_cast<std::size_t>(s)].seed == s);
  for (std::size_t k = 9; k < q.size(); ++k) EXPECT_LT(q[k].seed, 3);
  EXPECT_EQ(plan(cat, 3, 2).size(), p.size());   // never fewer than the candidates'
}

TEST(LibraryPlan, TheCapIsTwoAndAHalfTimesTheHighestBaselineFailureOnTheLadder) {
  const std::vector<double> ladder = {10, 20, 30, 40, 150, 160, 170};
  EXPECT_EQ(load_cap({50, 60, 55}, ladder), 150);   // 2.5 x 60 = 150 exactly
  EXPECT_EQ(load_cap({61}, ladder), 160);           // 152.5: the next load up
  EXPECT_EQ(load_cap({100}, ladder), 170);          // beyond the ladder: its top
  EXPECT_THROW(load_cap({}, ladder), std::invalid_argument);
}

}  // namespace demlab::gap::library

