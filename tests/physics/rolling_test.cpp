// Rolling resistance verification (science.md §4.3, Ai et al. 2011): a ball on a plane with the CDT
// (LIGGGHTS `cdt`, type A) and EPSD2 (type C) models.
//
// Set-up: ball R = 5 mm, rho = 2500 kg/m^3, E = 1e7 Pa, nu = 0.3 (the PFC flat-surface verification
// ball, science.md §4.3); plane z = 0 with E = 1000 E_ball ("rigid"); mu = 0.5 (never slides here),
// e = 0.5, mu_r = 0.05. The ball starts at its static overlap under gravity, so no bounce.
// Inclines are made by tilting gravity, the plane stays z = 0.
//
// Analytic (sphere on a plane, constant rolling torque mu_r R N): m dv/dt = F_gravity,t - F_t,
// I dw/dt = F_t c - mu_r R N, v = w c  =>  a = c (F_gt c - mu_r R N) / (m c^2 + I)
//   = (5/7) (g sin(theta) - mu_r g cos(theta)) for c = R. c = R - delta/2 is the LIGGGHTS lever arm;
// delta/R = 1.1e-3 here, so the (5/7) form is used and the difference is inside the tolerance.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/physics_cases.hpp"

namespace demlab::test::phys {
namespace {

const dem::Material kBall{"ball", 1e7, 0.3, 2500};
constexpr double kR = 5e-3;        // ball radius [m]
constexpr double kG = 9.81;        // [m/s^2]
constexpr double kMuR = 0.05;      // rolling friction [-]
constexpr double kMu = 0.5;        // sliding friction [-]
constexpr double kE = 0.5;         // restitution [-]
// dt = 2e-5 s = 0.046 T_R (T_R = 4.3e-4 s); the stiffest mode (normal/rolling-spring oscillation of
// the resting ball, ~1700 rad/s) gets w dt = 0.034, so all modes are resolved and stable.
constexpr double kDt = 2e-5;
// Deceleration while rolling: the brief's 2 %. Sources of deviation: the lever arm R - delta/2
// (0.1 %), the normal-force ripple of the start (< 0.1 % of mg after the first ms), the fit window.
constexpr double kDecelRel = 2e-2;

struct Ball {
  SpherePlaneCase c;
  double m = 0, inertia = 0, delta_eq = 0;
};

// A ball resting on the plane (static overlap for the normal gravity component), gravity tilted by
// theta about y so that the downhill direction is +x.
void make_ball(Ball& b, dem::RollingModelKind model, double theta, const Vec3& v0, const Vec3& w0) {
  const dem::Material wall = rigid_wall_for(kBall);
  b.m = sphere_mass(kR, kBall.density);
  b.inertia = 0.4 * b.m * kR * kR;
  const double n = b.m * kG * std::cos(theta);
  b.delta_eq = std::pow(n / (4.0 / 3.0 * y_star(kBall, wall) * std::sqrt(kR)), 2.0 / 3.0);
  setup_sphere_plane(b.c, kBall, wall, {kMu, kE, kMuR}, kR, kDt, 0.1 * kR, v0, w0, -b.delta_eq, model);
  b.c.model.gravity = Vec3(kG * std::sin(theta), 0, -kG * std::cos(theta));
  dem::set_threads(b.c.ws, 1);  // one particle: threads only add barrier cost
  dem::prepare(b.c.model, b.c.state, b.c.ws);
}

// Least-squares slope of y(t).
double slope(const std::vector<double>& t, const std::vector<double>& y) {
  double st = 0, sy = 0, stt = 0, sty = 0;
  const double n = static_cast<double>(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    st += t[k];
    sy += y[k];
    stt += t[k] * t[k];
    sty += t[k] * y[k];
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}

const char* name_of(dem::RollingModelKind k) { return dem::rolling_model_name(k); }

// ------------------------------------------------------------------------------------------------
// (a) Flat plane, v0 = 0.1 m/s, w0 = v0/R: constant deceleration (5/7) mu_r g = 0.350 m/s^2 until the
// stop at t = 7 v0/(5 mu_r g) = 0.285 s. Fitted over [0.1, 0.7] t_stop (pure rolling, away from
// the start transient and the stop).
class RollingOnFlat : public ::testing::TestWithParam<dem::RollingModelKind> {};

TEST_P(RollingOnFlat, DeceleratesAtFiveSeventhsMuRG) {
  const double v0 = 0.1;
  Ball b;
  make_ball(b, GetParam(), 0.0, Vec3(v0, 0, 0), Vec3(0, v0 / kR, 0));
  const double a_ref = 5.0 / 7.0 * kMuR * kG;
  const double t_stop = v0 / a_ref;
  std::vector<double> ts, vs;
  while (b.c.state.time < 0.7 * t_stop) {
    dem::step(b.c.model, b.c.state, b.c.ws);
    if (b.c.state.time > 0.1 * t_stop) {
      ts.push_back(b.c.state.time);
      vs.push_back(b.c.state.v(0, 0));
    }
  }
  const double a = -slope(ts, vs);
  // rolling, not sliding: the contact point is at rest relative to the plane (to the lever-arm term)
  const double v_slip = b.c.state.v(0, 0) - (kR - 0.5 * b.delta_eq) * b.c.state.omega(1, 0);
  std::printf("[Rolling flat %s] a = %.5f m/s^2, (5/7) mu_r g = %.5f, err %+.2e, slip %.2e m/s\n",
              name_of(GetParam()), a, a_ref, a / a_ref - 1, v_slip);
  record("decel_rel_err", a / a_ref - 1);
  EXPECT_LT(rel_err(a, a_ref), kDecelRel);
  EXPECT_LT(std::fabs(v_slip), 1e-3 * v0) << "the ball slides instead of rolling";
  expect_no_warnings(b.c.state);
}

INSTANTIATE_TEST_SUITE_P(CdtAndEpsd2, RollingOnFlat,
                         ::testing::Values(dem::RollingModelKind::kCdt, dem::RollingModelKind::kEpsd2),
                         [](const auto& info) { return std::string(name_of(info.param)); });

// ------------------------------------------------------------------------------------------------
// (b) Incline. mu_r is the tangent of the steepest slope the rolling torque can hold (science.md
// §4.3): a ball released at rest stays put for tan(theta) < mu_r and rolls down with
// a = (5/7) g (sin(theta) - mu_r cos(theta)) for tan(theta) > mu_r.
//
// EPSD2 static case: after the release transient has decayed (tangential dashpot, e = 0.5), the creep
// speed is zero to round-off and the spring torque carries the whole gravity moment F_t c.
// CDT on the same slope creeps downhill at a constant ~1e-5 m/s (measured; the defect of (c), "slow
// drift", science.md §4.3). That is LIGGGHTS behaviour, so it is asserted too: a change here means
// the CDT model no longer reproduces LIGGGHTS.
constexpr double kStaticTan = 0.6 * kMuR;    // tan(theta) = 0.03 < mu_r
constexpr double kRollingTan = 2.0 * kMuR;   // tan(theta) = 0.10 > mu_r
// Creep allowed after settling: 1e-9 m/s, i.e. 1e-8 of the speed the ball would reach rolling
// without resistance in the same time; measured values are at round-off (see the log).
constexpr double kCreepSpeed = 1e-9;
constexpr double kCdtCreepMin = 1e-7;  // [m/s], 100x below the measured 1.3e-5, 100x above EPSD2's bound
// Spring torque vs applied moment F_t c = m g sin(theta) c: settled to round-off; 1e-6 leaves margin
// for the decaying transient.
constexpr double kTorqueBalanceRel = 1e-6;

TEST(RollingOnIncline, Epsd2HoldsBelowMuRWhileCdtCreeps) {
  const double theta = std::atan(kStaticTan);
  for (auto kind : {dem::RollingModelKind::kEpsd2, dem::RollingModelKind::kCdt}) {
    Ball b;
    make_ball(b, kind, theta, Vec3::Zero(), Vec3::Zero());
    dem::State& s = b.c.state;
    const double settle = 0.3, window = 0.2;  // [s]
    while (s.time < settle) dem::step(b.c.model, s, b.c.ws);
    const double x0 = s.x(0, 0);
    double vmax = 0.0;
    while (s.time < settle + window) {
      dem::step(b.c.model, s, b.c.ws);
      vmax = std::max(vmax, s.v.col(0).norm());
    }
    const double creep = (s.x(0, 0) - x0) / window;
    std::printf("[Rolling incline tan=%.3f %s] creep %.3e m/s, max |v| %.3e m/s, |w| %.3e rad/s\n", kStaticTan,
                name_of(kind), creep, vmax, s.omega.col(0).norm());
    record(std::string(name_of(kind)) + "_creep_speed", creep);
    record(std::string(name_of(kind)) + "_max_speed", vmax);
    if (kind == dem::RollingModelKind::kEpsd2) {
      EXPECT_LT(std::fabs(creep), kCreepSpeed);
      EXPECT_LT(vmax, kCreepSpeed);
      ASSERT_EQ(s.walls.size(), 1u);
      ASSERT_EQ(s.walls[0].roll.size(), 3u);
      const Vec3 spring(s.walls[0].roll[0], s.walls[0].roll[1], s.walls[0].roll[2]);
      const double applied = b.m * kG * std::sin(theta) * (kR - 0.5 * b.delta_eq);
      std::printf("[Rolling incline EPSD2] spring torque %.6e N m, applied moment F_t c %.6e N m, limit %.6e\n",
                  spring.norm(), applied, kMuR * kR * b.m * kG * std::cos(theta));
      EXPECT_LT(rel_err(spring.norm(), applied), kTorqueBalanceRel);
    } else {
      EXPECT_GT(creep, kCdtCreepMin) << "CDT ball no longer creeps downhill";
    }
    expect_no_warnings(s);
  }
}

class RollingDownIncline : public ::testing::TestWithParam<dem::RollingModelKind> {};

TEST_P(RollingDownIncline, AcceleratesAboveMuR) {
  const double theta = std::atan(kRollingTan);
  Ball b;
  make_ball(b, GetParam(), theta, Vec3::Zero(), Vec3::Zero());
  std::vector<double> ts, vs;
  while (b.c.state.time < 0.2) {
    dem::step(b.c.model, b.c.state, b.c.ws);
    if (b.c.state.time > 0.02) {
      ts.push_back(b.c.state.time);
      vs.push_back(b.c.state.v(0, 0));
    }
  }
  const double a = slope(ts, vs);
  const double a_ref = 5.0 / 7.0 * kG * (std::sin(theta) - kMuR * std::cos(theta));
  std::printf("[Rolling incline tan=%.3f %s] a = %.5f m/s^2, (5/7) g (sin - mu_r cos) = %.5f, err %+.2e\n",
              kRollingTan, name_of(GetParam()), a, a_ref, a / a_ref - 1);
  record("accel_rel_err", a / a_ref - 1);
  EXPECT_LT(rel_err(a, a_ref), kDecelRel);
  expect_no_warnings(b.c.state);
}

INSTANTIATE_TEST_SUITE_P(CdtAndEpsd2, RollingDownIncline,
                         ::testing::Values(dem::RollingModelKind::kCdt, dem::RollingModelKind::kEpsd2),
                         [](const auto& info) { return std::string(name_of(info.param)); });

// ------------------------------------------------------------------------------------------------
// (c) The known CDT defect (science.md §4.3; Ai et al. 2011): a constant-magnitude torque that flips
// with the spin cannot give a static state.
//
// What it looks like with velocity Verlet (measured, and explained by the integrator): the force is
// evaluated with the half-step spin w_{n+1/2} = w_n + dt/2 T_n/I. Once the ball has "stopped", the
// CDT torque locks into a period-2 cycle T = +-M_r (+ the friction moment): w_{n+1/2} changes sign
// every step, while the full-step spin w_n (what State stores) freezes at a non-zero offset
// |w_n| < M_r dt/(2I) and the ball keeps rolling at v = w_n R forever (here ~2 um/s backwards). The
// EPSD2 spring takes up the torque instead, and the rocking mode is damped by the tangential dashpot
// (~50 1/s here, there is no rolling dashpot in epsd2), so its spin decays to round-off.
// Bounds: CDT full-step spin in (0, M_r dt/I] (the 2-cycle condition), the torque changes sign on
// nearly every step (>= 90 %), the spin does not decay; EPSD2 spin rms < 1e-6 M_r dt/I after 0.6 s.
constexpr double kEpsdRestFraction = 1e-6;
constexpr double kSettleAfterStop = 0.6;  // [s]: EPSD2 transient e^{-50 * 0.6} ~ 1e-13

TEST(RollingAtRest, CdtSpinJittersForeverWhileEpsd2SpinVanishes) {
  const double v0 = 0.1;
  const double t_stop = v0 / (5.0 / 7.0 * kMuR * kG);
  const double m = sphere_mass(kR, kBall.density);
  const double kick = kMuR * kR * m * kG * kDt / (0.4 * m * kR * kR);  // M_r dt / I [rad/s]
  for (auto kind : {dem::RollingModelKind::kCdt, dem::RollingModelKind::kEpsd2}) {
    Ball b;
    make_ball(b, kind, 0.0, Vec3(v0, 0, 0), Vec3(0, v0 / kR, 0));
    dem::State& s = b.c.state;
    const double t0 = t_stop + kSettleAfterStop;
    while (s.time < t0) dem::step(b.c.model, s, b.c.ws);
    const long half = 2500;  // two windows of 0.05 s
    double sum2[2] = {0, 0}, wmin = 1e300, wmax = 0.0, prev_t = s.torque(1, 0);
    long flips = 0;
    const double x0 = s.x(0, 0);
    for (long k = 0; k < 2 * half; ++k) {
      dem::step(b.c.model, s, b.c.ws);
      const double w = s.omega.col(0).norm();
      sum2[k / half] += w * w;
      wmin = std::min(wmin, w);
      wmax = std::max(wmax, w);
      flips += (s.torque(1, 0) * prev_t < 0.0);
      prev_t = s.torque(1, 0);
    }
    const double rms1 = std::sqrt(sum2[0] / half), rms2 = std::sqrt(sum2[1] / half);
    const double rms = std::sqrt((sum2[0] + sum2[1]) / (2 * half));
    const double creep = (s.x(0, 0) - x0) / (2 * half * kDt);
    std::printf("[Rolling rest %s] |w| rms %.3e rad/s = %.3f M_r dt/I (windows %.3e / %.3e), min %.3e, "
                "torque sign flips %ld of %ld steps, creep %.3e m/s\n",
                name_of(kind), rms, rms / kick, rms1, rms2, wmin, flips, 2 * half, creep);
    record(std::string(name_of(kind)) + "_spin_rms_over_kick", rms / kick);
    record(std::string(name_of(kind)) + "_creep_speed", creep);
    if (kind == dem::RollingModelKind::kCdt) {
      EXPECT_GT(wmin, 0.0) << "CDT spin reached exactly 0";
      EXPECT_LE(wmax, kick) << "CDT jitter above M_r dt/I";
      EXPECT_GT(rms2, 0.5 * rms1) << "CDT jitter decays: the defect is gone?";
      EXPECT_GE(flips, 9 * 2 * half / 10) << "rolling torque does not chatter";
    } else {
      EXPECT_LT(rms, kEpsdRestFraction * kick);
    }
    expect_no_warnings(s);
  }
}

}  // namespace
}  // namespace demlab::test::phys
