#include "emulator/shrinkage.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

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
  // standardised samples; a row that does not vary stays 0
  Eigen::MatrixXd z = c;
  for (Eigen::Index i = 0; i < n; ++i) z.col(i) = sd[i] > 0 ? Eigen::VectorXd(c.col(i) / sd[i]) : Eigen::VectorXd::Zero(c.rows());
  // r_ij = k/(k-1) mean_s w_sij, Var(r_ij) = k/(k-1)^3 sum_s (w_sij - mean w_ij)^2, with w_sij = z_si z_sj
  double num = 0, den = 0;
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < i; ++j) {
      const Eigen::ArrayXd w = z.col(i).array() * z.col(j).array();
      const double wbar = w.mean();
      r(i, j) = r(j, i) = kk / (kk - 1) * wbar;
      num += kk / std::pow(kk - 1, 3) * (w - wbar).square().sum();
      den += r(i, j) * r(i, j);
    }
  Shrunk out;
  out.lambda = den > 0 ? std::clamp(num / den, 0.0, 1.0) : 1.0;
  out.cov = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    out.cov(i, i) = sd[i] * sd[i];
    for (Eigen::Index j = 0; j < i; ++j) out.cov(i, j) = out.cov(j, i) = (1 - out.lambda) * r(i, j) * sd[i] * sd[j];
  }
  return out;
}

}  // namespace demlab::gap::emulator
