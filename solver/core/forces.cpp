#include "core/forces.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/contact/contact_law.hpp"
#include "core/neighbor/neighbor.hpp"

namespace demlab::dem {

namespace {

inline Vec3 col3(const double* p, int i) { return Vec3(p[3 * i], p[3 * i + 1], p[3 * i + 2]); }
inline void put3(double* p, std::size_t k, const Vec3& v) {
  p[3 * k] = v.x();
  p[3 * k + 1] = v.y();
  p[3 * k + 2] = v.z();
}

struct OverlapWarn {
  long count = 0;
  int first = -1;   // smallest particle id with an excessive overlap
  double max_ratio = 0.0;
};

// Stage 3: every listed pair, rows in parallel. The row's own sums (body forces first, then its pairs
// in list order) stay in registers; the j-side contribution goes to the pair's column slot.
template <class Law>
void pair_forces(const Model& m, State& s, Workspace& ws, const LawOptions& opt, OverlapWarn& warn) {
  const int n = s.n;
  const double* x = s.x.data();
  const double* v = s.v.data();
  const double* w = s.omega.data();
  const double* rad = s.radius.data();
  const double* mass = s.mass.data();
  const int* mat = s.material.data();
  const int* row = s.pairs.row.data();
  const int* col = s.pairs.col.data();
  const int* cpos = ws.col_pos.data();
  double* shear = s.pairs.shear.data();
  double* roll = s.pairs.roll.empty() ? nullptr : s.pairs.roll.data();
  double* cf_out = ws.col_force.data();
  double* ct_out = ws.col_torque.data();
  unsigned char* touch = ws.col_touch.data();
  const double* ext = s.external_force.data();
  double* f = s.force.data();
  double* t = s.torque.data();
  const double g0 = m.gravity.x(), g1 = m.gravity.y(), g2 = m.gravity.z();
  const double dt = m.dt;
  const MaterialTable& mt = m.materials;
  const double warn_frac = m.overlap_warn_fraction;
  const int* ids = s.id.data();
  long wcount = 0;
  int wfirst = std::numeric_limits<int>::max();
  double wmax = 0.0;

#pragma omp parallel for schedule(dynamic, 512) if (s.n > kParallelMin) reduction(+ : wcount) reduction(min : wfirst) \
    reduction(max : wmax)
  for (int i = 0; i < n; ++i) {
    const double xi0 = x[3 * i], xi1 = x[3 * i + 1], xi2 = x[3 * i + 2];
    const double ri = rad[i];
    Vec3 fi(ext[3 * i] + mass[i] * g0, ext[3 * i + 1] + mass[i] * g1, ext[3 * i + 2] + mass[i] * g2);
    Vec3 ti = Vec3::Zero();
    for (int k = row[i]; k < row[i + 1]; ++k) {
      const int j = col[k];
      const int c = cpos[k];
      const double d0 = xi0 - x[3 * j], d1 = xi1 - x[3 * j + 1], d2 = xi2 - x[3 * j + 2];
      const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
      const double rs = ri + rad[j];
      if (r2 >= rs * rs) {
        // not touching: history cleared (LIGGGHTS surfacesClose), no force
        shear[3 * k] = shear[3 * k + 1] = shear[3 * k + 2] = 0.0;
        if constexpr (Law::RollingModel::kHasHistory) roll[3 * k] = roll[3 * k + 1] = roll[3 * k + 2] = 0.0;
        touch[c] = 0;
        continue;
      }
      const double r = std::sqrt(r2);
      const PairGeometry g = sphere_sphere_geometry(Vec3(d0, d1, d2), r, ri, rad[j], mass[i], mass[j],
                                                    col3(v, i), col3(v, j), col3(w, i), col3(w, j));
      const double ratio = g.delta / std::min(ri, rad[j]);
      wmax = std::max(wmax, ratio);
      if (ratio > warn_frac) {
        ++wcount;
        wfirst = std::min(wfirst, std::min(ids[i], ids[j]));
      }
      ContactHistory h{shear + 3 * k, roll ? roll + 3 * k : nullptr};
      const ContactForce cf = Law::evaluate(mt.pair(mat[i], mat[j]), g, h, dt, opt);
      fi += cf.force;
      ti += cf.torque_i;
      put3(cf_out, c, -cf.force);
      put3(ct_out, c, cf.torque_j);
      touch[c] = 1;
    }
    put3(f, i, fi);
    put3(t, i, ti);
  }
  warn.count += wcount;
  if (wcount) warn.first = warn.first < 0 ? wfirst : std::min(warn.first, wfirst);
  warn.max_ratio = std::max(warn.max_ratio, wmax);
}

// Stage 4: add each particle's column (pairs (i, j) with j = this particle) in ascending pair order.
void gather(State& s, const Workspace& ws) {
  const int n = s.n;
  const int* crow = ws.col_row.data();
  const double* cf = ws.col_force.data();
  const double* ct = ws.col_torque.data();
  const unsigned char* touch = ws.col_touch.data();
  double* f = s.force.data();
  double* t = s.torque.data();
#pragma omp parallel for schedule(static) if (s.n > kParallelMin)
  for (int j = 0; j < n; ++j) {
    const int c0 = crow[j], c1 = crow[j + 1];
    if (c0 == c1) continue;
    double f0 = f[3 * j], f1 = f[3 * j + 1], f2 = f[3 * j + 2];
    double t0 = t[3 * j], t1 = t[3 * j + 1], t2 = t[3 * j + 2];
    for (int c = c0; c < c1; ++c) {
      if (!touch[c]) continue;
      f0 += cf[3 * c];
      f1 += cf[3 * c + 1];
      f2 += cf[3 * c + 2];
      t0 += ct[3 * c];
      t1 += ct[3 * c + 1];
      t2 += ct[3 * c + 2];
    }
    f[3 * j] = f0;
    f[3 * j + 1] = f1;
    f[3 * j + 2] = f2;
    t[3 * j] = t0;
    t[3 * j + 1] = t1;
    t[3 * j + 2] = t2;
  }
}

// Stage 5a: fixed planes. Each wall is one parallel loop; a particle appears once per wall.
template <class Law>
void wall_forces(const Model& m, State& s, const LawOptions& opt, OverlapWarn& warn) {
  const bool roll_hist = Law::RollingModel::kHasHistory;
  for (std::size_t w = 0; w < m.walls.size(); ++w) {
    const PlaneWall& pw = m.walls[w];
    SurfaceList& list = s.walls[w];
    const int ne = list.size();
    long wcount = 0;
    int wfirst = std::numeric_limits<int>::max();
    double wmax = 0.0;
#pragma omp parallel for schedule(static) if (s.n > kParallelMin) reduction(+ : wcount) reduction(min : wfirst) \
    reduction(max : wmax)
    for (int e = 0; e < ne; ++e) {
      const int i = list.idx[e];
      const double ri = s.radius[i];
      const double dist = pw.normal.dot(s.x.col(i)) - pw.offset;
      double* sh = list.shear.data() + 3 * e;
      double* rh = roll_hist ? list.roll.data() + 3 * e : nullptr;
      if (!(dist < ri)) {
        sh[0] = sh[1] = sh[2] = 0.0;
        if (rh) rh[0] = rh[1] = rh[2] = 0.0;
        continue;
      }
      const PairGeometry g = sphere_wall_geometry(pw.normal, dist, ri, s.mass[i], s.v.col(i),
                                                  s.omega.col(i), Vec3::Zero());
      const double ratio = g.delta / ri;
      wmax = std::max(wmax, ratio);
      if (ratio > m.overlap_warn_fraction) {
        ++wcount;
        wfirst = std::min(wfirst, s.id[i]);
      }
      const ContactForce cf =
          Law::evaluate(m.materials.pair(s.material[i], pw.material), g, ContactHistory{sh, rh}, m.dt, opt);
      s.force.col(i) += cf.force;
      s.torque.col(i) += cf.torque_i;
    }
    warn.count += wcount;
    if (wcount) warn.first = warn.first < 0 ? wfirst : std::min(warn.first, wfirst);
    warn.max_ratio = std::max(warn.max_ratio, wmax);
  }
}

// Stage 5b: the foundation block; its reaction is reduced serially in candidate order.
template <class Law>
void foundation_forces(const Model& m, State& s, Workspace& ws, const LawOptions& opt, OverlapWarn& warn) {
  FoundationState& fs = s.foundation;
  fs.grain_force.setZero();
  fs.base_force = fs.side_force = 0.0;
  if (!m.foundation.enabled) return;
  SurfaceList& list = s.foundation_contacts;
  const int ne = list.size();
  const bool roll_hist = Law::RollingModel::kHasHistory;
  const Vec3 vwall(0.0, 0.0, fs.vz);
  long inside = 0;
  int inside_first = std::numeric_limits<int>::max();
  long wcount = 0;
  int wfirst = std::numeric_limits<int>::max();
  double wmax = 0.0;
#pragma omp parallel for schedule(static) if (s.n > kParallelMin) reduction(+ : inside, wcount) \
    reduction(min : inside_first, wfirst) reduction(max : wmax)
  for (int e = 0; e < ne; ++e) {
    const int i = list.idx[e];
    const double ri = s.radius[i];
    Vec3 nrm;
    const double dist = foundation_distance(m.foundation, fs.z, s.x.col(i), nrm);
    double* sh = list.shear.data() + 3 * e;
    double* rh = roll_hist ? list.roll.data() + 3 * e : nullptr;
    double* out = ws.foundation_force.data() + 3 * e;
    if (!(dist < ri)) {
      sh[0] = sh[1] = sh[2] = 0.0;
      if (rh) rh[0] = rh[1] = rh[2] = 0.0;
      out[0] = out[1] = out[2] = 0.0;
      ws.foundation_on_base[e] = 0;
      continue;
    }
    if (dist <= 0.0) {
      ++inside;
      inside_first = std::min(inside_first, s.id[i]);
    }
    const double d = std::max(dist, 1e-3 * ri);  // keep the lever-arm ratio finite when inside
    const PairGeometry g = sphere_wall_geometry(nrm, d, ri, s.mass[i], s.v.col(i), s.omega.col(i), vwall);
    const double ratio = g.delta / ri;
    wmax = std::max(wmax, ratio);
    if (ratio > m.overlap_warn_fraction) {
      ++wcount;
      wfirst = std::min(wfirst, s.id[i]);
    }
    const ContactForce cf = Law::evaluate(m.materials.pair(s.material[i], m.foundation.material), g,
                                          ContactHistory{sh, rh}, m.dt, opt);
    s.force.col(i) += cf.force;
    s.torque.col(i) += cf.torque_i;
    out[0] = -cf.force.x();
    out[1] = -cf.force.y();
    out[2] = -cf.force.z();
    ws.foundation_on_base[e] = nrm.z() < -0.5 ? 1 : 0;
  }
  for (int e = 0; e < ne; ++e) {
    const double* out = ws.foundation_force.data() + 3 * e;
    fs.grain_force += Vec3(out[0], out[1], out[2]);
    if (ws.foundation_on_base[e])
      fs.base_force += out[2];
    else
      fs.side_force += out[2];
  }
  if (inside) {
    s.warnings.inside_foundation += inside;
    if (s.warnings.inside_foundation_first < 0) s.warnings.inside_foundation_first = inside_first;
  }
  warn.count += wcount;
  if (wcount) warn.first = warn.first < 0 ? wfirst : std::min(warn.first, wfirst);
  warn.max_ratio = std::max(warn.max_ratio, wmax);
}

template <class Law>
void compute_forces_with(const Model& m, State& s, Workspace& ws, bool setup) {
  OverlapWarn warn;
  LawOptions opt = m.law;
  opt.shear_update = !setup;
  pair_forces<Law>(m, s, ws, opt, warn);
  gather(s, ws);
  wall_forces<Law>(m, s, opt, warn);
  foundation_forces<Law>(m, s, ws, opt, warn);
  Warnings& w = s.warnings;
  if (warn.count) {
    if (w.excess_overlap == 0) w.excess_overlap_first = warn.first;
    w.excess_overlap += warn.count;
  }
  w.max_overlap_ratio = std::max(w.max_overlap_ratio, warn.max_ratio);
}

}  // namespace

void compute_forces(const Model& m, State& s, Workspace& ws, bool setup) {
  switch (m.rolling) {
    case RollingModelKind::kNone:
      compute_forces_with<LiggghtsHertzMindlin>(m, s, ws, setup);
      break;
    case RollingModelKind::kCdt:
      compute_forces_with<LiggghtsHertzMindlinCdt>(m, s, ws, setup);
      break;
    case RollingModelKind::kEpsd2:
      compute_forces_with<HertzMindlinEpsd2>(m, s, ws, setup);
      break;
  }
}

}  // namespace demlab::dem
