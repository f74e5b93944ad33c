#include "emulator/emulator.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "emulator/pchip.hpp"
#include "emulator/shrinkage.hpp"
#include "util/errors.hpp"

namespace demlab::gap::emulator {

namespace {

bool same_magnitude(double a, double b) { return std::fabs(a - b) <= 1e-9 * std::max({1.0, std::fabs(a), std::fabs(b)}); }

}  // namespace

Emulator::Emulator(const std::vector<Candidate>& catalogue, const std::vector<Sample>& samples) {
  std::map<int, Eigen::VectorXd> base;
  Eigen::Index n = -1;
  for (const Sample& s : samples) {
    if (n < 0) n = s.rows.size();
    if (s.rows.size() != n) throw InputError("the library's runs give " + std::to_string(s.rows.size()) + " and " + std::to_string(n) + " rows");
    if (s.candidate == "baseline") base[s.seed] = s.rows;
  }
  if (base.size() < 2)
    throw InputError("the library has the baseline on " + std::to_string(base.size()) + " seed(s); the packing noise needs at least 2");
  std::vector<Eigen::VectorXd> b;
  for (const auto& [seed, y] : base) b.push_back(y);
  n0_ = static_cast<int>(b.size());
  base_mean_ = Eigen::VectorXd::Zero(n);
  for (const auto& y : b) base_mean_ += y;
  base_mean_ /= n0_;
  base_cov_ = shrunk_covariance(b).cov;

  for (const Candidate& c : catalogue) {
    // the candidate's runs by magnitude, each with its seed; only seeds the baseline has pair up
    std::vector<std::pair<double, std::vector<std::pair<int, const Eigen::VectorXd*>>>> by;
    for (const Sample& s : samples) {
      if (s.candidate != c.name || !base.count(s.seed)) continue;
      auto it = std::find_if(by.begin(), by.end(), [&](const auto& x) { return same_magnitude(x.first, s.magnitude); });
      if (it == by.end()) {
        by.push_back({s.magnitude, {}});
        it = by.end() - 1;
      }
      it->second.push_back({s.seed, &s.rows});
    }
    if (by.empty()) continue;
    std::vector<Node> nodes;
    Node zero;
    zero.eta = c.baseline;
    zero.seeds = n0_;
    zero.d_mean = Eigen::VectorXd::Zero(n);
    zero.d_cov = Eigen::MatrixXd::Zero(n, n);
    zero.packing = base_cov_;
    nodes.push_back(zero);
    for (const auto& [eta, runs] : by) {
      if (same_magnitude(eta, c.baseline)) continue;
      Node x;
      x.eta = eta;
      x.seeds = static_cast<int>(runs.size());
      std::vector<Eigen::VectorXd> d, y;
      for (const auto& [seed, rows] : runs) {
        d.push_back(*rows - base.at(seed));
        y.push_back(*rows);
      }
      x.d_mean = Eigen::VectorXd::Zero(n);
      for (const auto& v : d) x.d_mean += v;
      x.d_mean /= x.seeds;
      // one seed gives no spread of its own: the baseline's packing noise stands in for both (the
      // paired difference of one packing scatters by less than that, so this errs on the wide side)
      x.d_cov = x.seeds >= 2 ? shrunk_covariance(d).cov : base_cov_;
      x.packing = x.seeds >= 2 ? shrunk_covariance(y).cov : base_cov_;
      nodes.push_back(std::move(x));
    }
    std::sort(nodes.begin(), nodes.end(), [](const Node& a, const Node& b2) { return a.eta < b2.eta; });
    cands_.push_back(c);
    nodes_.push_back(std::move(nodes));
  }
}

Prediction Emulator::baseline() const {
  return {base_mean_, base_cov_, base_cov_ / n0_, n0_ - 1};
}

std::vector<double> Emulator::nodes(std::size_t c) const {
  std::vector<double> x;
  for (const Node& k : nodes_.at(c)) x.push_back(k.eta);
  return x;
}

std::vector<int> Emulator::seeds_at(std::size_t c) const {
  std::vector<int> s;
  for (const Node& k : nodes_.at(c)) s.push_back(k.seeds);
  return s;
}

std::pair<double, double> Emulator::span(std::size_t c) const { return {nodes_.at(c).front().eta, nodes_.at(c).back().eta}; }

Prediction Emulator::at(std::size_t c, double eta) const {
  const std::vector<Node>& nd = nodes_.at(c);
  std::vector<double> x;
  std::vector<Eigen::VectorXd> d;
  for (const Node& k : nd) x.push_back(k.eta), d.push_back(k.d_mean);
  const double e = std::clamp(eta, x.front(), x.back());
  // the bracketing nodes and the weight of the upper one, for the covariances
  std::size_t hi = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), e) - x.begin());
  hi = std::clamp<std::size_t>(hi, 1, x.size() - 1);
  const std::size_t lo = x.size() == 1 ? 0 : hi - 1;
  if (x.size() == 1) hi = 0;
  const double w = hi == lo ? 0.0 : (e - x[lo]) / (x[hi] - x[lo]);
  Prediction p;
  p.mean = base_mean_ + pchip(x, d, e);
  p.packing = (1 - w) * nd[lo].packing + w * nd[hi].packing;
  p.emulator = base_cov_ / n0_ + (1 - w) * nd[lo].d_cov / nd[lo].seeds + w * nd[hi].d_cov / nd[hi].seeds;
  // the fewer seeds of the two nodes (a node with one seed borrows the baseline's estimate)
  const auto dof = [&](const Node& k) { return k.seeds >= 2 ? k.seeds - 1 : n0_ - 1; };
  p.packing_dof = std::min(dof(nd[lo]), dof(nd[hi]));
  return p;
}

}  // namespace demlab::gap::emulator
