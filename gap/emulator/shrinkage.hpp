// The covariance of many rows from few packings (8 seeds, 30-50 rows). The sample covariance is
// singular there and most of its off-diagonal entries are noise, but a packing's departure is not
// noise spread evenly over the rows: a packing that is stiffer settles less at every load, so the
// settlement rows share one or two strong modes. Shrinking every correlation towards zero (Schäfer &
// Strimmer 2005) weakens exactly those modes, and a stiff packing then looks like a candidate that
// stiffens the bed. So the estimate is a factor model with a diagonal rest (POET, Fan, Liao & Mincheva
// 2013, J. R. Stat. Soc. B 75:603): on the sample correlation, the eigenvalues above the
// Marchenko-Pastur edge (1 + sqrt(rows / samples))^2, where no eigenvalue of independent rows reaches,
// are kept as common modes (at most two), and what they leave of each row's variance is independent.
// Each row keeps its own sample variance.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace demlab::gap::emulator {

struct Shrunk {
  Eigen::MatrixXd cov;
  int factors = 0;   // the common modes kept
};

// The covariance of `samples` (each a vector of the same rows; at least 2). A row that does not vary
// gets variance 0 and no correlation. Positive semi-definite; positive definite when every row
// varies and no row is wholly one of the modes. Throws std::invalid_argument for fewer than 2 samples
// or rows of different lengths.
Shrunk shrunk_covariance(const std::vector<Eigen::VectorXd>& samples);
inline constexpr int kMaxFactors = 2;

}  // namespace demlab::gap::emulator
