// The emulator's pieces: the shrunk covariance, the shape-preserving interpolation, and the emulator's
// paired-difference response and its uncertainty.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Eigenvalues>

#include "emulator/emulator.hpp"
#include "emulator/pchip.hpp"
#include "emulator/shrinkage.hpp"
#include "util/errors.hpp"

namespace demlab::gap::emulator {

using Eigen::VectorXd;

TEST(Shrinkage, ACommonModeIsKeptSpuriousCorrelationIsNot) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 1);
  std::vector<VectorXd> ind, cor;
  for (int s = 0; s < 8; ++s) {
    VectorXd a(30), b(30);
    const double common = n(rng);
    for (int k = 0; k < 30; ++k) a[k] = n(rng), b[k] = common + 0.1 * n(rng);
    ind.push_back(a), cor.push_back(b);
  }
  const Shrunk si = shrunk_covariance(ind), sc = shrunk_covariance(cor);
  EXPECT_EQ(si.factors, 0);   // 8 samples of 30 independent rows: no eigenvalue past the Marchenko-Pastur edge
  EXPECT_EQ(si.cov(0, 1), 0);
  EXPECT_EQ(sc.factors, 1);   // one common factor
  EXPECT_GT(sc.cov(0, 1) / std::sqrt(sc.cov(0, 0) * sc.cov(1, 1)), 0.95);
  // positive definite with 8 samples of 30 rows, where the sample covariance is singular
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(si.cov).eigenvalues().minCoeff(), 0);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sc.cov).eigenvalues().minCoeff(), 0);
  EXPECT_THROW(shrunk_covariance({ind[0]}), std::invalid_argument);
}

TEST(Shrinkage, ARowThatDoesNotVaryHasNoVarianceAndNoCorrelation) {
  std::vector<VectorXd> s;
  for (int k = 0; k < 5; ++k) s.push_back((VectorXd(2) << 1.0, static_cast<double>(k)).finished());
  const Shrunk c = shrunk_covariance(s);
  EXPECT_EQ(c.cov(0, 0), 0);
  EXPECT_EQ(c.cov(0, 1), 0);
  EXPECT_NEAR(c.cov(1, 1), 2.5, 1e-12);   // the sample variance of 0..4
}

TEST(Pchip, ExactAtTheNodesLinearOnLinesAndNeverOvershoots) {
  const std::vector<double> x = {0, 1, 3, 9};
  std::vector<VectorXd> lin, step;
  for (double v : x) lin.push_back(VectorXd::Constant(1, 2 * v + 1));
  for (double v : {0.0, 0.0, 1.0, 1.0}) step.push_back(VectorXd::Constant(1, v));
  for (std::size_t k = 0; k < x.size(); ++k) EXPECT_DOUBLE_EQ(pchip(x, lin, x[k])[0], lin[k][0]);
  for (double q = 0; q <= 9; q += 0.25) {
    EXPECT_NEAR(pchip(x, lin, q)[0], 2 * q + 1, 1e-12) << q;
    const double s = pchip(x, step, q)[0];
    EXPECT_GE(s, 0.0) << q;   // a jump between two flat parts stays within them
    EXPECT_LE(s, 1.0) << q;
    if (q <= 1) {
      EXPECT_EQ(s, 0.0) << q;
    }
  }
  EXPECT_EQ(pchip(x, lin, -5)[0], 1.0);   // held beyond the ends
  EXPECT_EQ(pchip(x, lin, 20)[0], 19.0);
  EXPECT_THROW(pchip({1, 1}, {lin[0], lin[1]}, 1), std::invalid_argument);
}

namespace {
Candidate drag() {
  Candidate c;
  c.name = "fluid_drag";
  c.baseline = 0, c.lo = 0, c.hi = 1;
  return c;
}
}  // namespace

TEST(Emulator, TheResponseIsThePairedDifferenceSoEachPackingsOwnOffsetCancels) {
  // row = packing offset (large, per seed) + 2 eta (the response); paired differences are exact
  std::vector<Sample> s;
  const double offset[] = {5, -3, 8, 0.5};
  for (int seed = 0; seed < 4; ++seed) {
    s.push_back({"baseline", 0, seed, VectorXd::Constant(1, offset[seed])});
    for (double eta : {0.25, 1.0}) s.push_back({"fluid_drag", eta, seed, VectorXd::Constant(1, offset[seed] + 2 * eta)});
  }
  const Emulator e({drag()}, s);
  ASSERT_EQ(e.candidates().size(), 1u);
  const double mean0 = (5 - 3 + 8 + 0.5) / 4;
  EXPECT_NEAR(e.at(0, 1.0).mean[0], mean0 + 2.0, 1e-12);
  EXPECT_NEAR(e.at(0, 0.25).mean[0], mean0 + 0.5, 1e-12);
  // the response is the same on every seed: no uncertainty beyond the baseline mean's
  EXPECT_NEAR(e.at(0, 1.0).emulator(0, 0), e.baseline().emulator(0, 0), 1e-12);
  EXPECT_NEAR(e.baseline().emulator(0, 0), e.baseline().packing(0, 0) / 4, 1e-12);
  EXPECT_EQ(e.nodes(0), (std::vector<double>{0, 0.25, 1.0}));
  EXPECT_EQ(e.seeds_at(0), (std::vector<int>{4, 4, 4}));
}

TEST(Emulator, RefusesABaselineOnOneSeed) {
  const std::vector<Sample> s = {{"baseline", 0, 0, VectorXd::Zero(2)}, {"fluid_drag", 1, 0, VectorXd::Zero(2)}};
  EXPECT_THROW(Emulator({drag()}, s), InputError);
}

}  // namespace demlab::gap::emulator
