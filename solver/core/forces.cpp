// The force pass: stages 3-6 of step() in one parallel region (see step.hpp).
//
//   row i:       every listed pair (i, j > i); the row's own sum (body forces, then its pairs in list
//                order) stays in registers, the j-side goes to the pair's column slot.
//   finish i:    its column (pairs (k < i, i) in ascending pair order), its walls (in wall order), its
//                foundation contact, and - in a step - its final half kick and the warning checks.
// Rows run first, then every particle is finished, both with the same static partition: each thread
// keeps to its own contiguous half of the arrays (a dynamic row schedule interleaved the threads over
// the whole column buffer and ran 20-25 % slower on two threads).
// Finishing each particle right after its own row (complete once rows 0..i are done, with a half
// list) was tried: with one thread it was no faster, and static row blocks balanced worse on two
// (9.5 vs 10.5 M particle-steps/s at 27,746 grains). The summation order of every particle's force is fixed by the lists alone, so the result is
// bitwise identical for any thread count. The foundation reaction is reduced afterwards in candidate order.
#include "core/forces.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include <omp.h>

#include "core/contact/contact_law.hpp"
#include "core/fluid.hpp"
#include "core/neighbor/neighbor.hpp"

namespace demlab::dem {

namespace {

inline V3 col3(const double* p, int i) { return V3(p[3 * i], p[3 * i + 1], p[3 * i + 2]); }
inline void put3(double* p, std::size_t k, const V3& v) {
  p[3 * k] = v.x;
  p[3 * k + 1] = v.y;
  p[3 * k + 2] = v.z;
}

using Tally = WarningTally;

void merge_tallies(const std::vector<Tally>& t, Warnings& w) {
  Tally sum;
  for (const Tally& x : t) {
    sum.overlap += x.overlap;
    sum.overlap_first = std::min(sum.overlap_first, x.overlap_first);
    sum.max_ratio = std::max(sum.max_ratio, x.max_ratio);
    sum.inside += x.inside;
    sum.inside_first = std::min(sum.inside_first, x.inside_first);
    sum.nonfinite += x.nonfinite;
    sum.nonfinite_first = std::min(sum.nonfinite_first, x.nonfinite_first);
    sum.outside += x.outside;
    sum.outside_first = std::min(sum.outside_first, x.outside_first);
  }
  if (sum.overlap) {
    if (!w.excess_overlap) w.excess_overlap_first = sum.overlap_first;
    w.excess_overlap += sum.overlap;
  }
  w.max_overlap_ratio = std::max(w.max_overlap_ratio, sum.max_ratio);
  if (sum.inside) {
    if (!w.inside_foundation) w.inside_foundation_first = sum.inside_first;
    w.inside_foundation += sum.inside;
  }
  if (sum.nonfinite) {
    if (!w.non_finite) w.non_finite_first = sum.nonfinite_first;
    w.non_finite += sum.nonfinite;
  }
  if (sum.outside) {
    if (!w.left_box) w.left_box_first = sum.outside_first;
    w.left_box += sum.outside;
  }
}

// --- Model::effects: the law's cohesion and creep slots (WithEffects) and the liquid's forces
// (core/fluid.hpp); compiled out of the dry fast path (kFx = false) ---

// The contact law of the pass: the dry law, or the same law with the effect slots in place.
template <class Law, bool kFx>
using PassLaw = std::conditional_t<kFx, WithEffects<Law>, Law>;

// Body forces of grain i: weight (less buoyancy), the applied load, and Stokes drag.
template <bool kFx>
inline void body_forces(const Model& m, const State& s, int i, V3& f, V3& t) {
  const double* ext = s.external_force.data() + 3 * i;
  if constexpr (kFx) {
    fluid_body_forces(m.effects, m.gravity, s.mass[i], s.radius[i], ext, col3(s.v.data(), i), col3(s.omega.data(), i),
                      f, t);
    return;
  }
  const Vec3& g = m.gravity;
  const double w = s.mass[i];
  f = V3(ext[0] + w * g.x(), ext[1] + w * g.y(), ext[2] + w * g.z());
  t = V3::Zero();
}

// Loop 1 body: the pairs of row i.
template <class Law, bool kFx>
inline void pair_row(const Model& m, State& s, Workspace& ws, const LawOptions& opt, const ContactEffects& fxc, int i,
                     Tally& tally) {
  using L = PassLaw<Law, kFx>;
  const double* x = s.x.data();
  const double* v = s.v.data();
  const double* w = s.omega.data();
  const double* rad = s.radius.data();
  const double* mass = s.mass.data();
  const int* mat = s.material.data();
  const int* col = s.pairs.col.data();
  const int* cpos = ws.col_pos.data();
  double* shear = s.pairs.shear.data();
  double* roll = s.pairs.roll.empty() ? nullptr : s.pairs.roll.data();
  double* creep = s.pairs.creep.empty() ? nullptr : s.pairs.creep.data();
  const EffectsSpec& fx = m.effects;

  const double xi0 = x[3 * i], xi1 = x[3 * i + 1], xi2 = x[3 * i + 2];
  const double ri = rad[i];
  V3 fi, ti;
  body_forces<kFx>(m, s, i, fi, ti);
  for (int k = s.pairs.row[i]; k < s.pairs.row[i + 1]; ++k) {
    const int j = col[k];
    const int c = cpos[k];
    const double d0 = xi0 - x[3 * j], d1 = xi1 - x[3 * j + 1], d2 = xi2 - x[3 * j + 2];
    const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
    const double rs = ri + rad[j];
    if (r2 >= rs * rs) {
      // not touching: no contact force, history kept. LIGGGHTS 3.8.0 calls surfacesClose (which zeroes it)
      // only within contactDistanceFactor (1) x (R_i + R_j), i.e. never for an open pair; the history is
      // dropped at the next list build instead (build_lists; golden cases f and g).
      if constexpr (kFx) {
        const double reach = rs + fx.lubrication_max_gap;
        if (fx.drag() && r2 < reach * reach) {
          const double r = std::sqrt(r2);
          const V3 n(d0 / r, d1 / r, d2 / r);
          const V3 f = lubrication_force(fx, n, r - rs, (col3(v, i) - col3(v, j)).dot(n), effective_radius(ri, rad[j]),
                                         mass[i], mass[j], m.dt);
          fi += f;
          double* slot = ws.col_ft.data() + 6 * static_cast<std::size_t>(c);
          put3(slot, 0, -f);
          put3(slot, 1, V3::Zero());
          ws.col_touch[c] = 1;
          continue;
        }
      }
      if (ws.col_touch[c]) ws.col_touch[c] = 0;  // most open pairs stay open: read, don't dirty the line
      continue;
    }
    const double r = std::sqrt(r2);
    const PairGeometry geo = sphere_sphere_geometry(V3(d0, d1, d2), r, ri, rad[j], effective_radius(ri, rad[j]),
                                                    effective_mass(mass[i], mass[j]),
                                                    col3(v, i), col3(v, j), col3(w, i), col3(w, j));
    tally.overlap_seen(geo.delta, std::min(ri, rad[j]), m.overlap_warn_fraction, std::min(s.id[i], s.id[j]));
    ContactHistory h{shear + 3 * k, roll ? roll + 3 * k : nullptr};
    const PairParams& pp = m.materials.pair(mat[i], mat[j]);
    ContactForce cf;
    if constexpr (kFx) {
      h.creep = creep ? creep + k : nullptr;
      ContactEffects e = fxc;
      e.cohesion_area = SjkrCohesion::pair_area(r, ri, rad[j]);
      cf = L::evaluate(pp, geo, h, m.dt, opt, e);
    } else {
      cf = L::evaluate(pp, geo, h, m.dt, opt);
    }
    fi += cf.force;
    ti += cf.torque_i;
    double* slot = ws.col_ft.data() + 6 * static_cast<std::size_t>(c);
    put3(slot, 0, -cf.force);
    put3(slot, 1, cf.torque_j);
    ws.col_touch[c] = 1;
  }
  put3(s.force.data(), i, fi);
  put3(s.torque.data(), i, ti);
}

// Grain i against a rigid surface (a wall or the foundation), taken as a sphere of infinite radius and
// mass (contact-model.md 4): n from the surface towards the centre, dist the centre's distance from the
// surface (< R_i), v_surf the surface's velocity, entry e of the surface's list holding the history.
template <class L, bool kFx>
inline ContactForce surface_contact(const Model& m, const State& s, const LawOptions& opt, const ContactEffects& fxc,
                                    int i, int surface_material, const V3& n, double dist, const V3& v_surf,
                                    SurfaceList& list, int e, Tally& tally) {
  const double ri = s.radius[i];
  const PairGeometry geo =
      sphere_wall_geometry(n, dist, ri, s.mass[i], col3(s.v.data(), i), col3(s.omega.data(), i), v_surf);
  tally.overlap_seen(geo.delta, ri, m.overlap_warn_fraction, s.id[i]);
  const PairParams& pp = m.materials.pair(s.material[i], surface_material);
  ContactHistory h{list.shear.data() + 3 * e, L::RollingModel::kHasHistory ? list.roll.data() + 3 * e : nullptr};
  if constexpr (kFx) {
    h.creep = list.creep.empty() ? nullptr : list.creep.data() + e;
    ContactEffects x = fxc;
    x.cohesion_area = SjkrCohesion::plane_area(dist, ri);
    return L::evaluate(pp, geo, h, m.dt, opt, x);
  }
  return L::evaluate(pp, geo, h, m.dt, opt);
}

// A surface contact that is open: LIGGGHTS fix wall/gran zeroes its history at once, whether or not the
// lists are rebuilt before it closes again (golden case l_wall_recontact).
inline void open_surface_contact(SurfaceList& list, int e, bool roll_history) {
  double* sh = list.shear.data() + 3 * e;
  sh[0] = sh[1] = sh[2] = 0.0;
  if (roll_history) {
    double* rh = list.roll.data() + 3 * e;
    rh[0] = rh[1] = rh[2] = 0.0;
  }
  if (!list.creep.empty()) list.creep[e] = 0.0;
}

// Loop 2 body: finish particle i. kKick: also the final half kick and the state checks of a step.
template <class Law, bool kKick, bool kFx>
inline void finish_particle(const Model& m, State& s, Workspace& ws, const LawOptions& opt, const ContactEffects& fxc,
                            int i, Tally& tally) {
  using L = PassLaw<Law, kFx>;
  constexpr bool roll_hist = L::RollingModel::kHasHistory;
  V3 f = col3(s.force.data(), i);
  V3 t = col3(s.torque.data(), i);
  // column: pairs (k, i) with k < i
  for (int c = ws.col_row[i]; c < ws.col_row[i + 1]; ++c) {
    if (!ws.col_touch[c]) continue;
    const double* slot = ws.col_ft.data() + 6 * static_cast<std::size_t>(c);
    f += col3(slot, 0);
    t += col3(slot, 1);
  }
  const double ri = s.radius[i];
  const V3 xi = col3(s.x.data(), i);
  // walls, in wall order
  for (int q = ws.wall_row[i]; q < ws.wall_row[i + 1]; ++q) {
    const int wi = ws.wall_entry[2 * q], e = ws.wall_entry[2 * q + 1];
    const PlaneWall& pw = m.walls[wi];
    const double dist = V3(pw.normal).dot(xi) - pw.offset;
    if (!(dist < ri)) {
      open_surface_contact(s.walls[wi], e, roll_hist);
      continue;
    }
    const ContactForce cf =
        surface_contact<L, kFx>(m, s, opt, fxc, i, pw.material, pw.normal, dist, V3::Zero(), s.walls[wi], e, tally);
    f += cf.force;
    t += cf.torque_i;
  }
  // foundation
  const int e = ws.foundation_entry.empty() ? -1 : ws.foundation_entry[i];
  if (e >= 0) {
    double* out = ws.foundation_force.data() + 3 * e;
    Vec3 nrm;
    const double dist = foundation_distance(m.foundation, s.foundation.z, Vec3(xi), nrm);
    if (!(dist < ri)) {
      open_surface_contact(s.foundation_contacts, e, roll_hist);
      out[0] = out[1] = out[2] = 0.0;
      ws.foundation_on_base[e] = 0;
    } else {
      if (dist <= 0.0) {
        ++tally.inside;
        tally.inside_first = std::min(tally.inside_first, s.id[i]);
      }
      const double d = std::max(dist, 1e-3 * ri);  // keep the lever-arm ratio finite when inside
      const ContactForce cf = surface_contact<L, kFx>(m, s, opt, fxc, i, m.foundation.material, nrm, d,
                                                      V3(0.0, 0.0, s.foundation.vz), s.foundation_contacts, e, tally);
      f += cf.force;
      t += cf.torque_i;
      put3(out, 0, -cf.force);
      ws.foundation_on_base[e] = nrm.z() < -0.5 ? 1 : 0;
    }
  }
  put3(s.force.data(), i, f);
  put3(s.torque.data(), i, t);
  if constexpr (kKick) {
    // second half kick of velocity Verlet (LIGGGHTS nve/sphere final_integrate)
    const double a = 0.5 * m.dt * s.inv_mass[i], b = 0.5 * m.dt * s.inv_inertia[i];
    double* v = s.v.data() + 3 * i;
    double* w = s.omega.data() + 3 * i;
    const double* x = s.x.data() + 3 * i;
    bool finite = true, out = false;
    const bool check_box = (m.box_hi - m.box_lo).minCoeff() > 0.0;
    for (int c = 0; c < 3; ++c) {
      v[c] += a * f[c];
      w[c] += b * t[c];
      finite = finite && std::isfinite(x[c]) && std::isfinite(v[c]);
      if (check_box) out = out || x[c] < m.box_lo[c] || x[c] > m.box_hi[c];
    }
    if (!finite) {
      ++tally.nonfinite;
      tally.nonfinite_first = std::min(tally.nonfinite_first, s.id[i]);
    } else if (out) {
      ++tally.outside;
      tally.outside_first = std::min(tally.outside_first, s.id[i]);
    }
  }
}

void reduce_foundation(const Model& m, State& s, const Workspace& ws) {
  FoundationState& fs = s.foundation;
  fs.grain_force.setZero();
  fs.base_force = fs.side_force = 0.0;
  if (!m.foundation.enabled) return;
  for (int e = 0; e < s.foundation_contacts.size(); ++e) {
    const V3 out = col3(ws.foundation_force.data(), e);
    fs.grain_force += Vec3(out);
    if (ws.foundation_on_base[e])
      fs.base_force += out.z;
    else
      fs.side_force += out.z;
  }
}

template <class Law, bool kKick, bool kFx>
void force_pass_with(const Model& m, State& s, Workspace& ws, bool setup) {
  LawOptions opt = m.law;
  opt.shear_update = !setup;
  ContactEffects fxc;
  if constexpr (kFx) {
    fxc.creep.fraction = m.effects.creep_fraction;
    fxc.creep.keep = m.effects.creep() ? std::exp(-m.dt / m.effects.creep_time) : 1.0;
    fxc.cohesion_energy_density = m.effects.cohesion_energy_density;
  }
  const int n = s.n;
  const bool par = n > kParallelMin;
  const int nt = par ? omp_get_max_threads() : 1;
  ws.tallies.assign(nt, WarningTally{});
#pragma omp parallel if (par)
  {
    WarningTally& tl = ws.tallies[omp_get_thread_num()];
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) pair_row<Law, kFx>(m, s, ws, opt, fxc, i, tl);
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) finish_particle<Law, kKick, kFx>(m, s, ws, opt, fxc, i, tl);
  }
  merge_tallies(ws.tallies, s.warnings);
  reduce_foundation(m, s, ws);
}

template <class Law, bool kKick>
void force_pass_law(const Model& m, State& s, Workspace& ws, bool setup) {
  if (m.effects.any())
    force_pass_with<Law, kKick, true>(m, s, ws, setup);
  else
    force_pass_with<Law, kKick, false>(m, s, ws, setup);
}

template <bool kKick>
void force_pass(const Model& m, State& s, Workspace& ws, bool setup) {
  switch (m.rolling) {
    case RollingModelKind::kNone:
      force_pass_law<LiggghtsHertzMindlin, kKick>(m, s, ws, setup);
      break;
    case RollingModelKind::kCdt:
      force_pass_law<LiggghtsHertzMindlinCdt, kKick>(m, s, ws, setup);
      break;
    case RollingModelKind::kEpsd2:
      force_pass_law<HertzMindlinEpsd2, kKick>(m, s, ws, setup);
      break;
  }
}

}  // namespace

void compute_forces(const Model& m, State& s, Workspace& ws, bool setup) { force_pass<false>(m, s, ws, setup); }

void compute_forces_and_kick(const Model& m, State& s, Workspace& ws) { force_pass<true>(m, s, ws, false); }

}  // namespace demlab::dem
