#include "inference/evidence.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include <Eigen/Cholesky>

namespace demlab::gap::inference {

namespace {

constexpr double kLog2Pi = 1.8378770664093453;

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

bool counts(const Observed& o, Eigen::Index k, bool fitted_only, bool held_out_only) {
  const bool fit = o.fitted[static_cast<std::size_t>(k)];
  return fitted_only ? fit : held_out_only ? !fit : true;
}

// log of (1/(b-a)) * integral of exp(ll) over the grid (trapezoid), computed around its maximum
double log_mean_exp(const std::vector<double>& x, const std::vector<double>& ll) {
  const double m = *std::max_element(ll.begin(), ll.end());
  if (x.size() < 2) return m;
  double s = 0;
  for (std::size_t i = 1; i < x.size(); ++i) s += 0.5 * (std::exp(ll[i] - m) + std::exp(ll[i - 1] - m)) * (x[i] - x[i - 1]);
  return m + std::log(s / (x.back() - x.front()));
}

// the equal-tailed interval of the normalised likelihood over the grid
std::pair<double, double> interval_of(const std::vector<double>& x, const std::vector<double>& ll, double level) {
  if (x.size() < 2) return {x.front(), x.front()};
  const double m = *std::max_element(ll.begin(), ll.end());
  std::vector<double> cdf(x.size(), 0.0);
  for (std::size_t i = 1; i < x.size(); ++i) cdf[i] = cdf[i - 1] + 0.5 * (std::exp(ll[i] - m) + std::exp(ll[i - 1] - m)) * (x[i] - x[i - 1]);
  const double total = cdf.back();
  const auto at = [&](double q) {
    const double t = q * total;
    const std::size_t i = static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), t) - cdf.begin());
    if (i == 0) return x.front();
    if (i >= x.size()) return x.back();
    const double f = cdf[i] > cdf[i - 1] ? (t - cdf[i - 1]) / (cdf[i] - cdf[i - 1]) : 0.0;
    return x[i - 1] + f * (x[i] - x[i - 1]);
  };
  const double tail = 0.5 * (1 - level);
  return {at(tail), at(1 - tail)};
}

}  // namespace

CandidateFit fit_candidate(const emulator::Emulator& emu, std::size_t c, const Observed& obs, const Levels& lv) {
  CandidateFit f;
  const Candidate& cand = emu.candidates()[c];
  f.name = cand.name;
  const auto [a, b] = emu.span(c);
  for (int i = 0; i < lv.grid; ++i) f.grid.push_back(a + (b - a) * i / (lv.grid - 1));
  for (double x : emu.nodes(c)) f.grid.push_back(x);   // the nodes themselves, exactly
  std::sort(f.grid.begin(), f.grid.end());
  f.grid.erase(std::unique(f.grid.begin(), f.grid.end(), [](double p, double q) { return std::fabs(p - q) <= 1e-12 * std::max(1.0, std::fabs(p)); }),
               f.grid.end());
  for (double x : f.grid) f.loglik.push_back(likelihood(emu.at(c, x), obs, true).loglik);
  f.log_evidence = log_mean_exp(f.grid, f.loglik);
  const std::size_t i = static_cast<std::size_t>(std::max_element(f.loglik.begin(), f.loglik.end()) - f.loglik.begin());
  f.best = f.grid[i];
  std::tie(f.lo, f.hi) = interval_of(f.grid, f.loglik, lv.interval);
  const emulator::Prediction p = emu.at(c, f.best);
  f.chi2_fit = likelihood(p, obs, true).chi2;
  const Likelihood all = likelihood(p, obs, false);
  f.chi2_all = all.chi2;
  f.dof_all = std::max<long>(1, all.rows - 1);
  f.p_all = all.p_value(f.dof_all);
  f.chi2_heldout = likelihood(p, obs, false, true).chi2;
  const double room = lv.edge_fraction * (b - a);
  const auto far = [&](double end) { return std::fabs(end - cand.baseline) > room; };
  f.at_edge = (far(a) && f.best - a <= room) || (far(b) && b - f.best <= room);
  return f;
}

bool detectable(const emulator::Emulator& emu, std::size_t c, double eta, const Observed& obs, double step_kPa, const Levels& lv) {
  Observed x = obs;
  const emulator::Prediction p = emu.at(c, eta);
  x.y = p.mean;
  if (x.failure_row >= 0) {
    const double m = p.mean[x.failure_row];
    x.failure = {true, true, m - 0.5 * step_kPa, m + 0.5 * step_kPa};
  }
  const double L = fit_candidate(emu, c, x, lv).log_evidence - likelihood(emu.baseline(), x, true).loglik;
  // a shift whose noise-free log evidence ratio is L gives noisy observations a log ratio that
  // scatters with variance about 2 L (a chi2 difference); 9 in 10 of them reach the ratio when
  // L - z_0.9 sqrt(2 L) >= log K
  constexpr double kZ90 = 1.2815515655446004;
  return L > 0 && L - kZ90 * std::sqrt(2 * L) >= std::log(lv.evidence_ratio);
}

namespace {

// the observable whose rows the two predictions differ most on, in units of the rows' noise
std::string separating(const emulator::Prediction& p, const emulator::Prediction& q, const Observed& obs) {
  std::map<std::string, double> s;
  for (Eigen::Index k = 0; k < p.mean.size(); ++k) {
    const double v = p.packing(k, k) + p.emulator(k, k) + obs.rest_var[k];
    if (v > 0) s[obs.observable[static_cast<std::size_t>(k)]] += std::pow(p.mean[k] - q.mean[k], 2) / v;
  }
  std::string best;
  double top = -1;
  for (const auto& [name, v] : s)
    if (v > top) top = v, best = name;
  return best;
}

}  // namespace

// The scale of the packing covariance is itself estimated, from packing_dof + 1 seeds: its inverse is
// chi2(nu) / nu distributed about the true one. The likelihood is averaged over that scale (kScales
// equal-probability quantiles of nu / chi2(nu)), so a packing that departs along a mode the few seeds
// underrate is not taken for a candidate that moves the rows the same way.
constexpr int kScales = 8;

const std::vector<double>& packing_scales(int nu) {
  static std::map<int, std::vector<double>> cache;
  auto it = cache.find(nu);
  if (it != cache.end()) return it->second;
  std::vector<double> s;
  for (int i = 0; i < kScales; ++i) {
    const double q = (i + 0.5) / kScales;   // P(chi2 > x) = q
    double lo = 0, hi = 10.0 * nu + 100;
    for (int it2 = 0; it2 < 200; ++it2) {
      const double mid = 0.5 * (lo + hi);
      (chi2_sf(mid, nu) > q ? lo : hi) = mid;
    }
    s.push_back(nu / (0.5 * (lo + hi)));
  }
  return cache[nu] = s;
}

double Likelihood::p_value(long dof) const {
  const int k = static_cast<int>(std::max<long>(1, dof));
  if (chi2_at_scales.empty()) return chi2_sf(chi2, k);
  double p = 0;
  for (double c : chi2_at_scales) p += chi2_sf(c, k);
  return p / static_cast<double>(chi2_at_scales.size());
}

Likelihood likelihood(const emulator::Prediction& p, const Observed& obs, bool fitted_only, bool held_out_only) {
  const Eigen::Index n = obs.y.size();
  std::vector<Eigen::Index> rows;
  for (Eigen::Index k = 0; k < n; ++k)
    if (k != obs.failure_row && counts(obs, k, fitted_only, held_out_only)) rows.push_back(k);
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd pack(m, m), fixed(m, m);
  Eigen::VectorXd r(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const Eigen::Index a = rows[static_cast<std::size_t>(i)];
    r[i] = obs.y[a] - p.mean[a];
    for (Eigen::Index j = 0; j < m; ++j) {
      const Eigen::Index b = rows[static_cast<std::size_t>(j)];
      pack(i, j) = p.packing(a, b);
      fixed(i, j) = p.emulator(a, b) + (a == b ? obs.rest_var[a] : 0.0);
    }
  }
  const Eigen::Index f = obs.failure_row;
  const bool with_failure = f >= 0 && counts(obs, f, fitted_only, held_out_only);
  // the Gaussian rows' log density and chi2, and the failure row's log probability and z, at packing scale s
  const auto at_scale = [&](double s, double& chi2) {
    double ll = 0;
    chi2 = 0;
    if (m > 0) {
      const Eigen::LLT<Eigen::MatrixXd> llt(s * pack + fixed);
      const Eigen::VectorXd w = llt.matrixL().solve(r);
      chi2 = w.squaredNorm();
      double logdet = 0;
      for (Eigen::Index i = 0; i < m; ++i) logdet += 2 * std::log(llt.matrixL()(i, i));
      ll = -0.5 * (chi2 + logdet + static_cast<double>(m) * kLog2Pi);
    }
    if (with_failure) {
      const double mu = p.mean[f], sd = std::sqrt(s * p.packing(f, f) + p.emulator(f, f) + obs.rest_var[f]);
      double prob = 0, z = 0;
      if (obs.failure.detected) {
        prob = normal_cdf((obs.failure.max_kPa - mu) / sd) - normal_cdf((obs.failure.min_kPa - mu) / sd);
        z = (0.5 * (obs.failure.min_kPa + obs.failure.max_kPa) - mu) / sd;
      } else {
        prob = 1 - normal_cdf((obs.max_load_kPa - mu) / sd);
        z = std::max(0.0, obs.max_load_kPa - mu) / sd;
      }
      ll += std::log(std::max(prob, 1e-300));
      chi2 += z * z;
    }
    return ll;
  };
  Likelihood out;
  out.rows = m + (with_failure ? 1 : 0);
  at_scale(1.0, out.chi2);   // the fit test's chi2: at the estimated scale
  if (p.packing_dof < 1) {
    double c = 0;
    out.loglik = at_scale(1.0, c);
    return out;
  }
  std::vector<double> ll;
  for (double s : packing_scales(p.packing_dof)) {
    double c = 0;
    ll.push_back(at_scale(s, c));
    out.chi2_at_scales.push_back(c);
  }
  const double top = *std::max_element(ll.begin(), ll.end());
  double sum = 0;
  for (double v : ll) sum += std::exp(v - top);
  out.loglik = top + std::log(sum / static_cast<double>(ll.size()));
  return out;
}

Result diagnose(const emulator::Emulator& emu, const Observed& obs, const Levels& lv) {
  Result r;
  const emulator::Prediction base = emu.baseline();
  const Likelihood l0 = likelihood(base, obs, true);
  r.log_evidence_none = l0.loglik;
  r.chi2_fit_none = l0.chi2;
  r.n_fit = l0.rows;
  const Likelihood a0 = likelihood(base, obs, false);
  r.chi2_all_none = a0.chi2;
  r.n_all = a0.rows;
  r.p_all_none = a0.p_value(a0.rows);
  const Likelihood h0 = likelihood(base, obs, false, true);
  r.chi2_heldout_none = h0.chi2;
  r.n_heldout = h0.rows;
  for (std::size_t c = 0; c < emu.candidates().size(); ++c) r.cands.push_back(fit_candidate(emu, c, obs, lv));
  std::sort(r.cands.begin(), r.cands.end(), [](const CandidateFit& a, const CandidateFit& b) { return a.log_evidence > b.log_evidence; });
  // posteriors, equal prior on `none` and on every candidate
  double top = r.log_evidence_none;
  for (const auto& c : r.cands) top = std::max(top, c.log_evidence);
  double z = std::exp(r.log_evidence_none - top);
  for (const auto& c : r.cands) z += std::exp(c.log_evidence - top);
  r.posterior_none = std::exp(r.log_evidence_none - top) / z;
  for (auto& c : r.cands) c.posterior = std::exp(c.log_evidence - top) / z;

  const double log_ratio = std::log(lv.evidence_ratio);
  const auto index_of = [&](const std::string& name) {
    for (std::size_t c = 0; c < emu.candidates().size(); ++c)
      if (emu.candidates()[c].name == name) return c;
    return std::size_t{0};
  };
  r.gap_before = excess_rms_z(r.chi2_heldout_none, r.n_heldout);
  r.gap_after = r.gap_before;
  r.chi2_heldout_after = r.chi2_heldout_none;
  if (r.cands.empty()) {
    r.verdict = r.p_all_none >= lv.fit_alpha ? "none" : "unexplained";
    r.reason = "the library has no candidate runs";
    return r;
  }
  const CandidateFit& best = r.cands.front();
  char why[320];
  if (best.log_evidence - r.log_evidence_none < log_ratio) {
    r.verdict = r.p_all_none >= lv.fit_alpha ? "none" : "unexplained";
    std::snprintf(why, sizeof why, "no candidate's evidence reaches %g x the baseline's (best: %s, 10^%.2f x); the baseline's rows %s the noise (chi2 %.1f on %ld rows, p %.2g)",
                  lv.evidence_ratio, best.name.c_str(), (best.log_evidence - r.log_evidence_none) / std::log(10.0), r.verdict == "none" ? "are within" : "lie outside",
                  r.chi2_all_none, r.n_all, r.p_all_none);
    r.reason = why;
    return r;
  }
  r.gap_after = excess_rms_z(best.chi2_heldout, r.n_heldout);
  r.chi2_heldout_after = best.chi2_heldout;
  if (best.p_all < lv.fit_alpha) {
    r.verdict = "unexplained";
    std::snprintf(why, sizeof why, "the best candidate, %s, leaves the rows outside the noise (chi2 %.1f on %ld dof, p %.2g < %g)", best.name.c_str(),
                  best.chi2_all, best.dof_all, best.p_all, lv.fit_alpha);
    r.reason = why;
    return r;
  }
  if (best.at_edge) {
    r.verdict = "unexplained";
    std::snprintf(why, sizeof why, "the best candidate, %s, is pinned to the end of its range (%.4g): no magnitude it can take explains the rows", best.name.c_str(), best.best);
    r.reason = why;
    return r;
  }
  r.rivals = {best.name};
  for (std::size_t k = 1; k < r.cands.size(); ++k) {
    const CandidateFit& c = r.cands[k];
    if (best.log_evidence - c.log_evidence < log_ratio && c.p_all >= lv.fit_alpha && !c.at_edge) r.rivals.push_back(c.name);
  }
  if (r.rivals.size() > 1) {
    r.verdict = "ambiguous";
    const CandidateFit& second = *std::find_if(r.cands.begin(), r.cands.end(), [&](const CandidateFit& c) { return c.name == r.rivals[1]; });
    r.separating_observable = separating(emu.at(index_of(best.name), best.best), emu.at(index_of(second.name), second.best), obs);
    std::snprintf(why, sizeof why, "%s and %s are within an evidence ratio of %g (10^%.2f); %s would tell them apart", best.name.c_str(), second.name.c_str(),
                  lv.evidence_ratio, (best.log_evidence - second.log_evidence) / std::log(10.0), r.separating_observable.c_str());
    r.reason = why;
    return r;
  }
  r.rivals.clear();
  r.verdict = best.name;
  std::snprintf(why, sizeof why, "%s's evidence is 10^%.2f x the baseline's and 10^%.2f x the next candidate's; its rows are within the noise (p %.2g)",
                best.name.c_str(), (best.log_evidence - r.log_evidence_none) / std::log(10.0),
                r.cands.size() > 1 ? (best.log_evidence - r.cands[1].log_evidence) / std::log(10.0) : INFINITY, best.p_all);
  r.reason = why;
  return r;
}

}  // namespace demlab::gap::inference
