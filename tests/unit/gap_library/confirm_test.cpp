// The confirmation's simulated prediction (library/confirm.hpp): runs at a magnitude the library has
// predict what the emulator predicts there, and a response that departs from the emulator's shows in
// the check's chi2 at its expected size.
#include <gtest/gtest.h>

#include <random>

#include "emulator/emulator.hpp"
#include "library/confirm.hpp"

namespace demlab::gap::library {

using Eigen::VectorXd;

namespace {

Candidate drag() {
  Candidate c;
  c.name = "fluid_drag";
  c.baseline = 0, c.lo = 0, c.hi = 1;
  return c;
}

// 3 rows: a packing's offset (per seed, correlated across rows) plus the response 2 eta, 1 eta, 0.5 eta
VectorXd rows_of(int seed, double eta) {
  std::mt19937_64 rng(50 + static_cast<unsigned>(seed));
  std::normal_distribution<double> n(0, 1);
  const double common = n(rng);
  VectorXd y(3);
  for (int k = 0; k < 3; ++k) y[k] = 3 * common + 0.4 * n(rng) + eta * 2.0 / (1 << k);
  return y;
}

}  // namespace

TEST(Confirm, RunsAtALibraryMagnitudePredictWhatTheEmulatorDoesThere) {
  std::vector<emulator::Sample> s;
  std::vector<VectorXd> runs, bases;
  for (int seed = 0; seed < 6; ++seed) {
    s.push_back({"baseline", 0, seed, rows_of(seed, 0)});
    for (double eta : {0.3, 1.0}) s.push_back({"fluid_drag", eta, seed, rows_of(seed, eta) + VectorXd::Constant(3, 0.01 * seed * eta)});
    runs.push_back(s.back().rows);
    bases.push_back(s[s.size() - 3].rows);
  }
  const emulator::Emulator e({drag()}, s);
  const emulator::Prediction sim = simulated_prediction(e.baseline(), runs, bases);
  const emulator::Prediction emu = e.at(0, 1.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sim.mean[i], emu.mean[i], 1e-12);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(sim.emulator(i, j), emu.emulator(i, j), 1e-12);
      EXPECT_NEAR(sim.packing(i, j), emu.packing(i, j), 1e-12);
    }
  }
  EXPECT_EQ(sim.packing_dof, 5);
}

TEST(Confirm, OneRunBorrowsTheBaselinesPackingNoise) {
  const emulator::Prediction base{VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2), 0.25 * Eigen::MatrixXd::Identity(2, 2), 3};
  const VectorXd b = VectorXd::Constant(2, 1.0);
  const emulator::Prediction sim = simulated_prediction(base, {b + VectorXd::Constant(2, 0.5)}, {b});
  EXPECT_NEAR(sim.mean[0], 0.5, 1e-12);
  EXPECT_NEAR(sim.emulator(0, 0), 0.25 + 1.0, 1e-12);   // the baseline mean's and one paired difference's
  EXPECT_EQ(sim.packing_dof, 3);
  EXPECT_THROW(simulated_prediction(base, {b, b}, {b}), std::invalid_argument);
}

}  // namespace demlab::gap::library
