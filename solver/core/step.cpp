#include "core/step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <omp.h>

#include "core/forces.hpp"
#include "core/neighbor/neighbor.hpp"

namespace demlab::dem {

namespace {

// Foundation: first half of its update (before the force evaluation).
void foundation_initial(const Model& m, State& s) {
  if (!m.foundation.enabled) return;
  const FoundationSpec& f = m.foundation;
  FoundationState& fs = s.foundation;
  const double dt = m.dt;
  const double down = fs.target_force - f.mass * m.gravity.z();  // load + own weight, downward [N]
  if (f.control == FoundationControl::kFixed) {
    fs.vz = 0.0;
    return;
  }
  if (f.control == FoundationControl::kServo) {
    // LIGGGHTS mesh/surface/stress/servo with constant absolute gain: v = G (F_target - F_grains)
    const double err = down - fs.grain_force.z();
    fs.vz = -std::clamp(f.servo_gain * err, -f.servo_vmax, f.servo_vmax);
  } else {
    const double fz = fs.grain_force.z() - down;
    fs.vz += 0.5 * dt * fz / f.mass;
  }
  fs.z += dt * fs.vz;
}

void foundation_final(const Model& m, State& s) {
  if (!m.foundation.enabled || m.foundation.control != FoundationControl::kDeadLoad) return;
  const FoundationSpec& f = m.foundation;
  FoundationState& fs = s.foundation;
  const double down = fs.target_force - f.mass * m.gravity.z();
  fs.vz += 0.5 * m.dt * (fs.grain_force.z() - down) / f.mass;
}

// First half kick and drift (LIGGGHTS nve/sphere initial_integrate), and the grains' packed records
// for the force pass; returns the largest squared displacement since the last list build, so the
// rebuild check needs no second pass over x.
double initial_integrate(const Model& m, State& s, GrainRecords& g) {
  g.resize(s.n);
  const int n = s.n;
  const double dt = m.dt, dtf = 0.5 * m.dt;
  double* x = s.x.data();
  double* v = s.v.data();
  double* w = s.omega.data();
  const double* x0 = s.x_at_build.data();
  const double* f = s.force.data();
  const double* t = s.torque.data();
  const double* im = s.inv_mass.data();
  const double* ii = s.inv_inertia.data();
  double maxd2 = 0.0;
#pragma omp parallel for schedule(static) if (s.n > kParallelMin) reduction(max : maxd2)
  for (int i = 0; i < n; ++i) {
    const double a = dtf * im[i], b = dtf * ii[i];
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      v[3 * i + c] += a * f[3 * i + c];
      x[3 * i + c] += dt * v[3 * i + c];
      w[3 * i + c] += b * t[3 * i + c];
      const double d = x[3 * i + c] - x0[3 * i + c];
      d2 += d * d;
    }
    pack_pos(s, g, i);
    pack_kin(s, g, i);
    maxd2 = std::max(maxd2, d2);
  }
  foundation_initial(m, s);
  return maxd2;
}

}  // namespace

void set_threads(Workspace& ws, int threads) {
  ws.threads = threads;
  if (threads > 0) omp_set_num_threads(threads);
}

void invalidate_lists(State& s) { s.lists_valid = false; }

void prepare(const Model& m, State& s, Workspace& ws) {
  build_lists(m, s, ws);
  compute_forces(m, s, ws, /*setup=*/true);
}

void resume(const Model& m, State& s, Workspace& ws) {
  (void)m;
  sync_workspace(s, ws);
}

void step(const Model& m, State& s, Workspace& ws) {
  const double maxd2 = initial_integrate(m, s, ws.grains);
  if (lists_need_rebuild(m, s, maxd2)) build_lists(m, s, ws);
  compute_forces_and_kick(m, s, ws);
  foundation_final(m, s);
  s.time += m.dt;
  ++s.step;
  if (ws.hook_interval > 0 && s.step % ws.hook_interval == 0 && ws.step_hook) ws.step_hook(static_cast<long>(s.step));
}

void run(const Model& m, State& s, Workspace& ws, long n) {
  for (long k = 0; k < n; ++k) step(m, s, ws);
}

}  // namespace demlab::dem
