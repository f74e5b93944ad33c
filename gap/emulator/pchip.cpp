#include "emulator/pchip.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace demlab::gap::emulator {

namespace {

// Fritsch-Carlson node slopes of one row: the harmonic mean of the neighbouring secants where they
// agree in sign, 0 at a local extremum; one-sided three-point slopes at the ends, limited likewise.
std::vector<double> slopes(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  std::vector<double> h(n - 1), d(n - 1), m(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) h[k] = x[k + 1] - x[k], d[k] = (y[k + 1] - y[k]) / h[k];
  if (n == 2) return {d[0], d[0]};
  for (std::size_t k = 1; k + 1 < n; ++k)
    if (d[k - 1] * d[k] > 0) {
      const double w1 = 2 * h[k] + h[k - 1], w2 = h[k] + 2 * h[k - 1];
      m[k] = (w1 + w2) / (w1 / d[k - 1] + w2 / d[k]);
    }
  const auto end = [](double h0, double h1, double d0, double d1) {
    double s = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if (s * d0 <= 0) s = 0;
    else if (d0 * d1 <= 0 && std::fabs(s) > std::fabs(3 * d0)) s = 3 * d0;
    return s;
  };
  m[0] = end(h[0], h[1], d[0], d[1]);
  m[n - 1] = end(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
  return m;
}

}  // namespace

Eigen::VectorXd pchip(const std::vector<double>& x, const std::vector<Eigen::VectorXd>& y, double xq) {
  if (x.empty() || x.size() != y.size()) throw std::invalid_argument("pchip: needs as many node values as nodes, at least one");
  for (std::size_t k = 1; k < x.size(); ++k)
    if (!(x[k] > x[k - 1])) throw std::invalid_argument("pchip: nodes must increase strictly");
  if (x.size() == 1 || xq <= x.front()) return y.front();
  if (xq >= x.back()) return y.back();
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), xq) - x.begin()) - 1;
  const double h = x[k + 1] - x[k], t = (xq - x[k]) / h;
  const double h00 = (1 + 2 * t) * (1 - t) * (1 - t), h10 = t * (1 - t) * (1 - t), h01 = t * t * (3 - 2 * t), h11 = t * t * (t - 1);
  const Eigen::Index rows = y.front().size();
  Eigen::VectorXd out(rows);
  std::vector<double> col(x.size());
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (std::size_t i = 0; i < x.size(); ++i) col[i] = y[i][r];
    const std::vector<double> m = slopes(x, col);
    out[r] = h00 * col[k] + h10 * h * m[k] + h01 * col[k + 1] + h11 * h * m[k + 1];
  }
  return out;
}

}  // namespace demlab::gap::emulator
