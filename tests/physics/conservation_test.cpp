// Conservation laws of the whole pipeline (contact law + neighbour lists + velocity Verlet):
//  (a) energy with damping and friction off, (b) linear and angular momentum with everything on,
//  (c) Newton's third law per contact.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "support/physics_cases.hpp"

namespace demlab::test::phys {
namespace {

// One thread for (a) and (b): the results are thread-count independent (determinism_test.cpp checks
// that bitwise), and a step has ~12 OpenMP regions (one per wall), so with 1,000 grains the
// fork/join cost dominates: measured 7.5 s at 1 thread vs 68 s at 2 threads on a loaded 2-core box.
constexpr int kThreads = 1;

// ------------------------------------------------------------------------------------------------
// (a) Energy: a dense elastic gas, 1000 grains, e = 1, mu = 0, no gravity, closed box of 6 planes
// (same material and coefficients). The conserved quantity is the total mechanical energy
//   E = sum 1/2 m v^2 + 1/2 I w^2 + sum_contacts 8/15 Y* sqrt(R*) delta^{5/2},
// not the kinetic energy alone: at any instant a few % of the grains are in a collision holding part
// of their energy elastically, so KE alone dips by up to 4e-2 (measured, printed) although nothing is lost.
//
// Grains: R = 0.8-1.2 mm, rho = 2500, E = 1e9 Pa, nu = 0.3 (T_R = 6.9e-6 s for the smallest);
// box 25 mm, solid fraction 0.28; Gaussian velocities, 1 m/s per component (max |v_rel| ~ 8 m/s,
// delta_max/R < 6 %).
// dt = 0.1 T_R(R_min): the Hertz time at the typical impact speed (2 m/s) is ~3e-5 s, so a typical
// contact takes ~40 steps and the fastest (8 m/s) ~ 25. Energy error of velocity Verlet is then set
// by the contact onsets (F ~ delta^{3/2} is not smooth at delta = 0) and random-walks over the
// ~1e5 collisions of the run; at 0.1 T_R the measured max drift is 4.8e-5 (0.2 T_R would give ~4x).
constexpr int kGasN = 1000;
constexpr long kGasSteps = 100000;
constexpr double kGasDtFractionOfRayleigh = 0.1;
constexpr double kEnergyDrift = 1e-4;  // brief: relative drift over 1e5 steps

double potential_energy(const dem::Model& m, const dem::State& s) {
  double e = 0.0;
  for (int i = 0; i < s.n; ++i) {
    // independent of the solver's neighbour list: all pairs
    for (int j = i + 1; j < s.n; ++j) {
      const double d = s.radius[i] + s.radius[j] - (s.x.col(i) - s.x.col(j)).norm();
      if (d <= 0.0) continue;
      const auto& a = m.materials.material(s.material[i]);
      const auto& b = m.materials.material(s.material[j]);
      e += hertz_energy(y_star(a, b), s.radius[i] * s.radius[j] / (s.radius[i] + s.radius[j]), d);
    }
    for (const auto& w : m.walls) {
      const double d = s.radius[i] - (w.normal.dot(s.x.col(i)) - w.offset);
      if (d > 0.0)
        e += hertz_energy(y_star(m.materials.material(s.material[i]), m.materials.material(w.material)),
                          s.radius[i], d);
    }
  }
  return e;
}

TEST(Conservation, ElasticGasInClosedBoxConservesEnergy) {
  const dem::Material grain{"grain", 1e9, 0.3, 2500};
  const double r_min = 0.8e-3, r_max = 1.2e-3, spacing = 2.5e-3;
  const int side = 10;
  const double box = side * spacing;
  const double dt = kGasDtFractionOfRayleigh * dem::rayleigh_time(r_min, grain);
  dem::Model m = make_model({grain}, {0.0, 1.0, 0.0}, dt, 0.5e-3);
  const Vec3 ex(1, 0, 0), ey(0, 1, 0), ez(0, 0, 1);
  m.walls = {{"x-", ex, 0.0, 0}, {"x+", -ex, -box, 0}, {"y-", ey, 0.0, 0},
             {"y+", -ey, -box, 0}, {"z-", ez, 0.0, 0}, {"z+", -ez, -box, 0}};
  m.box_lo = Vec3::Constant(-0.1 * box);
  m.box_hi = Vec3::Constant(1.1 * box);
  m.validate();

  dem::State s;
  dem::resize_state(s, kGasN);
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> ur(r_min, r_max), uj(-0.04e-3, 0.04e-3);
  std::normal_distribution<double> nv(0.0, 1.0);
  int i = 0;
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b)
      for (int c = 0; c < side; ++c, ++i) {
        const Vec3 x = spacing * Vec3(a + 0.5, b + 0.5, c + 0.5) + Vec3{uj(rng), uj(rng), uj(rng)};
        dem::set_particle(m, s, i, i, 0, ur(rng), x);
      }
  dem::update_derived(s);
  for (int k = 0; k < kGasN; ++k) s.v.col(k) = Vec3{nv(rng), nv(rng), nv(rng)};

  dem::Workspace ws;
  dem::set_threads(ws, kThreads);
  dem::prepare(m, s, ws);
  const double e0 = kinetic_energy(s) + potential_energy(m, s);
  const double ke0 = kinetic_energy(s);
  double max_drift = 0.0, ke_min = ke0, ke_max = ke0, pe_max = 0.0;
  for (long k = 1; k <= kGasSteps; ++k) {
    dem::step(m, s, ws);
    if (k % 1000 == 0) {
      const double ke = kinetic_energy(s), pe = potential_energy(m, s);
      ke_min = std::min(ke_min, ke);
      ke_max = std::max(ke_max, ke);
      pe_max = std::max(pe_max, pe);
      max_drift = std::max(max_drift, std::fabs((ke + pe) / e0 - 1.0));
    }
  }
  const double final_drift = (kinetic_energy(s) + potential_energy(m, s)) / e0 - 1.0;
  std::printf("[Energy] dt = %.3e s (%.2f T_R), %ld steps (%.4f s), %ld list builds, max overlap/R %.3f\n", dt,
              kGasDtFractionOfRayleigh, kGasSteps, s.time, static_cast<long>(s.neighbor_builds),
              s.warnings.max_overlap_ratio);
  std::printf("[Energy] total energy: max |drift| %.3e, final %+.3e; kinetic alone ranged %.3e .. %+.3e\n",
              max_drift, final_drift, ke_min / e0 - 1.0, ke_max / e0 - 1.0);
  record("max_energy_drift", max_drift);
  // a gas that never collided would conserve its energy trivially: the samples must catch contacts
  // holding a share of the energy (Hertz springs) and the kinetic energy moving with them
  EXPECT_GT(pe_max, 1e-6 * e0) << "no contact was loaded at any sample";
  EXPECT_LT(ke_min, ke0 * (1.0 - 1e-6));
  EXPECT_LT(max_drift, kEnergyDrift);
  expect_no_warnings(s);
}

// ------------------------------------------------------------------------------------------------
// (b) Momentum: a collapsing cluster with friction, damping and rolling resistance, no walls, no
// gravity. Every pair force enters i and j with opposite signs, and the pair torques satisfy
// T_i + T_j + (x_i - x_j) x F = 0 because the lever arms add up to the centre distance
// (c_i + c_j = R_i + R_j - delta = r) and the rolling torque enters as -T_r/+T_r. Velocity Verlet
// preserves both invariants exactly in exact arithmetic (kicks use forces at one configuration; the
// drift adds dt v x v = 0), so only round-off remains.
// Tolerances, relative to the momentum scales sum m|v| and sum (m |x||v| + I|w|) at t = 0:
constexpr double kLinearMomentumRel = 1e-12;
constexpr double kAngularMomentumRel = 1e-10;

struct Momenta {
  Vec3 p, l;
  double p_scale, l_scale;
};
Momenta momenta(const dem::State& s) {
  Momenta r{Vec3::Zero(), Vec3::Zero(), 0.0, 0.0};
  for (int i = 0; i < s.n; ++i) {
    const double inertia = 0.4 * s.mass[i] * s.radius[i] * s.radius[i];
    r.p += s.mass[i] * s.v.col(i);
    r.l += s.mass[i] * s.x.col(i).cross(s.v.col(i)) + inertia * s.omega.col(i);
    r.p_scale += s.mass[i] * s.v.col(i).norm();
    r.l_scale += s.mass[i] * s.x.col(i).norm() * s.v.col(i).norm() + inertia * s.omega.col(i).norm();
  }
  return r;
}

class MomentumConservation : public ::testing::TestWithParam<dem::RollingModelKind> {};

TEST_P(MomentumConservation, CollidingClusterConservesLinearAndAngularMomentum) {
  const dem::Material grain{"grain", 5e7, 0.3, 2500};
  const double r_mean = 1e-3;
  const double dt = 0.2 * dem::rayleigh_time(0.8 * r_mean, grain);
  dem::Model m = make_model({grain}, {0.5, 0.5, 0.1}, dt, 0.2 * r_mean);
  m.rolling = GetParam();
  m.validate();

  // 179 grains (a jittered lattice inside a ball of radius 8 R) around an off-origin centre (so that
  // the x x F terms are large), converging velocities plus noise, random spins: after ~2000 steps the
  // cluster is a dense, rotating, frictional clump with many sliding and rolling contacts.
  const Vec3 centre(0.05, -0.03, 0.02);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> pos;
  const double a = 2.3 * r_mean;
  for (int ix = -5; ix <= 5; ++ix)
    for (int iy = -5; iy <= 5; ++iy)
      for (int iz = -5; iz <= 5; ++iz) {
        const Vec3 p = a * Vec3(ix, iy, iz);
        if (p.norm() < 8.0 * r_mean) pos.push_back(centre + p);
      }
  dem::State s;
  dem::resize_state(s, static_cast<int>(pos.size()));
  for (int i = 0; i < s.n; ++i) {
    const double radius = r_mean * (1.0 + 0.1 * u(rng));
    dem::set_particle(m, s, i, i, 0, radius, pos[i] + 0.05 * r_mean * Vec3{u(rng), u(rng), u(rng)});
  }
  dem::update_derived(s);
  for (int i = 0; i < s.n; ++i) {
    s.v.col(i) = -40.0 * (s.x.col(i) - centre) + 0.2 * Vec3{u(rng), u(rng), u(rng)};
    s.omega.col(i) = 200.0 * Vec3{u(rng), u(rng), u(rng)};
  }
  dem::Workspace ws;
  dem::set_threads(ws, kThreads);
  dem::prepare(m, s, ws);
  const Momenta m0 = momenta(s);
  const double ke0 = kinetic_energy(s);
  double dp = 0.0, dl = 0.0;
  for (long k = 1; k <= 20000; ++k) {
    dem::step(m, s, ws);
    if (k % 100 == 0) {
      const Momenta mk = momenta(s);
      dp = std::max(dp, (mk.p - m0.p).norm() / m0.p_scale);
      dl = std::max(dl, (mk.l - m0.l).norm() / m0.l_scale);
    }
  }
  const double ke_ratio = kinetic_energy(s);
  std::printf("[Momentum %s] n = %d, %ld steps, %ld list builds; max |dP|/P_scale %.2e, max |dL|/L_scale %.2e; "
              "KE now %.3e J\n",
              dem::rolling_model_name(GetParam()), s.n, static_cast<long>(s.step), static_cast<long>(s.neighbor_builds),
              dp, dl, ke_ratio);
  record("linear_momentum_rel", dp);
  record("angular_momentum_rel", dl);
  // without contacts momentum is conserved trivially: the clump must have formed, dissipating through
  // damping (e = 0.5), friction and rolling resistance most of its kinetic energy
  EXPECT_LT(ke_ratio, 0.5 * ke0) << "the cluster did not collide";
  EXPECT_LT(dp, kLinearMomentumRel);
  EXPECT_LT(dl, kAngularMomentumRel);
  expect_no_warnings(s);
}

INSTANTIATE_TEST_SUITE_P(AllRollingModels, MomentumConservation,
                         ::testing::Values(dem::RollingModelKind::kNone, dem::RollingModelKind::kCdt,
                                           dem::RollingModelKind::kEpsd2),
                         [](const auto& info) { return std::string(dem::rolling_model_name(info.param)); });

// ------------------------------------------------------------------------------------------------
// (c) Newton's third law per contact: two grains of different size and material, oblique approach
// with spins, friction, damping and rolling resistance. At every step of the contact the force on j
// is exactly (bitwise) minus the force on i, and the torques balance the moment of the pair force
// to round-off.
constexpr double kTorqueBalanceRel = 1e-12;  // relative to r |F|

class NewtonThirdLaw : public ::testing::TestWithParam<dem::RollingModelKind> {};

TEST_P(NewtonThirdLaw, PairForcesAreEqualAndOpposite) {
  const dem::Material a{"a", 1e8, 0.25, 2500}, b{"b", 3e8, 0.35, 7800};
  const double ra = 1e-3, rb = 1.5e-3;
  const double dt = 0.05 * dem::rayleigh_time(ra, a);
  dem::Model m = make_model({a, b}, {0.4, 0.6, 0.2}, dt, 0.2e-3);
  m.rolling = GetParam();
  m.validate();
  dem::State s;
  dem::resize_state(s, 2);
  dem::set_particle(m, s, 0, 0, 0, ra, Vec3(0, 0, 0));
  dem::set_particle(m, s, 1, 1, 1, rb, Vec3(ra + rb + 0.05e-3, 0.8e-3, 0.3e-3));
  dem::update_derived(s);
  s.v.col(0) = Vec3(0.5, 0.1, -0.05);
  s.v.col(1) = Vec3(-0.3, -0.2, 0.1);
  s.omega.col(0) = Vec3(100, -50, 300);
  s.omega.col(1) = Vec3(-80, 20, 10);
  dem::Workspace ws;
  dem::set_threads(ws, 1);
  dem::prepare(m, s, ws);
  long contact_steps = 0;
  double worst_torque = 0.0;
  for (long k = 0; k < 20000; ++k) {
    dem::step(m, s, ws);
    const Vec3 f0 = s.force.col(0), f1 = s.force.col(1);
    if (f0.squaredNorm() == 0.0 && contact_steps > 0) break;  // contact over
    if (f0.squaredNorm() == 0.0) continue;
    ++contact_steps;
    for (int c = 0; c < 3; ++c) ASSERT_EQ(f0[c], -f1[c]) << "step " << k << " component " << c;
    const Vec3 d = s.x.col(0) - s.x.col(1);
    const Vec3 net = s.torque.col(0) + s.torque.col(1) + d.cross(f0);
    worst_torque = std::max(worst_torque, net.norm() / (d.norm() * f0.norm()));
  }
  std::printf("[Newton3 %s] %ld contact steps, worst |T_i + T_j + d x F|/(r|F|) = %.2e\n",
              dem::rolling_model_name(GetParam()), contact_steps, worst_torque);
  EXPECT_GT(contact_steps, 20) << "the grains did not collide";
  EXPECT_LT(worst_torque, kTorqueBalanceRel);
  expect_no_warnings(s);
}

INSTANTIATE_TEST_SUITE_P(AllRollingModels, NewtonThirdLaw,
                         ::testing::Values(dem::RollingModelKind::kNone, dem::RollingModelKind::kCdt,
                                           dem::RollingModelKind::kEpsd2),
                         [](const auto& info) { return std::string(dem::rolling_model_name(info.param)); });

}  // namespace
}  // namespace demlab::test::phys
