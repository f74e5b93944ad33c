#include "library/plan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace demlab::gap::library {

std::vector<int> directions(const Candidate& c) {
  const double tol = 1e-12 * std::max({1.0, std::fabs(c.lo), std::fabs(c.hi)});
  std::vector<int> d;
  if (c.hi - c.baseline > tol) d.push_back(+1);
  if (c.baseline - c.lo > tol) d.push_back(-1);
  return d;
}

std::vector<double> magnitudes(const Candidate& c, int direction) {
  if (direction != 1 && direction != -1) throw std::invalid_argument("library::magnitudes: direction must be +1 or -1");
  const double end = direction > 0 ? c.hi : c.lo;
  std::vector<double> m;
  for (double f : kSpanFractions) m.push_back(c.baseline + f * (end - c.baseline));
  m.back() = end;   // exactly the range's end, whatever the rounding of the product
  return m;
}

std::vector<Point> plan(const std::vector<Candidate>& catalogue, int seeds, int baseline_seeds) {
  if (seeds < 1) throw std::invalid_argument("library::plan: needs at least one seed");
  std::vector<Point> p;
  for (int s = 0; s < std::max(seeds, baseline_seeds); ++s) p.push_back(Point{"baseline", 0, 0.0, s});
  for (int s = 0; s < seeds; ++s)
    for (const Candidate& c : catalogue)
      for (int d : directions(c))
        for (double m : magnitudes(c, d)) p.push_back(Point{c.name, d, m, s});
  return p;
}

double load_cap(const std::vector<double>& baseline_failure_kPa, const std::vector<double>& ladder_kPa) {
  if (baseline_failure_kPa.empty()) throw std::invalid_argument("library::load_cap: no baseline run");
  if (ladder_kPa.empty()) throw std::invalid_argument("library::load_cap: the scenario has no load ladder");
  const double want = 2.5 * *std::max_element(baseline_failure_kPa.begin(), baseline_failure_kPa.end());
  for (double p : ladder_kPa)
    if (p >= want - 1e-9) return p;
  return ladder_kPa.back();
}

}  // namespace demlab::gap::library
