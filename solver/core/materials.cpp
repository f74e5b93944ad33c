#include "core/materials.hpp"

#include <cmath>
#include <numbers>

#include "util/errors.hpp"

namespace demlab::dem {

double restitution_beta(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

double effective_youngs(const Material& a, const Material& b) {
  return 1.0 / ((1.0 - a.poisson * a.poisson) / a.youngs + (1.0 - b.poisson * b.poisson) / b.youngs);
}

double effective_shear(const Material& a, const Material& b) {
  // 1/G* = 2(2-nu_i)(1+nu_i)/Y_i + 2(2-nu_j)(1+nu_j)/Y_j  (LIGGGHTS Geff; contact-model.md §0)
  return 1.0 / (2.0 * (2.0 - a.poisson) * (1.0 + a.poisson) / a.youngs +
                2.0 * (2.0 - b.poisson) * (1.0 + b.poisson) / b.youngs);
}

int MaterialTable::add(const Material& m) {
  const std::string where = "material '" + m.name + "'";
  if (!(m.youngs > 0.0) || !std::isfinite(m.youngs))
    throw InputError(range_message(where, "youngs_modulus", m.youngs, "must be > 0 Pa"));
  if (!(m.poisson > -1.0 && m.poisson < 0.5))
    throw InputError(range_message(where, "poisson_ratio", m.poisson, "allowed range (-1, 0.5)"));
  if (!(m.density >= 0.0) || !std::isfinite(m.density))
    throw InputError(range_message(where, "density", m.density, "must be >= 0 kg/m^3"));
  if (find(m.name) >= 0) throw InputError(where + ": defined twice");
  materials_.push_back(m);
  const int n = size();
  std::vector<PairCoefficients> c(n * n);
  std::vector<char> s(n * n, 0);
  for (int a = 0; a < n - 1; ++a)
    for (int b = 0; b < n - 1; ++b) {
      c[a * n + b] = coeffs_[a * (n - 1) + b];
      s[a * n + b] = coeff_set_[a * (n - 1) + b];
    }
  coeffs_.swap(c);
  coeff_set_.swap(s);
  finalized_ = false;
  return n - 1;
}

int MaterialTable::find(const std::string& name) const {
  for (int i = 0; i < size(); ++i)
    if (materials_[i].name == name) return i;
  return -1;
}

void MaterialTable::set_pair(int a, int b, const PairCoefficients& c) {
  DEMLAB_ASSERT(a >= 0 && b >= 0 && a < size() && b < size(), "material id out of range");
  const std::string where = "pair '" + materials_[a].name + "'-'" + materials_[b].name + "'";
  if (!(c.friction >= 0.0) || !std::isfinite(c.friction))
    throw InputError(range_message(where, "friction", c.friction, "must be >= 0"));
  // LIGGGHTS stops unless 0.05 < e <= 1 (contact-model.md §0).
  if (!(c.restitution > 0.05 && c.restitution <= 1.0))
    throw InputError(range_message(where, "restitution", c.restitution, "allowed range (0.05, 1]"));
  if (!(c.rolling_friction >= 0.0) || !std::isfinite(c.rolling_friction))
    throw InputError(range_message(where, "rolling_friction", c.rolling_friction, "must be >= 0"));
  const int n = size();
  coeffs_[a * n + b] = c;
  coeffs_[b * n + a] = c;
  coeff_set_[a * n + b] = coeff_set_[b * n + a] = 1;
  finalized_ = false;
}

void MaterialTable::finalize() {
  const int n = size();
  table_.assign(n * n, PairParams{});
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      if (!coeff_set_[a * n + b])
        throw InputError("pair '" + materials_[a].name + "'-'" + materials_[b].name +
                         "': no friction/restitution given; add it to the scenario's [[interaction]] list");
      const PairCoefficients& c = coeffs_[a * n + b];
      PairParams& p = table_[a * n + b];
      p.y_eff = effective_youngs(materials_[a], materials_[b]);
      p.g_eff = effective_shear(materials_[a], materials_[b]);
      p.beta = restitution_beta(c.restitution);
      p.friction = c.friction;
      p.rolling = c.rolling_friction;
      p.restitution = c.restitution;
      p.damping_ratio_t = std::sqrt(4.0 * p.g_eff / p.y_eff);
    }
  finalized_ = true;
}

double rayleigh_time(double radius, const Material& m) {
  const double g = m.youngs / (2.0 * (1.0 + m.poisson));
  return std::numbers::pi * radius * std::sqrt(m.density / g) / (0.1631 * m.poisson + 0.8766);
}

}  // namespace demlab::dem
