// The force pass: stages 3-6 of step() in one parallel region (see step.hpp).
//
//   row i:       every listed pair (i, j > i), in two phases: a branch-free distance screen over the
//                listed pairs (screen_pairs, row_screen.hpp), then the law over the near ones. The
//                row's own sum (body forces, then its pairs in list order) is kept apart, the j-side
//                goes to the pair's column slot. The dry law without rolling or with CDT runs in SIMD
//                lanes filled across consecutive rows (pair_rows_lanes.cpp); the other laws row by
//                row (pair_row).
//   finish i:    its column (pairs (k < i, i) in ascending pair order), its walls (in wall order), its
//                foundation contact, and - in a step - its final half kick and the warning checks.
// Rows run first, then every particle is finished, both with the same static partition: each thread
// keeps to its own contiguous half of the arrays (a dynamic row schedule interleaved the threads over
// the whole column buffer and ran 20-25 % slower on two threads).
// Finishing each particle right after its own row (complete once rows 0..i are done, with a half
// list) was tried: with one thread it was no faster, and static row blocks balanced worse on two
// (9.5 vs 10.5 M particle-steps/s at 27,746 grains). The summation order of every particle's force is
// fixed by the lists alone, so the result is bitwise identical for any thread count. The foundation
// reaction is reduced afterwards in candidate order.
#include "core/forces.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include <omp.h>

#include "core/body_forces.hpp"
#include "core/contact/contact_law.hpp"
#include "core/fluid.hpp"
#include "core/grain_records.hpp"
#include "core/neighbor/neighbor.hpp"
#include "core/pair_rows_lanes.hpp"
#include "core/row_screen.hpp"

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

// The pass evaluates its pairs in SIMD lanes: the dry law without rolling or with CDT
// (pair_rows_lanes.hpp).
template <class Law, bool kFx>
inline constexpr bool kLanesLaw = !kFx && kHasLanes<Law>;

// Loop 1 body: the pairs of row i, screened by distance (screen_pairs), then the law on the near ones
// in list order. Open pairs add no force: their history is kept. LIGGGHTS 3.8.0 calls surfacesClose
// (which zeroes it) only within contactDistanceFactor (1) x (R_i + R_j), i.e. never for an open pair;
// the history is dropped at the next list build instead (build_lists; golden cases f and g).
template <class Law, bool kFx>
inline void pair_row(const Model& m, State& s, Workspace& ws, const LawOptions& opt, const ContactEffects& fxc, int i,
                     Tally& tally) {
  using L = PassLaw<Law, kFx>;
  const GrainPos* pos = ws.grains.pos.data();
  const GrainKin* kin = ws.grains.kin.data();
  const int* col = s.pairs.col.data();
  const int* cpos = ws.col_pos.data();
  double* shear = s.pairs.shear.data();
  double* roll = s.pairs.roll.empty() ? nullptr : s.pairs.roll.data();
  double* creep = s.pairs.creep.empty() ? nullptr : s.pairs.creep.data();
  const EffectsSpec& fx = m.effects;
  const double gap = kFx && fx.drag() ? fx.lubrication_max_gap : 0.0;

  const GrainPos pi = pos[i];
  const GrainKin& ki = kin[i];
  const V3 vi(ki.vx, ki.vy, ki.vz), wi(ki.wx, ki.wy, ki.wz);
  V3 fi, ti;
  body_forces<kFx>(m, s, i, fi, ti);
  int near[kScreenChunk];
  double near_r2[kScreenChunk];
  const int kend = s.pairs.row[i + 1];
  for (int k0 = s.pairs.row[i]; k0 < kend; k0 += kScreenChunk) {
    const int nn = screen_pairs<kFx>(pos, col, cpos, ws.col_touch.data(), pi, gap, k0,
                                     std::min(k0 + kScreenChunk, kend), near, near_r2);
    for (int q = 0; q < nn; ++q) {
      const int k = near[q];
      const int j = col[k];
      double* slot = ws.col_ft.data() + 6 * static_cast<std::size_t>(cpos[k]);
      const GrainPos& pj = pos[j];
      const GrainKin& kj = kin[j];
      const V3 d(pi.x - pj.x, pi.y - pj.y, pi.z - pj.z);
      const double r2 = near_r2[q];
      const double rs = pi.r + pj.r;
      const V3 vj(kj.vx, kj.vy, kj.vz);
      if constexpr (kFx) {
        if (r2 >= rs * rs) {  // open, in the lubrication range
          const double r = std::sqrt(r2);
          const V3 n(d.x / r, d.y / r, d.z / r);
          const V3 f = lubrication_force(fx, n, r - rs, (vi - vj).dot(n), effective_radius(pi.r, pj.r), ki.m, kj.m,
                                         m.dt);
          fi += f;
          put3(slot, 0, -f);
          put3(slot, 1, V3::Zero());
          continue;
        }
      }
      const double r = std::sqrt(r2);
      const PairGeometry geo = sphere_sphere_geometry(d, r, pi.r, pj.r, effective_radius(pi.r, pj.r),
                                                      effective_mass(ki.m, kj.m), vi, vj, wi, V3(kj.wx, kj.wy, kj.wz));
      if (tally.overlap_over(geo.delta, std::min(pi.r, pj.r), m.overlap_warn_fraction))
        tally.overlap_count(std::min(s.id[i], s.id[j]));
      ContactHistory h{shear + 3 * k, roll ? roll + 3 * k : nullptr};
      const PairParams& pp = m.materials.pair(ki.material, kj.material);
      ContactForce cf;
      if constexpr (kFx) {
        h.creep = creep ? creep + k : nullptr;
        ContactEffects e = fxc;
        e.cohesion_area = SjkrCohesion::pair_area(r, pi.r, pj.r);
        cf = L::evaluate(pp, geo, h, m.dt, opt, e);
      } else {
        cf = L::evaluate(pp, geo, h, m.dt, opt);
      }
      fi += cf.force;
      ti += cf.torque_i;
      put3(slot, 0, -cf.force);
      put3(slot, 1, cf.torque_j);
    }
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

// What the final half kick and its checks read of the model, taken once per pass (the box test is not
// recomputed for every particle).
struct KickConstants {
  double half_dt;       // dt / 2 [s]
  bool check_box;       // the box has a volume
  double lo[3], hi[3];  // its corners [m]
};

KickConstants kick_constants(const Model& m) {
  KickConstants k;
  k.half_dt = 0.5 * m.dt;
  k.check_box = (m.box_hi - m.box_lo).minCoeff() > 0.0;
  for (int c = 0; c < 3; ++c) {
    k.lo[c] = m.box_lo[c];
    k.hi[c] = m.box_hi[c];
  }
  return k;
}

// Loop 2 body: finish particle i. kKick: also the final half kick and the state checks of a step.
// Inlined into the loop: a call per particle passes eight arguments.
template <class Law, bool kKick, bool kFx>
[[gnu::always_inline]] inline void finish_particle(const Model& m, State& s, Workspace& ws, const LawOptions& opt, const ContactEffects& fxc,
                            const KickConstants& kc, int i, Tally& tally) {
  using L = PassLaw<Law, kFx>;
  constexpr bool roll_hist = L::RollingModel::kHasHistory;
  V3 f = col3(s.force.data(), i);
  V3 t = col3(s.torque.data(), i);
  // column: pairs (k, i) with k < i, in ascending pair order. The touching slots are picked first
  // without a branch (as the row's screen), then summed: 60 % of the slots are open, in no pattern.
  const int cend = ws.col_row[i + 1];
  for (int c0 = ws.col_row[i]; c0 < cend; c0 += kScreenChunk) {
    const int c1 = std::min(c0 + kScreenChunk, cend);
    int on[kScreenChunk];
    int non = 0;
    for (int c = c0; c < c1; ++c) {
      on[non] = c;
      non += ws.col_touch[c];
    }
    for (int q = 0; q < non; ++q) {
      const double* slot = ws.col_ft.data() + 6 * static_cast<std::size_t>(on[q]);
      f += col3(slot, 0);
      t += col3(slot, 1);
    }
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
    const double a = kc.half_dt * s.inv_mass[i], b = kc.half_dt * s.inv_inertia[i];
    double* v = s.v.data() + 3 * i;
    double* w = s.omega.data() + 3 * i;
    const double* x = s.x.data() + 3 * i;
    bool finite = true, out = false;
    for (int c = 0; c < 3; ++c) {
      v[c] += a * f[c];
      w[c] += b * t[c];
      // bitwise & and |: the checks pass for almost every grain, so no branch is needed to skip them
      finite = finite & std::isfinite(x[c]) & std::isfinite(v[c]);
      out = out | (kc.check_box & ((x[c] < kc.lo[c]) | (x[c] > kc.hi[c])));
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
  const KickConstants kc = kick_constants(m);
  const int n = s.n;
  const bool par = n > kParallelMin;
  const int nt = par ? omp_get_max_threads() : 1;
  ws.tallies.assign(nt, WarningTally{});
#pragma omp parallel if (par)
  {
    WarningTally& tl = ws.tallies[omp_get_thread_num()];
    if constexpr (kLanesLaw<Law, kFx>) {
      const int blocks = (n + kRowBlock - 1) / kRowBlock;
#pragma omp for schedule(static)
      for (int b = 0; b < blocks; ++b)
        pair_rows_lanes<Law>(m, s, ws, opt, b * kRowBlock, std::min(n, (b + 1) * kRowBlock), tl);
    } else {
#pragma omp for schedule(static)
      for (int i = 0; i < n; ++i) pair_row<Law, kFx>(m, s, ws, opt, fxc, i, tl);
    }
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) finish_particle<Law, kKick, kFx>(m, s, ws, opt, fxc, kc, i, tl);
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

void compute_forces(const Model& m, State& s, Workspace& ws, bool setup) {
  pack_grains(s, ws.grains);
  force_pass<false>(m, s, ws, setup);
}

void compute_forces_and_kick(const Model& m, State& s, Workspace& ws) { force_pass<true>(m, s, ws, false); }

}  // namespace demlab::dem
