#include "core/chains.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

#include <Eigen/Eigenvalues>

namespace demlab::ana {

std::vector<double> particle_stress(const Frame& f) {
  std::vector<double> s(9 * static_cast<std::size_t>(f.n), 0.0);
  auto add = [&](int p, const double* F, double sign, const double* pt) {
    const double l[3] = {pt[0] - f.position[3 * p], pt[1] - f.position[3 * p + 1], pt[2] - f.position[3 * p + 2]};
    double* o = s.data() + 9 * static_cast<std::size_t>(p);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) o[3 * a + b] += sign * F[a] * l[b];
  };
  const std::size_t m = f.ci.size();
  for (std::size_t c = 0; c < m; ++c) {
    add(f.ci[c], &f.force[3 * c], 1.0, &f.point[3 * c]);
    if (f.cj[c] >= 0) add(f.cj[c], &f.force[3 * c], -1.0, &f.point[3 * c]);
  }
  for (int p = 0; p < f.n; ++p) {
    const double r = f.radius[p];
    const double inv_v = 1.0 / (4.0 / 3.0 * std::numbers::pi * r * r * r);
    for (int k = 0; k < 9; ++k) s[9 * static_cast<std::size_t>(p) + k] *= inv_v;
  }
  return s;
}

namespace {

double orientation(const Frame& f, const std::vector<int>& members) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int p : members) mean += Eigen::Vector3d(f.position[3 * p], f.position[3 * p + 1], f.position[3 * p + 2]);
  mean /= static_cast<double>(members.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int p : members) {
    const Eigen::Vector3d d = Eigen::Vector3d(f.position[3 * p], f.position[3 * p + 1], f.position[3 * p + 2]) - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d axis = es.eigenvectors().col(2);
  return std::acos(std::min(1.0, std::fabs(axis.z()))) * 180.0 / std::numbers::pi;
}

}  // namespace

ChainAnalysis analyze_chains(const Frame& f, const ChainOptions& opt) {
  ChainAnalysis out;
  const int n = f.n;
  const std::vector<double> s = particle_stress(f);
  out.sigma_min.assign(n, 0.0);
  out.direction.assign(3 * static_cast<std::size_t>(n), 0.0);
  std::vector<char> compressive(n, 0);
  double sum_abs = 0;
  int n_comp = 0;
  for (int p = 0; p < n; ++p) {
    Eigen::Matrix3d m;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) m(a, b) = 0.5 * (s[9 * p + 3 * a + b] + s[9 * p + 3 * b + a]);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m);
    const double lmin = es.eigenvalues()(0);
    if (lmin < -1e-14) {
      compressive[p] = 1;
      out.sigma_min[p] = lmin;
      const Eigen::Vector3d d = es.eigenvectors().col(0);
      for (int c = 0; c < 3; ++c) out.direction[3 * p + c] = d[c];
      sum_abs += -lmin;
      ++n_comp;
    }
  }
  const double threshold = n_comp ? opt.stress_factor * sum_abs / n_comp : 0.0;
  std::vector<char> qualifies(n, 0);
  for (int p = 0; p < n; ++p) qualifies[p] = compressive[p] && (!opt.stress_filter || -out.sigma_min[p] > threshold);

  // adjacency of grain-grain contacts (contact index per neighbour, for the link forces)
  std::vector<int> start(n + 1, 0);
  double fsum = 0;
  for (std::size_t c = 0; c < f.ci.size(); ++c)
    if (f.cj[c] >= 0) {
      ++start[f.ci[c] + 1];
      ++start[f.cj[c] + 1];
      fsum += f.normal_force[c];
      ++out.grain_contacts;
    }
  for (int p = 0; p < n; ++p) start[p + 1] += start[p];
  std::vector<int> nb(start[n]), nbc(start[n]), fill(start.begin(), start.end() - 1);
  for (std::size_t c = 0; c < f.ci.size(); ++c)
    if (f.cj[c] >= 0) {
      const int i = f.ci[c], j = f.cj[c];
      nb[fill[i]] = j;
      nbc[fill[i]++] = static_cast<int>(c);
      nb[fill[j]] = i;
      nbc[fill[j]++] = static_cast<int>(c);
    }
  out.mean_normal_force = out.grain_contacts ? fsum / out.grain_contacts : 0.0;
  double strong_sum = 0;
  int strong = 0;
  for (std::size_t c = 0; c < f.ci.size(); ++c)
    if (f.cj[c] >= 0 && f.normal_force[c] > out.mean_normal_force) {
      ++strong;
      strong_sum += f.normal_force[c];
    }
  out.strong_fraction = out.grain_contacts ? static_cast<double>(strong) / out.grain_contacts : 0.0;
  out.strong_load_share = fsum > 0 ? strong_sum / fsum : 0.0;

  // Peters chain search, depth-first with an explicit stack
  const double cos_a = std::cos(opt.alpha_deg * std::numbers::pi / 180.0);
  std::vector<int> chain_of(n, -1);
  std::vector<char> seeded(n, 0);
  auto dirv = [&](int p) { return Eigen::Vector3d(out.direction[3 * p], out.direction[3 * p + 1], out.direction[3 * p + 2]); };
  auto pos = [&](int p) { return Eigen::Vector3d(f.position[3 * p], f.position[3 * p + 1], f.position[3 * p + 2]); };
  struct Item {
    int p;
    Eigen::Vector3d dir;
    bool seed;
  };
  std::vector<Item> stack;
  std::vector<std::pair<int, int>> links;  // (member, member) links of the current chain, contact index
  std::vector<int> link_contacts;
  for (int seed = 0; seed < n; ++seed) {
    if (!qualifies[seed] || chain_of[seed] >= 0 || seeded[seed]) continue;
    seeded[seed] = 1;
    const int cid = static_cast<int>(out.chains.size());
    Chain ch;
    ch.members.push_back(seed);
    chain_of[seed] = cid;
    links.clear();
    link_contacts.clear();
    stack.clear();
    stack.push_back({seed, dirv(seed), true});
    while (!stack.empty()) {
      const Item it = stack.back();
      stack.pop_back();
      const Eigen::Vector3d xl = pos(it.p);
      for (int q = start[it.p]; q < start[it.p + 1]; ++q) {
        const int nn = nb[q];
        if (!qualifies[nn] || chain_of[nn] >= 0) continue;
        Eigen::Vector3d b = pos(nn) - xl;
        const double bl = b.norm();
        if (!(bl > 0)) continue;
        b /= bl;
        const double fw = b.dot(it.dir);
        if (it.seed ? std::fabs(fw) < cos_a : fw < cos_a) continue;  // forward test (sign-free at the seed)
        const Eigen::Vector3d dn = dirv(nn);
        const double bw = b.dot(dn);
        if (std::fabs(bw) < cos_a) continue;                              // backward test
        chain_of[nn] = cid;
        ch.members.push_back(nn);
        links.emplace_back(it.p, nn);
        link_contacts.push_back(nbc[q]);
        stack.push_back({nn, bw >= 0 ? dn : Eigen::Vector3d(-dn), false});
      }
    }
    if (static_cast<int>(ch.members.size()) < opt.min_length) {
      for (int p : ch.members) chain_of[p] = -1;
      for (int p : ch.members) seeded[p] = 1;  // not a seed again (keeps the search linear)
      continue;
    }
    if (!opt.stress_filter) {
      double mean = 0;
      for (int p : ch.members) mean += -out.sigma_min[p];
      mean /= static_cast<double>(ch.members.size());
      if (mean < threshold * (1.0 - 1e-9)) {  // equal to the mean (a uniform column) stays
        for (int p : ch.members) chain_of[p] = -2;  // assigned to a dropped chain
        continue;
      }
    }
    std::unordered_map<int, int> degree;
    for (const auto& [a, b] : links) {
      ++degree[a];
      ++degree[b];
    }
    for (const auto& [p, d] : degree) ch.branch_points += d > 2 ? 1 : 0;
    for (int c : link_contacts) ch.normal_force += f.normal_force[c];
    ch.orientation_deg = orientation(f, ch.members);
    out.chains.push_back(std::move(ch));
    for (int p : out.chains.back().members) chain_of[p] = cid;
  }

  // statistics
  out.length_histogram.assign(opt.histogram_bins, 0);
  double chain_force = 0, orient = 0, branches = 0;
  for (const Chain& ch : out.chains) {
    const int len = static_cast<int>(ch.members.size());
    const int bin = std::min(opt.histogram_bins - 1, len - opt.min_length);
    ++out.length_histogram[std::max(0, bin)];
    out.mean_length += len;
    out.max_length = std::max(out.max_length, len);
    chain_force += ch.normal_force;
    orient += ch.orientation_deg;
    branches += ch.branch_points;
    out.particles_in_chains += len;
  }
  const double nc = static_cast<double>(out.chains.size());
  if (nc > 0) {
    out.mean_length /= nc;
    out.mean_orientation_deg = orient / nc;
    out.branching = branches / nc;
  }
  out.load_share = fsum > 0 ? chain_force / fsum : 0.0;

  // the bulb: chains holding a grain in contact with the foundation
  std::vector<char> bulb_chain(out.chains.size(), 0);
  std::vector<int> final_chain(n, -1);
  for (std::size_t k = 0; k < out.chains.size(); ++k)
    for (int p : out.chains[k].members) final_chain[p] = static_cast<int>(k);
  for (std::size_t c = 0; c < f.ci.size(); ++c)
    if (f.cj[c] == -6 && final_chain[f.ci[c]] >= 0) bulb_chain[final_chain[f.ci[c]]] = 1;
  for (std::size_t k = 0; k < out.chains.size(); ++k) {
    if (!bulb_chain[k]) continue;
    for (int p : out.chains[k].members) {
      out.bulb_depth = std::max(out.bulb_depth, f.foundation_z - (f.position[3 * p + 2] - f.radius[p]));
      out.bulb_half_width = std::max(out.bulb_half_width, std::fabs(f.position[3 * p] - f.foundation_x_center) + f.radius[p]);
    }
  }
  return out;
}

Evolution compare_chains(const std::vector<std::vector<int>>& previous, const std::vector<std::vector<int>>& current) {
  Evolution e;
  std::unordered_map<int, int> owner;  // particle id -> current chain
  for (std::size_t k = 0; k < current.size(); ++k)
    for (int id : current[k]) owner[id] = static_cast<int>(k);
  std::vector<char> matched(current.size(), 0);
  for (const auto& a : previous) {
    std::unordered_map<int, int> overlap;
    for (int id : a) {
      auto it = owner.find(id);
      if (it != owner.end()) ++overlap[it->second];
    }
    bool persists = false;
    for (const auto& [k, common] : overlap) {
      const double uni = static_cast<double>(a.size() + current[k].size() - common);
      if (common / uni >= 0.5) {
        persists = true;
        matched[k] = 1;
      }
    }
    if (persists) ++e.persisting;
    else ++e.broken;
  }
  for (char m : matched) e.created += m ? 0 : 1;
  return e;
}

}  // namespace demlab::ana
