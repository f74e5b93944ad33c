#include "core/measures.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/neighbor/neighbor.hpp"

namespace demlab::dem {

void contact_counts(const Model& m, const State& s, std::vector<int>& gg, std::vector<int>& surf) {
  gg.assign(s.n, 0);
  surf.assign(s.n, 0);
  for (int i = 0; i < s.n; ++i)
    for (int k = s.pairs.row.empty() ? 0 : s.pairs.row[i]; k < (s.pairs.row.empty() ? 0 : s.pairs.row[i + 1]); ++k) {
      const int j = s.pairs.col[k];
      const double rs = s.radius[i] + s.radius[j];
      if ((s.x.col(i) - s.x.col(j)).squaredNorm() < rs * rs) {
        ++gg[i];
        ++gg[j];
      }
    }
  for (std::size_t w = 0; w < m.walls.size() && w < s.walls.size(); ++w)
    for (int i : s.walls[w].idx)
      if (m.walls[w].normal.dot(s.x.col(i)) - m.walls[w].offset < s.radius[i]) ++surf[i];
  if (m.foundation.enabled)
    for (int i : s.foundation_contacts.idx) {
      Vec3 nrm;
      if (foundation_distance(m.foundation, s.foundation.z, s.x.col(i), nrm) < s.radius[i]) ++surf[i];
    }
}

Quietness quietness(const Model& m, const State& s) {
  Quietness q;
  double ke_t = 0, ke_r = 0, mtot = 0, vmax2 = 0, fnet = 0;
  for (int i = 0; i < s.n; ++i) {
    const double v2 = s.v.col(i).squaredNorm();
    ke_t += 0.5 * s.mass[i] * v2;
    ke_r += 0.5 * s.omega.col(i).squaredNorm() / s.inv_inertia[i];
    mtot += s.mass[i];
    vmax2 = std::max(vmax2, v2);
    fnet += s.force.col(i).norm();
  }
  q.kinetic_energy = ke_t + ke_r;
  q.v_rms = mtot > 0 ? std::sqrt(2 * ke_t / mtot) : 0;
  q.v_max = std::sqrt(vmax2);
  // mean contact force magnitude: recompute the elastic Hertz force of each touching pair
  double fsum = 0;
  int nc = 0;
  if (!s.pairs.row.empty())
    for (int i = 0; i < s.n; ++i)
      for (int k = s.pairs.row[i]; k < s.pairs.row[i + 1]; ++k) {
        const int j = s.pairs.col[k];
        const double rs = s.radius[i] + s.radius[j];
        const double r = (s.x.col(i) - s.x.col(j)).norm();
        if (r >= rs) continue;
        const double delta = rs - r;
        const double reff = s.radius[i] * s.radius[j] / rs;
        fsum += 4.0 / 3.0 * m.materials.pair(s.material[i], s.material[j]).y_eff * std::sqrt(reff * delta) * delta;
        ++nc;
      }
  q.contacts = nc;
  std::vector<int> gg, surf;
  contact_counts(m, s, gg, surf);
  for (int c : surf) q.wall_contacts += c;
  if (nc > 0 && s.n > 0) q.unbalanced_ratio = (fnet / s.n) / (fsum / nc);
  return q;
}

BedReport analyze_bed(const Model& m, const State& s, double W, double T, int mat) {
  BedReport b;
  double vs = 0, dsum = 0;
  int n = 0;
  for (int i = 0; i < s.n; ++i) {
    if (mat >= 0 && s.material[i] != mat) continue;
    ++n;
    dsum += 2 * s.radius[i];
    vs += 4.0 / 3.0 * std::numbers::pi * std::pow(s.radius[i], 3);
  }
  b.grains = n;
  if (n == 0) return b;
  b.mean_diameter = dsum / n;
  const int nb = std::max(1, static_cast<int>(W / b.mean_diameter));
  std::vector<double> tops(nb, 0.0);
  for (int i = 0; i < s.n; ++i) {
    if (mat >= 0 && s.material[i] != mat) continue;
    const int k = std::clamp(static_cast<int>(s.x(0, i) / W * nb), 0, nb - 1);
    tops[k] = std::max(tops[k], s.x(2, i) + s.radius[i]);
  }
  double h = 0;
  for (double t : tops) h += t;
  h /= nb;
  b.surface_height = h;
  b.surface_min = *std::min_element(tops.begin(), tops.end());
  b.surface_max = *std::max_element(tops.begin(), tops.end());
  b.porosity_bulk = 1 - vs / (W * T * h);
  double vsl = 0;
  for (int i = 0; i < s.n; ++i) {
    if (mat >= 0 && s.material[i] != mat) continue;
    if (s.x(2, i) >= 0.2 * h && s.x(2, i) < 0.8 * h) vsl += 4.0 / 3.0 * std::numbers::pi * std::pow(s.radius[i], 3);
  }
  b.porosity_interior = 1 - vsl / (W * T * 0.6 * h);
  std::vector<int> gg, surf;
  contact_counts(m, s, gg, surf);
  long zsum = 0, zmech = 0;
  int nmech = 0;
  for (int i = 0; i < s.n; ++i) {
    if (mat >= 0 && s.material[i] != mat) continue;
    zsum += gg[i];
    if (gg[i] + surf[i] >= 2) {
      zmech += gg[i];
      ++nmech;
    }
  }
  b.coordination = static_cast<double>(zsum) / n;
  b.coordination_mech = nmech ? static_cast<double>(zmech) / nmech : 0.0;
  return b;
}

}  // namespace demlab::dem
