// Statistics of the diagnosis: weighted misfits, the score test with recalibration projected out
// (science.md 6.3), and 1-D profile fits from evaluated magnitudes.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/gap.hpp"

namespace demlab::gap {

Eigen::MatrixXd weight_matrix(const Noise& noise, const std::vector<bool>& mask) {
  const Eigen::Index n = noise.size();
  if (static_cast<Eigen::Index>(mask.size()) != n) throw std::invalid_argument("gap::weight_matrix: the mask and the noise differ in size");
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, n);
  if (noise.cov.size() == 0) {
    for (Eigen::Index k = 0; k < n; ++k)
      if (mask[static_cast<std::size_t>(k)]) w(k, k) = 1.0 / (noise.sigma[k] * noise.sigma[k]);
    return w;
  }
  std::vector<Eigen::Index> idx;
  for (Eigen::Index k = 0; k < n; ++k)
    if (mask[static_cast<std::size_t>(k)]) idx.push_back(k);
  const auto m = static_cast<Eigen::Index>(idx.size());
  if (m == 0) return w;
  Eigen::MatrixXd c(m, m);
  for (Eigen::Index a = 0; a < m; ++a)
    for (Eigen::Index b = 0; b < m; ++b) c(a, b) = noise.cov(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]);
  const Eigen::LLT<Eigen::MatrixXd> llt(c);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("gap::weight_matrix: the noise covariance is not positive definite");
  const Eigen::MatrixXd inv = llt.solve(Eigen::MatrixXd::Identity(m, m));
  for (Eigen::Index a = 0; a < m; ++a)
    for (Eigen::Index b = 0; b < m; ++b) w(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]) = inv(a, b);
  return w;
}

double chi2(const Eigen::VectorXd& r, const Noise& noise, const std::vector<bool>& mask) { return r.dot(weight_matrix(noise, mask) * r); }

double rms_z(const Eigen::VectorXd& r, const Noise& noise, const std::vector<bool>& mask) {
  const long n = std::count(mask.begin(), mask.end(), true);
  return n ? std::sqrt(chi2(r, noise, mask) / static_cast<double>(n)) : 0.0;
}

// Regularised upper incomplete gamma Q(a, x) (Numerical Recipes' series / continued fraction).
double chi2_sf(double x, int k) {
  if (x <= 0) return 1.0;
  const double a = 0.5 * k, y = 0.5 * x;
  const double lg = std::lgamma(a);
  if (y < a + 1) {
    double sum = 1.0 / a, term = sum, ap = a;
    for (int n = 0; n < 500; ++n) {
      ap += 1;
      term *= y / ap;
      sum += term;
      if (std::fabs(term) < std::fabs(sum) * 1e-15) break;
    }
    return std::clamp(1.0 - sum * std::exp(-y + a * std::log(y) - lg), 0.0, 1.0);
  }
  const double tiny = 1e-300;
  double b = y + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
  for (int i = 1; i < 500; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1) < 1e-15) break;
  }
  return std::clamp(std::exp(-y + a * std::log(y) - lg) * h, 0.0, 1.0);
}

double noise_p_value(const Eigen::VectorXd& r, const Noise& noise) {
  const Eigen::Index n = r.size();
  if (n == 0) return 1.0;
  const double x2 = chi2(r, noise, std::vector<bool>(static_cast<std::size_t>(n), true));
  double zmax = 0;
  for (Eigen::Index k = 0; k < n; ++k) zmax = std::max(zmax, std::fabs(r[k] / noise.sigma[k]));
  const double p_chi2 = chi2_sf(x2, static_cast<int>(n));
  const double p_max = std::min(1.0, static_cast<double>(n) * std::erfc(zmax / std::sqrt(2.0)));
  return std::min(1.0, 2.0 * std::min(p_chi2, p_max));
}

Score score_test(const Eigen::VectorXd& r, const Eigen::VectorXd& s, const Eigen::MatrixXd& s_theta, const Noise& noise,
                 const std::vector<bool>& mask) {
  const Eigen::MatrixXd w = weight_matrix(noise, mask);
  Eigen::VectorXd st = s;
  // with no more fitted rows than recalibration directions, recalibrating would absorb every residual
  // and leave nothing to score (the paper's experiment has one fitted row, its failure load): then
  // nothing is projected out, and the score says what the candidate alone could explain
  const bool project = s_theta.cols() > 0 && std::count(mask.begin(), mask.end(), true) > s_theta.cols();
  if (project) {
    // P_perp = I - S (S^T W S)^-1 S^T W: what recalibrating theta would absorb is removed
    const Eigen::MatrixXd a = s_theta.transpose() * w * s_theta;
    const Eigen::VectorXd b = s_theta.transpose() * w * s;
    const Eigen::VectorXd coef = a.completeOrthogonalDecomposition().solve(b);
    st = s - s_theta * coef;
  }
  Score out;
  out.projected = project;
  out.signature = st;
  const double g = st.dot(w * r);
  const double info = st.dot(w * st);
  const double x2 = r.dot(w * r);
  if (info > 0) {
    out.lm = g * g / info;
    out.step = g / info;
    out.p_value = chi2_sf(out.lm, 1);
    out.explained = x2 > 0 ? out.lm / x2 : 0.0;
    out.cosine = g / std::sqrt(info * x2 + std::numeric_limits<double>::min());
  }
  return out;
}

double gain_within_range(const Score& s, double baseline, double lo, double hi) {
  if (!(s.lm > 0) || s.step == 0) return 0.0;
  const double d = std::clamp(baseline + s.step, lo, hi) - baseline;
  const double t = d / s.step;   // in [0, 1]: 1 inside the range, 0 when the step points out of it
  return s.lm * t * (2 - t);
}

std::vector<int> lead_order(const std::vector<double>& gain, const std::vector<double>& screen_drop) {
  if (gain.size() != screen_drop.size()) throw std::invalid_argument("gap::lead_order: sizes differ");
  std::vector<int> order(gain.size());
  for (std::size_t c = 0; c < order.size(); ++c) order[c] = static_cast<int>(c);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const double ga = gain[static_cast<std::size_t>(a)], gb = gain[static_cast<std::size_t>(b)];
    // equal within rounding: on one fitted row every reachable linear model fits it exactly
    if (std::fabs(ga - gb) > 1e-9 * std::max({1.0, std::fabs(ga), std::fabs(gb)})) return ga > gb;
    return screen_drop[static_cast<std::size_t>(a)] > screen_drop[static_cast<std::size_t>(b)];
  });
  return order;
}

double signature_cosine(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Noise& noise, const std::vector<bool>& mask) {
  const Eigen::MatrixXd w = weight_matrix(noise, mask);
  const double ab = a.dot(w * b), aa = a.dot(w * a), bb = b.dot(w * b);
  return aa > 0 && bb > 0 ? ab / std::sqrt(aa * bb) : 0.0;
}

Eigen::VectorXd interpolate(const std::vector<std::pair<double, Eigen::VectorXd>>& ev, double eta) {
  std::vector<std::pair<double, Eigen::VectorXd>> e = ev;
  std::sort(e.begin(), e.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  if (eta <= e.front().first) return e.front().second;
  if (eta >= e.back().first) return e.back().second;
  for (std::size_t k = 1; k < e.size(); ++k)
    if (eta <= e[k].first) {
      const double t = (eta - e[k - 1].first) / (e[k].first - e[k - 1].first);
      return (1 - t) * e[k - 1].second + t * e[k].second;
    }
  return e.back().second;
}

namespace {
// chi2_at on n magnitudes evenly spaced over [a, b] (one when b <= a): the minimum and the
// chi2 <= min + max(1, min / dof) interval, dof the rows in `mask` minus one
Profile profile_on_grid(double a, double b, int n, const std::vector<bool>& mask, const std::function<double(double)>& chi2_at) {
  Profile p;
  p.chi2_min = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) {
    const double eta = b > a ? a + (b - a) * k / (n - 1) : a;
    const double c = chi2_at(eta);
    p.grid.push_back(eta);
    p.chi2.push_back(c);
    if (c < p.chi2_min) p.chi2_min = c, p.best = eta;
  }
  const long dof = std::max<long>(1, std::count(mask.begin(), mask.end(), true) - 1);
  const double delta = std::max(1.0, p.chi2_min / static_cast<double>(dof));
  p.lo = p.hi = p.best;
  for (std::size_t k = 0; k < p.grid.size(); ++k)
    if (p.chi2[k] <= p.chi2_min + delta) p.lo = std::min(p.lo, p.grid[k]), p.hi = std::max(p.hi, p.grid[k]);
  return p;
}
}  // namespace

Profile fit_profile(const std::vector<std::pair<double, Eigen::VectorXd>>& ev, const Eigen::VectorXd& observed, const Noise& noise,
                    const std::vector<bool>& mask, double lo, double hi) {
  const Eigen::MatrixXd w = weight_matrix(noise, mask);
  // only between evaluated magnitudes: the interpolation is not trusted outside them
  double emin = ev.front().first, emax = ev.front().first;
  for (const auto& x : ev) emin = std::min(emin, x.first), emax = std::max(emax, x.first);
  return profile_on_grid(std::max(lo, emin), std::min(hi, emax), 401, mask, [&](double eta) {
    const Eigen::VectorXd r = observed - interpolate(ev, eta);
    return r.dot(w * r);
  });
}

bool has_magnitude(const std::vector<std::pair<double, Eigen::VectorXd>>& ev, double eta) {
  return std::any_of(ev.begin(), ev.end(), [&](const auto& e) { return std::fabs(e.first - eta) <= 1e-12 * std::max(1.0, std::fabs(eta)); });
}

double linear_half_width(const Eigen::VectorXd& s, const Noise& noise, const std::vector<bool>& mask, double chi2_min, long dof) {
  const double info = s.dot(weight_matrix(noise, mask) * s);
  if (!(info > 0)) return std::numeric_limits<double>::infinity();
  const double scale = dof > 0 ? std::max(1.0, chi2_min / static_cast<double>(dof)) : 1.0;
  return std::sqrt(scale / info);
}

double excess_rms_z(double chi2, long n) { return n > 0 ? std::sqrt(std::max(0.0, chi2 / static_cast<double>(n) - 1.0)) : 0.0; }

double excess_shrink(double chi2_before, double chi2_after, long n) {
  const double before = excess_rms_z(chi2_before, n);
  return before > 0 ? 1.0 - excess_rms_z(chi2_after, n) / before : std::nan("");
}

std::vector<std::pair<double, Eigen::VectorXd>> seed_mean_picture(const std::vector<std::pair<double, Eigen::VectorXd>>& seed0,
                                                                  const std::vector<std::pair<double, Eigen::VectorXd>>& mean) {
  if (seed0.empty() || mean.empty()) throw std::invalid_argument("seed_mean_picture: no runs");
  // the seed-mean-minus-seed-0 difference at every magnitude run on all seeds
  std::vector<std::pair<double, Eigen::VectorXd>> diff;
  for (const auto& [eta, m] : mean) {
    const auto at = std::find_if(seed0.begin(), seed0.end(), [&](const auto& e) { return std::fabs(e.first - eta) <= 1e-12 * std::max(1.0, std::fabs(eta)); });
    if (at == seed0.end()) throw std::invalid_argument("seed_mean_picture: a magnitude run on every seed has no seed-0 run");
    if (!has_magnitude(diff, at->first)) diff.push_back({at->first, m - at->second});   // a magnitude given twice counts once
  }
  std::vector<std::pair<double, Eigen::VectorXd>> pic;
  for (const auto& [eta, y] : seed0) pic.push_back({eta, y + interpolate(diff, eta)});
  std::sort(pic.begin(), pic.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  return pic;
}

double confirmation_magnitude(double fitted, double baseline, double step, double lo, double hi, double screen) {
  const double tol = 0.02 * (hi - lo);   // as the seed-mean step's "already run"
  if (std::fabs(fitted - baseline) >= tol) return fitted;
  const double one_step = baseline + step;
  const bool usable = std::isfinite(one_step) && one_step >= lo && one_step <= hi && std::fabs(one_step - baseline) >= tol;
  return usable ? one_step : screen;
}

double seed_mean_step(const std::vector<std::pair<double, Eigen::VectorXd>>& pic, const Eigen::VectorXd& observed, const Noise& noise,
                      const std::vector<bool>& mask, double lo, double hi, double baseline) {
  const Profile p = fit_profile(pic, observed, noise, mask, lo, hi);
  if (pic.size() < 2) return p.best;
  std::vector<std::pair<double, Eigen::VectorXd>> e = pic;
  std::sort(e.begin(), e.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  const bool at_top = std::fabs(p.best - e.back().first) < 1e-12 && e.back().first < hi;
  const bool at_bottom = std::fabs(p.best - e.front().first) < 1e-12 && e.front().first > lo;
  if (!at_top && !at_bottom) return p.best;
  // Gauss-Newton on the end segment: y(eta) = y_end + J (eta - eta_end)
  const auto& end = at_top ? e.back() : e.front();
  const auto& next = at_top ? e[e.size() - 2] : e[1];
  const Eigen::VectorXd J = (end.second - next.second) / (end.first - next.first);
  const Eigen::MatrixXd w = weight_matrix(noise, mask);
  const double jwj = J.dot(w * J), jwr = J.dot(w * (observed - end.second));
  if (!(jwj > 0)) return p.best;
  const double reach = std::max(std::fabs(end.first - baseline), 1e-12);
  const double eta = end.first + jwr / jwj;
  return at_top ? std::clamp(eta, end.first, std::min(hi, end.first + reach)) : std::clamp(eta, std::max(lo, end.first - reach), end.first);
}

std::vector<bool> fits_about_as_well(const std::vector<double>& chi2_fit, long dof) {
  if (chi2_fit.empty()) return {};
  const double best = *std::min_element(chi2_fit.begin(), chi2_fit.end());
  const double c = std::max(1.0, best / static_cast<double>(std::max<long>(1, dof)));
  std::vector<bool> ok;
  for (double x : chi2_fit) ok.push_back((x - best) / c <= 10.83);
  return ok;
}

bool heldout_tie(double a, double b) { return std::fabs(a - b) < std::max(2.0, 0.1 * std::min(a, b)); }

std::vector<std::size_t> verdict_order(const std::vector<double>& chi2_fit, const std::vector<double>& chi2_heldout,
                                       const std::vector<bool>& admissible) {
  if (chi2_fit.size() != chi2_heldout.size() || chi2_fit.size() != admissible.size())
    throw std::invalid_argument("gap::verdict_order: " + std::to_string(chi2_fit.size()) + " fitted, " +
                                std::to_string(chi2_heldout.size()) + " held-out chi2 and " +
                                std::to_string(admissible.size()) + " admissible flags");
  std::vector<std::size_t> order(chi2_fit.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (admissible[a] != admissible[b]) return static_cast<bool>(admissible[a]);
    return chi2_heldout[a] < chi2_heldout[b];
  });
  if (order.empty() || !admissible[order.front()]) return order;
  // the tie with the lowest held-out chi2 goes to the best fitted rows
  std::size_t pick = 0;
  for (std::size_t k = 1; k < order.size() && admissible[order[k]]; ++k)
    if (heldout_tie(chi2_heldout[order[k]], chi2_heldout[order.front()]) && chi2_fit[order[k]] < chi2_fit[order[pick]]) pick = k;
  std::rotate(order.begin(), order.begin() + static_cast<long>(pick), order.begin() + static_cast<long>(pick) + 1);
  return order;
}

double refine_step(std::vector<std::pair<double, double>> chi2_at, double tol) {
  const double none = std::numeric_limits<double>::quiet_NaN();
  std::sort(chi2_at.begin(), chi2_at.end());
  if (chi2_at.size() < 3) return none;
  std::size_t i = 0;
  for (std::size_t k = 1; k < chi2_at.size(); ++k)
    if (chi2_at[k].second < chi2_at[i].second) i = k;
  if (i == 0 || i + 1 == chi2_at.size()) return none;
  const auto [a, fa] = chi2_at[i - 1];
  const auto [b, fb] = chi2_at[i];
  const auto [c, fc] = chi2_at[i + 1];
  if (c - a < 2 * tol) return none;
  const auto far_from_runs = [&](double x) {
    return x > a + tol && x < c - tol && std::fabs(x - b) >= tol;   // inside the runs' bracket, so inside the range
  };
  // vertex of the parabola through (a, fa), (b, fb), (c, fc)
  const double p = (b - a) * (b - a) * (fb - fc) - (b - c) * (b - c) * (fb - fa);
  const double q = (b - a) * (fb - fc) - (b - c) * (fb - fa);
  if (q != 0) {
    const double v = b - 0.5 * p / q;
    if (std::isfinite(v) && far_from_runs(v)) return v;
  }
  const double m = (b - a > c - b) ? 0.5 * (a + b) : 0.5 * (b + c);
  return far_from_runs(m) ? m : none;
}

namespace {
// The fitted rows' own evidence for one fitted magnitude: the chi2 drop, scaled by max(1, chi2 / dof)
// as fits_about_as_well scales, beyond the likelihood ratio at p = 0.001
bool decisive_fit(double fit_base, double fit, long dof) {
  const double scale = std::max(1.0, fit / static_cast<double>(std::max<long>(1, dof)));
  return (fit_base - fit) / scale > 10.83;
}
}  // namespace

bool own_evidence(double fit_base, double fit, long dof, double heldout_base, double heldout) {
  return decisive_fit(fit_base, fit, dof) && heldout_base - heldout >= 4.0;
}

bool explains_gap(double fit_base, double fit, long dof, double heldout_base, double heldout, int n_heldout, double shrink) {
  const bool confirmed_out = heldout_base - heldout >= 4.0;
  const bool candidate_out_ok = chi2_sf(heldout, n_heldout) > 0.01;
  if (chi2_sf(heldout_base, n_heldout) <= 0.01) return confirmed_out && (shrink >= 0.5 || candidate_out_ok);
  return (confirmed_out || decisive_fit(fit_base, fit, dof)) && candidate_out_ok;
}

LineStep line_search_step(const std::vector<std::pair<double, Eigen::VectorXd>>& means, const Eigen::VectorXd& observed, const Noise& noise,
                          const std::vector<bool>& mask, double lo, double hi, double tol) {
  LineStep out;
  std::vector<std::pair<double, Eigen::VectorXd>> e = means;
  std::sort(e.begin(), e.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  e.erase(std::unique(e.begin(), e.end(), [](const auto& x, const auto& y) { return x.first == y.first; }), e.end());
  if (e.size() < 2) return out;
  std::vector<double> f;
  for (const auto& [eta, y] : e) f.push_back(chi2(observed - y, noise, mask));
  const std::size_t i = static_cast<std::size_t>(std::min_element(f.begin(), f.end()) - f.begin());
  const double b = e[i].first, fb = f[i];
  const auto near_a_run = [&](double x) {
    return std::any_of(e.begin(), e.end(), [&](const auto& p) { return std::fabs(p.first - x) < tol; });
  };
  if (i > 0 && i + 1 < e.size()) {
    // bracketed: the minimum of the profile through the seed means between its neighbours (the mean
    // interpolated linearly in the magnitude, as fit_profile does), promising its chi2 there
    const Profile p = fit_profile({e[i - 1], e[i], e[i + 1]}, observed, noise, mask, lo, hi);
    if (near_a_run(p.best)) return out;
    out.eta = p.best;
    out.promise = std::min(p.chi2_min, fb);
    return out;
  }
  // the lowest is an end: step outwards, as far again as its neighbour, promising half the drop the
  // last two points' line would give there (the line overshoots where the chi2 curve flattens)
  const double n = e[i == 0 ? 1 : i - 1].first, fn = f[i == 0 ? 1 : i - 1];
  const double dir = b < n ? -1.0 : 1.0;
  const double next = std::clamp(b + dir * std::fabs(b - n), lo, hi);
  if (std::fabs(next - b) < tol) return out;
  out.eta = next;
  out.promise = std::max(0.0, fb - 0.5 * (fn - fb) * std::fabs(next - b) / std::fabs(b - n));
  return out;
}

ResponseModel fit_response(const std::vector<ResponseRun>& runs, int seeds, double center, double scale) {
  if (seeds < 1) throw std::invalid_argument("gap::fit_response: no seed");
  if (!(scale > 0)) throw std::invalid_argument("gap::fit_response: the magnitude's scale must be positive");
  if (runs.empty()) throw std::invalid_argument("gap::fit_response: no run");
  const Eigen::Index n_rows = runs.front().rows.size();
  std::vector<int> per_seed(static_cast<std::size_t>(seeds), 0);
  ResponseModel m;
  for (const auto& r : runs) {
    if (r.seed < 0 || r.seed >= seeds) throw std::invalid_argument("gap::fit_response: seed index " + std::to_string(r.seed) + " outside 0-" + std::to_string(seeds - 1));
    if (r.rows.size() != n_rows) throw std::invalid_argument("gap::fit_response: runs with differing numbers of rows");
    ++per_seed[static_cast<std::size_t>(r.seed)];
    m.magnitudes.push_back(r.eta);
  }
  if (std::find(per_seed.begin(), per_seed.end(), 0) != per_seed.end()) throw std::invalid_argument("gap::fit_response: a seed has no run");
  std::sort(m.magnitudes.begin(), m.magnitudes.end());
  m.magnitudes.erase(std::unique(m.magnitudes.begin(), m.magnitudes.end()), m.magnitudes.end());
  if (m.magnitudes.size() < 2) throw std::invalid_argument("gap::fit_response: fewer than two distinct magnitudes");
  m.seeds = seeds, m.runs = static_cast<int>(runs.size()), m.center = center, m.scale = scale;
  m.dof = m.runs - seeds - 1;
  const Eigen::Index p = seeds + 1;
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(m.runs, p), y(m.runs, n_rows);
  for (int k = 0; k < m.runs; ++k) {
    x(k, runs[static_cast<std::size_t>(k)].seed) = 1.0;
    x(k, seeds) = (runs[static_cast<std::size_t>(k)].eta - center) / scale;
    y.row(k) = runs[static_cast<std::size_t>(k)].rows.transpose();
  }
  const Eigen::MatrixXd xtx = x.transpose() * x;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(xtx);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) throw std::invalid_argument("gap::fit_response: the design is singular");
  m.xtx_inv = ldlt.solve(Eigen::MatrixXd::Identity(p, p));
  m.coef = m.xtx_inv * (x.transpose() * y);
  const Eigen::MatrixXd res = y - x * m.coef;
  m.resid_var = m.dof > 0 ? Eigen::VectorXd(res.colwise().squaredNorm().transpose() / static_cast<double>(m.dof)) : Eigen::VectorXd::Zero(n_rows);
  return m;
}

namespace {
// the design row of the seed mean at eta
Eigen::VectorXd mean_design(const ResponseModel& m, double eta) {
  Eigen::VectorXd v = Eigen::VectorXd::Constant(m.seeds + 1, 1.0 / m.seeds);
  v[m.seeds] = (eta - m.center) / m.scale;
  return v;
}
}  // namespace

Eigen::VectorXd ResponseModel::predict(double eta) const { return coef.transpose() * mean_design(*this, eta); }

Noise ResponseModel::noise_at(const Noise& base, double eta) const {
  const Eigen::VectorXd v = mean_design(*this, eta);
  const double lev = v.dot(xtx_inv * v);
  const Eigen::VectorXd add = resid_var * lev;
  if (base.cov.size() == 0) return Noise((base.sigma.cwiseAbs2() + add).cwiseSqrt());
  Eigen::MatrixXd c = base.cov;
  c.diagonal() += add;
  return Noise((base.sigma.cwiseAbs2() + add).cwiseSqrt(), c);
}

Profile response_profile(const ResponseModel& m, const Eigen::VectorXd& observed, const Noise& noise, const std::vector<bool>& mask,
                         double a, double b) {
  return profile_on_grid(a, b, 201, mask, [&](double eta) { return chi2(observed - m.predict(eta), m.noise_at(noise, eta), mask); });
}

std::pair<double, double> window_around(std::vector<double> at_every_seed, double at) {
  if (at_every_seed.empty()) throw std::invalid_argument("window_around: no magnitudes");
  std::sort(at_every_seed.begin(), at_every_seed.end());
  const auto& v = at_every_seed;
  std::size_t i = 0;
  for (std::size_t k = 0; k < v.size(); ++k)
    if (std::fabs(v[k] - at) < std::fabs(v[i] - at)) i = k;
  return {v[i > 0 ? i - 1 : i], v[i + 1 < v.size() ? i + 1 : i]};
}

Bracket bracket_step(const std::vector<double>& at_every_seed, double minimum, double baseline, double lo, double hi, double tol) {
  Bracket b;
  if (at_every_seed.empty() || !std::isfinite(minimum)) return b;
  const double a = *std::min_element(at_every_seed.begin(), at_every_seed.end(),
                                     [&](double u, double v) { return std::fabs(u - minimum) < std::fabs(v - minimum); });
  if (std::fabs(a - baseline) <= tol) return b;
  const double dir = a > baseline ? 1.0 : -1.0;
  if ((minimum - a) * dir <= -tol) return b;   // the minimum lies inside, towards the baseline
  double inner = baseline;   // the nearest magnitude run on every seed on the baseline's side of a
  for (double e : at_every_seed) {
    if ((e - a) * dir > 0) return b;   // a run beyond bounds it
    if ((a - e) * dir > 0 && std::fabs(a - e) < std::fabs(a - inner)) inner = e;
  }
  if ((dir > 0 ? hi - a : a - lo) <= tol) return b;
  b.step = std::clamp(a + (a - inner), lo, hi);
  b.edge = a;
  b.inner = inner;
  return b;
}

}  // namespace demlab::gap
