#include "emulator/shrinkage.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace demlab::gap::emulator {

Shrunk shrunk_covariance(const std::vector<Eigen::VectorXd>& samples) {
  const std::size_t k = samples.size();
  if (k < 2) throw std::invalid_argument("shrunk_covariance: needs at least 2 samples");
  const Eigen::Index n = samples.front().size();
  Eigen::MatrixXd x(static_cast<Eigen::Index>(k), n);
  for (std::size_t s = 0; s < k; ++s) {
    if (samples[s].size() != n) throw std::invalid_argument("shrunk_covariance: samples of different lengths");
    x.row(static_cast<Eigen::Index>(s)) = samples[s].transpose();
  }
  const double kk = static_cast<double>(k);
  const Eigen::MatrixXd c = x.rowwise() - x.colwise().mean();
  const Eigen::VectorXd sd = (c.colwise().squaredNorm() / (kk - 1)).cwiseSqrt().transpose();
  // the rows that vary, standardised
  std::vector<Eigen::Index> live;
  for (Eigen::Index i = 0; i < n; ++i)
    if (sd[i] > 0) live.push_back(i);
  const Eigen::Index m = static_cast<Eigen::Index>(live.size());
  Shrunk out;
  out.cov = Eigen::MatrixXd::Zero(n, n);
  if (m == 0) return out;
  Eigen::MatrixXd z(static_cast<Eigen::Index>(k), m);
  for (Eigen::Index j = 0; j < m; ++j) z.col(j) = c.col(live[static_cast<std::size_t>(j)]) / sd[live[static_cast<std::size_t>(j)]];
  const Eigen::MatrixXd r = z.transpose() * z / (kk - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(r);
  const double edge = std::pow(1 + std::sqrt(static_cast<double>(m) / kk), 2);
  Eigen::MatrixXd low = Eigen::MatrixXd::Zero(m, m);
  for (Eigen::Index e = m - 1; e >= 0 && out.factors < kMaxFactors; --e) {   // eigenvalues ascend
    if (eig.eigenvalues()[e] <= edge) break;
    low += eig.eigenvalues()[e] * eig.eigenvectors().col(e) * eig.eigenvectors().col(e).transpose();
    ++out.factors;
  }
  // the modes' correlation, and on the diagonal the row's whole variance (1): the rest is its own
  Eigen::MatrixXd rs = low;
  rs.diagonal().setOnes();
  for (Eigen::Index a = 0; a < m; ++a)
    for (Eigen::Index b = 0; b < m; ++b) {
      const Eigen::Index i = live[static_cast<std::size_t>(a)], j = live[static_cast<std::size_t>(b)];
      out.cov(i, j) = rs(a, b) * sd[i] * sd[j];
    }
  return out;
}

}  // namespace demlab::gap::emulator
