// The noise of the observable vector: each row's variance from the baseline's packing seeds, the
// measurement and the floors, and its covariance (docs/gap.md, Method step 3).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/gap.hpp"

namespace demlab::gap {
namespace {
// The parts of each row's noise variance: the baseline seeds' (pooled) and the independent rest
// (measurement and floor).
struct NoiseParts {
  Eigen::VectorXd seed, rest;
};

// The sample variance over the seeds of each element (n elements); zero for fewer than 2 seeds.
Eigen::VectorXd seed_variance(const std::vector<Eigen::VectorXd>& seeds, Eigen::Index n) {
  Eigen::VectorXd var = Eigen::VectorXd::Zero(n);
  if (seeds.size() < 2) return var;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(n);
  for (const auto& y : seeds) mean += y;
  mean /= static_cast<double>(seeds.size());
  for (const auto& y : seeds) var += (y - mean).cwiseAbs2();
  return var / static_cast<double>(seeds.size() - 1);
}

// A DEM curve has local collapses at random loads, so the seeds' spread at one load is a noisy estimate
// of the spread near it: a settlement row takes the largest variance of the settlement rows within kPool
// load steps of it (rows are in load order); the other rows keep their own.
Eigen::VectorXd pooled_variance(const std::vector<Feature>& f, const Eigen::VectorXd& var) {
  constexpr Eigen::Index kPool = 2;
  const Eigen::Index n = var.size();
  Eigen::VectorXd out = var;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (f[static_cast<std::size_t>(k)].observable != "settlement") continue;
    for (Eigen::Index j = std::max<Eigen::Index>(0, k - kPool); j <= std::min<Eigen::Index>(n - 1, k + kPool); ++j)
      if (f[static_cast<std::size_t>(j)].observable == "settlement") out[k] = std::max(out[k], var[j]);
  }
  return out;
}

NoiseParts noise_parts(const std::vector<Feature>& f, const std::vector<Eigen::VectorXd>& seed_runs, double ladder_step_kPa,
                       double hold_resolution_s) {
  const Eigen::Index n = static_cast<Eigen::Index>(f.size());
  NoiseParts p{pooled_variance(f, seed_variance(seed_runs, n)), Eigen::VectorXd(n)};
  for (Eigen::Index k = 0; k < n; ++k) {
    const Feature& x = f[static_cast<std::size_t>(k)];
    const double floor = x.observable == "settlement"    ? 0.02 + 0.01 * std::fabs(x.observed)
                         : x.observable == "hold_time"   ? std::max(0.5 * hold_resolution_s, 0.05 * std::fabs(x.observed))
                         : x.observable == "early_share" || x.observable == "course_share" ? 0.02
                         : x.observable == "course_spread" ? 0.05 * std::fabs(x.observed)
                         : x.observable == "shear_strain" ? 0.05 + 0.05 * std::fabs(x.observed)
                         : x.observable == "g2_share" ? 0.005 + 0.05 * std::fabs(x.observed)
                         : x.observable == "chain_statistic" ? 1e-3 + 0.05 * std::fabs(x.observed)
                                                         : 0.5 * ladder_step_kPa;
    p.rest[k] = x.sigma_obs * x.sigma_obs + floor * floor;
  }
  return p;
}
}  // namespace

Eigen::VectorXd noise_sigma(const std::vector<Feature>& f, const std::vector<Eigen::VectorXd>& seed_runs, double ladder_step_kPa,
                            double hold_resolution_s) {
  const NoiseParts p = noise_parts(f, seed_runs, ladder_step_kPa, hold_resolution_s);
  return (p.seed + p.rest).cwiseSqrt();
}

namespace {
// The early-share, course-share and course-spread rows of one group of steps (fitted or held out)
// average the same steps' courses: their variance without the floors (the seeds' and the sampling
// error's) is correlated as their values are from step to step, Pearson's r over the steps all of the
// group's rows share (one set of steps, so the correlation matrix is positive semi-definite), when
// there are at least 5 of them.
void correlate_step_groups(const std::vector<Feature>& f, const NoiseParts& p, Eigen::MatrixXd& cov) {
  constexpr std::size_t kMinShared = 5;
  for (const bool out : {false, true}) {
    std::vector<Eigen::Index> g;
    for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(f.size()); ++k) {
      const Feature& x = f[static_cast<std::size_t>(k)];
      if (x.held_out == out && !x.step_values.empty() &&
          (x.observable == "early_share" || x.observable == "course_share" || x.observable == "course_spread"))
        g.push_back(k);
    }
    if (g.size() < 2) continue;
    // the index of a load among a row's steps (-1: not one of them)
    const auto at = [&](Eigen::Index k, double load) {
      const Feature& x = f[static_cast<std::size_t>(k)];
      for (std::size_t i = 0; i < x.step_loads_kPa.size(); ++i)
        if (std::fabs(x.step_loads_kPa[i] - load) <= 1e-6 * std::max(1.0, load)) return static_cast<long>(i);
      return -1L;
    };
    std::vector<double> shared;
    for (double load : f[static_cast<std::size_t>(g.front())].step_loads_kPa)
      if (std::all_of(g.begin(), g.end(), [&](Eigen::Index k) { return at(k, load) >= 0; })) shared.push_back(load);
    if (shared.size() < kMinShared) continue;
    const Eigen::Index s = static_cast<Eigen::Index>(shared.size());
    Eigen::MatrixXd v(s, static_cast<Eigen::Index>(g.size()));
    for (std::size_t c = 0; c < g.size(); ++c)
      for (Eigen::Index r = 0; r < s; ++r) {
        const Feature& x = f[static_cast<std::size_t>(g[c])];
        v(r, static_cast<Eigen::Index>(c)) = x.step_values[static_cast<std::size_t>(at(g[c], shared[static_cast<std::size_t>(r)]))];
      }
    const Eigen::MatrixXd centred = v.rowwise() - v.colwise().mean();
    const Eigen::VectorXd sd = (centred.colwise().squaredNorm() / static_cast<double>(s - 1)).cwiseSqrt().transpose();
    const auto free_variance = [&](Eigen::Index k) {   // the row's variance without its floor
      const double so = f[static_cast<std::size_t>(k)].sigma_obs;
      return p.seed[k] + so * so;
    };
    for (std::size_t a = 0; a < g.size(); ++a)
      for (std::size_t b = 0; b < a; ++b) {
        const Eigen::Index ia = static_cast<Eigen::Index>(a), ib = static_cast<Eigen::Index>(b);
        if (!(sd[ia] > 0 && sd[ib] > 0)) continue;   // a row whose steps all agree varies with nothing
        const double r = centred.col(ia).dot(centred.col(ib)) / (static_cast<double>(s - 1) * sd[ia] * sd[ib]);
        cov(g[a], g[b]) = cov(g[b], g[a]) = r * std::sqrt(free_variance(g[a]) * free_variance(g[b]));
      }
  }
}
}  // namespace

Noise noise_model(const std::vector<Feature>& f, const std::vector<Eigen::VectorXd>& seed_runs, double ladder_step_kPa,
                  double hold_resolution_s) {
  NoiseParts p = noise_parts(f, seed_runs, ladder_step_kPa, hold_resolution_s);
  const Eigen::Index n = static_cast<Eigen::Index>(f.size());
  // the settlement rows in load order, and the seeds' variance of each increment along it (the first
  // from the zero at the first observed load)
  std::vector<Eigen::Index> chain;
  for (Eigen::Index k = 0; k < n; ++k)
    if (f[static_cast<std::size_t>(k)].observable == "settlement") chain.push_back(k);
  std::stable_sort(chain.begin(), chain.end(),
                   [&](Eigen::Index a, Eigen::Index b) { return f[static_cast<std::size_t>(a)].load_kPa < f[static_cast<std::size_t>(b)].load_kPa; });
  const std::size_t m = chain.size();
  std::vector<Eigen::VectorXd> steps;   // each seed's increments along the chain
  for (const auto& y : seed_runs) {
    Eigen::VectorXd d(static_cast<Eigen::Index>(m));
    for (std::size_t i = 0; i < m; ++i) d[static_cast<Eigen::Index>(i)] = y[chain[i]] - (i ? y[chain[i - 1]] : 0.0);
    steps.push_back(std::move(d));
  }
  const Eigen::VectorXd inc = seed_variance(steps, static_cast<Eigen::Index>(m));
  // Three seeds give each increment's variance 2 degrees of freedom, and a collapse comes at a random
  // load, so each increment takes the mean variance over kPool steps either side (a mean, not
  // noise_sigma's largest: their sum, the settlement's variance, stays unbiased); V is its running sum.
  constexpr std::size_t kPool = 5;
  std::vector<double> walk(m);
  double v = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t a = i >= kPool ? i - kPool : 0, b = std::min(m - 1, i + kPool);
    double sum = 0;
    for (std::size_t j = a; j <= b; ++j) sum += inc[static_cast<Eigen::Index>(j)];
    walk[i] = v += sum / static_cast<double>(b - a + 1);
  }
  // Half the seeds' variance is the walk, half stays independent between rows (noise_sigma's pooled
  // variance): a collapse is a jump, far from Gaussian, and a walk alone makes every jump a large
  // increment. Calibration over the 12 packings of the reduced box, 3 as the baseline and one more as
  // the observation (1,980 cases), share rejected at the 5 % level by chi2 on the first 11 / 17 / 23
  // settlement rows: independent 25 / 24 / 34 %, walk alone 13 / 7.5 / 21 %, half and half 8.1 / 2.1 /
  // 15 % (a quarter walk 10 / 4.2 / 17 %, three quarters 9.0 / 1.4 / 15 %). docs/gap.md, Method step 3.
  constexpr double kWalkShare = 0.5;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index k = 0; k < n; ++k) cov(k, k) = p.seed[k] + p.rest[k];
  for (std::size_t i = 0; i < m; ++i) {
    const Eigen::Index k = chain[i];
    cov(k, k) = (1 - kWalkShare) * p.seed[k] + kWalkShare * walk[i] + p.rest[k];
    for (std::size_t j = 0; j < i; ++j) cov(k, chain[j]) = cov(chain[j], k) = kWalkShare * walk[j];   // the walk at the lower load
  }
  correlate_step_groups(f, p, cov);
  Eigen::VectorXd sigma = cov.diagonal().cwiseSqrt();
  return {std::move(sigma), std::move(cov)};
}

Noise with_response_spread(const Noise& noise, const std::vector<Feature>& f, const std::vector<Eigen::VectorXd>& baseline,
                           const std::vector<Eigen::VectorXd>& moved) {
  const Eigen::Index n = static_cast<Eigen::Index>(f.size());
  if (baseline.size() != moved.size() || noise.size() != n)
    throw std::invalid_argument("with_response_spread: the baseline and the moved runs must pair seed by seed, over the noise's rows");
  std::vector<Eigen::VectorXd> response;
  for (std::size_t k = 0; k < moved.size(); ++k) response.push_back(moved[k] - baseline[k]);
  const Eigen::VectorXd add = pooled_variance(f, seed_variance(response, n));
  Eigen::MatrixXd cov = noise.covariance();
  cov.diagonal() += add;
  Eigen::VectorXd sigma = cov.diagonal().cwiseSqrt();
  return {std::move(sigma), std::move(cov)};
}

}  // namespace demlab::gap
