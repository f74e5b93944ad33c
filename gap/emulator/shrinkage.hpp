// The covariance of many rows from few packings (8 seeds, 30-50 rows): the sample covariance is
// singular there, and its off-diagonal entries mostly noise. Schäfer & Strimmer (2005, Stat. Appl.
// Genet. Mol. Biol. 4:32, target "D") shrink the sample correlations towards zero by the intensity
// lambda* = sum Var(r_ij) / sum r_ij^2 (i != j) estimated from the samples themselves, and keep each
// row's own variance: correlated rows (neighbouring settlements) stay correlated as far as the seeds
// show it, and the matrix is positive definite whenever every row varies.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace demlab::gap::emulator {

struct Shrunk {
  Eigen::MatrixXd cov;
  double lambda = 1;   // the shrinkage intensity used (1: the rows independent)
};

// The shrunk covariance of `samples` (each a vector of the same rows; at least 2). A row that does not
// vary gets variance 0 and no correlation. Throws std::invalid_argument for fewer than 2 samples or
// rows of different lengths.
Shrunk shrunk_covariance(const std::vector<Eigen::VectorXd>& samples);

}  // namespace demlab::gap::emulator
