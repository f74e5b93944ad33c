// Chung & Ooi (2011) benchmark Tests 1-5 (science.md §4.2) against the Hertz analytics of §4.1 and
// rigid-body impulse theory, run through the full solver pipeline (prepare/step, neighbour lists,
// velocity Verlet, the composed contact law).
//
// The "rigid plane" of Tests 2-5 is a wall material with E = 1000 E_sphere and the sphere's Poisson
// ratio, as in the Yade Chung-Ooi scripts; the analytics below use the Y* of that exact pair, so the
// 0.1 % compliance of the wall is not an error source. Test 1-3 comparisons with the rounded numbers
// printed in science.md use a truly rigid plane (E* = E/(1-nu^2)).
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/physics_cases.hpp"

namespace demlab::test::phys {
namespace {

// Materials (science.md §4.2 table).
const dem::Material kGlass{"glass", 48e9, 0.20, 2800};
const dem::Material kLimestone{"limestone", 20e9, 0.25, 2500};
const dem::Material kAlAlloy{"al_alloy", 70e9, 0.30, 2699};
const dem::Material kMgAlloy{"mg_alloy", 40e9, 0.35, 1800};
const dem::Material kAlOxide{"al_oxide", 380e9, 0.23, 4000};
const dem::Material kCastIron{"cast_iron", 100e9, 0.25, 7000};
const dem::Material kAlAlloyT4{"al_alloy_t4", 70e9, 0.33, 2700};  // Test 4's Al alloy (nu = 0.33)
const dem::Material kSteel{"steel", 208e9, 0.30, 7850};
const dem::Material kPolyethylene{"polyethylene", 1e9, 0.40, 1400};

// Time step as a fraction of the analytic contact duration. With 2000 steps per contact the
// sampled peak misses the true one by ~(pi/2000)^2/2 ~ 1e-6, the velocity-Verlet phase error is
// ~(2 pi/2000)^2 ~ 1e-5 and the interpolated duration is O(dt^2): all far below the 0.1 % tolerance,
// so a failure points at the contact law, not at the discretisation.
constexpr double kStepsPerContact = 2000.0;
// Peak force, peak overlap, duration and the elastic rebound speed vs Hertz analytics: 0.1 %, a tenth
// of the benchmark's published 1 % and ten times what the discretisation leaves (< 1e-4, above), so
// a 1 % error in a mass, an inertia or a modulus (delta_max and t_c go as m^0.4) fails here.
constexpr double kHertzRel = 1e-3;
// science.md prints the analytic numbers with 3 significant digits: rounding is <= 0.5 %.
constexpr double kTableRounding = 5e-3;
// With e = 1 the force must be the Hertz elastic force at every step (no damping): round-off only.
constexpr double kElasticLawRel = 1e-12;


struct ImpactOutcome {
  ImpactRecord rec;
  Vec3 v;      // velocity after the contact [m/s]
  Vec3 w;      // spin after the contact [rad/s]
  double y_eff;
};

// Sphere-plane impact with normal speed vn (towards the plane) and tangential speed vt along +x.
// One thread: a single contact has nothing to share, and OpenMP barriers on a loaded 2-core machine
// cost more than the work (the physics is thread-count independent: determinism_test.cpp).
ImpactOutcome plane_impact(const dem::Material& sphere, const dem::PairCoefficients& coeff, double radius,
                           double vn, double vt, double dt, bool limit_force = false) {
  const dem::Material wall = rigid_wall_for(sphere);
  SpherePlaneCase c;
  const double gap = 5.0 * vn * dt;  // contact starts after a few steps
  setup_sphere_plane(c, sphere, wall, coeff, radius, dt, 0.05 * radius, Vec3(vt, 0, -vn), Vec3::Zero(), gap);
  c.model.law.limit_force = limit_force;
  dem::set_threads(c.ws, 1);
  const double ys = y_star(sphere, wall);
  const ImpactRecord r = run_impact(c.model, c.state, c.ws, plane_overlap, plane_normal_force, 10000000L,
                                    coeff.friction == 0.0 ? 4.0 / 3.0 * ys * std::sqrt(radius) : 0.0);
  EXPECT_TRUE(r.ended) << sphere.name << ": contact did not end";
  expect_no_warnings(c.state);
  return {r, c.state.v.col(0), c.state.omega.col(0), ys};
}

// ------------------------------------------------------------------------------------------------
// The analytic helper itself reproduces the numbers printed in science.md §4.2 (Tests 1-3).
TEST(ChungOoiAnalytics, ReproduceScienceTable) {
  struct Row { const dem::Material* m; bool pair; double r, v, d_um, f_kn, tc_us; };
  const Row rows[] = {
      {&kGlass, true, 0.010, 20.0, 274, 10.7, 40.3},   {&kLimestone, true, 0.010, 20.0, 368, 7.11, 54.2},
      {&kAlAlloy, false, 0.10, 0.2, 49.7, 11.4, 730},   {&kMgAlloy, false, 0.10, 0.2, 52.1, 7.23, 770},
      {&kAlOxide, false, 2.5e-3, 3.9, -1, 0.615, 6.1}, {&kCastIron, false, 2.5e-3, 3.9, -1, 0.507, 13.0},
  };
  for (const Row& w : rows) {
    const double m = sphere_mass(w.r, w.m->density);
    const double ystar = w.pair ? 1.0 / (2.0 * (1 - w.m->poisson * w.m->poisson) / w.m->youngs)
                                : w.m->youngs / (1 - w.m->poisson * w.m->poisson);  // rigid plane
    const HertzImpact h = hertz_impact(ystar, w.pair ? w.r / 2 : w.r, w.pair ? m / 2 : m, w.v);
    SCOPED_TRACE(w.m->name);
    if (w.d_um > 0) {
      EXPECT_LT(rel_err(h.delta_max, w.d_um * 1e-6), kTableRounding);
    }
    EXPECT_LT(rel_err(h.f_max, w.f_kn * 1e3), kTableRounding);
    // 0.73 ms / 0.77 ms / 6.1 us are printed with 2 significant digits: rounding <= 1/146 ~ 0.7 %
    const double tc_round = w.tc_us >= 100 || w.tc_us < 10 ? 1.0 / 120.0 : kTableRounding;
    EXPECT_LT(rel_err(h.t_c, w.tc_us * 1e-6), tc_round) << h.t_c;
  }
}

// ------------------------------------------------------------------------------------------------
// Test 1: elastic normal impact of two identical spheres, each at 10 m/s towards the other.
class ChungOoiTest1 : public ::testing::TestWithParam<dem::Material> {};

TEST_P(ChungOoiTest1, PeakForceOverlapAndDurationMatchHertz) {
  const dem::Material mat = GetParam();
  const double r = 0.010, v = 10.0;
  const double m = sphere_mass(r, mat.density);
  const double ys = y_star(mat, mat);
  const HertzImpact h = hertz_impact(ys, r / 2, m / 2, 2 * v);
  const double dt = h.t_c / kStepsPerContact;

  dem::Model model = make_model({mat}, {0.3, 1.0, 0.0}, dt, 0.05 * r);
  model.validate();
  dem::State s;
  dem::resize_state(s, 2);
  const double gap = 5.0 * 2 * v * dt;
  dem::set_particle(model, s, 0, 0, 0, r, Vec3(-(r + gap / 2), 0, 0));
  dem::set_particle(model, s, 1, 1, 0, r, Vec3(+(r + gap / 2), 0, 0));
  dem::update_derived(s);
  s.v.col(0) = Vec3(v, 0, 0);
  s.v.col(1) = Vec3(-v, 0, 0);
  dem::Workspace ws;
  dem::set_threads(ws, 1);
  auto overlap = [](const dem::State& st) { return st.radius[0] + st.radius[1] - (st.x.col(0) - st.x.col(1)).norm(); };
  auto fnormal = [](const dem::State& st) { return st.force.col(0).dot((st.x.col(0) - st.x.col(1)).normalized()); };
  const ImpactRecord rec = run_impact(model, s, ws, overlap, fnormal, 100000, 4.0 / 3.0 * ys * std::sqrt(r / 2));
  ASSERT_TRUE(rec.ended);
  expect_no_warnings(s);

  std::printf("[Test1 %s] d_max %.5g (err %.2e)  F_max %.5g (err %.2e)  t_c %.5g (err %.2e)\n", mat.name.c_str(),
              rec.peak_overlap, rel_err(rec.peak_overlap, h.delta_max), rec.peak_force,
              rel_err(rec.peak_force, h.f_max),
              rec.duration(), rel_err(rec.duration(), h.t_c));
  record("err_delta_max", rel_err(rec.peak_overlap, h.delta_max));
  record("err_f_max", rel_err(rec.peak_force, h.f_max));
  record("err_t_c", rel_err(rec.duration(), h.t_c));
  EXPECT_LT(rel_err(rec.peak_overlap, h.delta_max), kHertzRel);
  EXPECT_LT(rel_err(rec.peak_force, h.f_max), kHertzRel);
  EXPECT_LT(rel_err(rec.duration(), h.t_c), kHertzRel);
  EXPECT_LT(rec.max_hertz_misfit, kElasticLawRel) << "F-delta does not follow 4/3 Y* sqrt(R*) d^1.5";
  // e = 1: elastic rebound, each sphere leaves at its impact speed (energy-conserving integrator).
  EXPECT_LT(rel_err(-s.v(0, 0), v), kHertzRel);
  EXPECT_LT(rel_err(s.v(0, 1), v), kHertzRel);
}

INSTANTIATE_TEST_SUITE_P(GlassAndLimestone, ChungOoiTest1, ::testing::Values(kGlass, kLimestone),
                         [](const auto& info) { return info.param.name; });

// ------------------------------------------------------------------------------------------------
// Test 2: elastic normal impact of a sphere with a rigid plane, R = 0.1 m, v = 0.2 m/s, mu = 0.
class ChungOoiTest2 : public ::testing::TestWithParam<dem::Material> {};

TEST_P(ChungOoiTest2, PeakForceOverlapAndDurationMatchHertz) {
  const dem::Material mat = GetParam();
  const double r = 0.10, v = 0.2;
  const double ys = y_star(mat, rigid_wall_for(mat));
  const HertzImpact h = hertz_impact(ys, r, sphere_mass(r, mat.density), v);
  const ImpactOutcome o = plane_impact(mat, {0.0, 1.0, 0.0}, r, v, 0.0, h.t_c / kStepsPerContact);
  std::printf("[Test2 %s] d_max %.5g (err %.2e)  F_max %.5g (err %.2e)  t_c %.5g (err %.2e)\n", mat.name.c_str(),
              o.rec.peak_overlap, rel_err(o.rec.peak_overlap, h.delta_max), o.rec.peak_force,
              rel_err(o.rec.peak_force, h.f_max), o.rec.duration(), rel_err(o.rec.duration(), h.t_c));
  record("err_delta_max", rel_err(o.rec.peak_overlap, h.delta_max));
  record("err_f_max", rel_err(o.rec.peak_force, h.f_max));
  record("err_t_c", rel_err(o.rec.duration(), h.t_c));
  EXPECT_LT(rel_err(o.rec.peak_overlap, h.delta_max), kHertzRel);
  EXPECT_LT(rel_err(o.rec.peak_force, h.f_max), kHertzRel);
  EXPECT_LT(rel_err(o.rec.duration(), h.t_c), kHertzRel);
  EXPECT_LT(o.rec.max_hertz_misfit, kElasticLawRel);
  EXPECT_LT(rel_err(o.v.z(), v), kHertzRel);
}

INSTANTIATE_TEST_SUITE_P(AlAndMgAlloy, ChungOoiTest2, ::testing::Values(kAlAlloy, kMgAlloy),
                         [](const auto& info) { return info.param.name; });

// ------------------------------------------------------------------------------------------------
// Test 3: normal impact with restitution e_input = 0.2 ... 1.0 (R = 2.5 mm, v = 3.9 m/s).
//
// The rebound is compared not with e_input but with what the LIGGGHTS damping law (contact-model.md
// §1) really gives: an RK4 integration of the same 1-DOF law at a tiny step (rk4_restitution). The
// deviation e_law/e_input - 1 is recorded (RecordProperty "dev_*" and the "[Test3]" table).
//
// Measured (identical for both materials and any impact speed: the law is scale-free):
//   e_input               0.2     0.3     0.4     0.5     0.6     0.7     0.8     0.9     1.0
//   limitForce off  e_law 0.2000  0.3000  0.4000  0.5000  0.6000  0.7000  0.8000  0.9000  1.0000
//                   dev   +2e-7   +3e-7   +3e-7   +2e-7   +2e-7   +1e-7   +1e-7   +3e-8   0
//                   min F_n / F_max(elastic): -0.095 -0.103 -0.103 -0.096 -0.082 -0.064 -0.043 -0.020 0
//   limitForce on   e_law 0.3249  0.3971  0.4720  0.5503  0.6323  0.7182  0.8081  0.9020  1.0000
//                   dev   +62.4%  +32.4%  +18.0%  +10.1%  +5.4%   +2.6%   +1.0%   +0.23%  0
// So with the LIGGGHTS default (limitForce off) the 2 sqrt(5/6) beta prefactor reproduces e_input
// to < 1e-6: the attractive tail (up to -10 % of the peak force) is part of what makes it exact.
// The "approximate e" of the literature (science.md §4.1, Thornton et al. 2013) is the clamped law,
// whose rebound is too high, badly so for e < 0.5. The DEM run matches the RK4 law to < 2.5e-4 in
// both cases (the O(dt) half-step-velocity dashpot error, largest at e = 0.2).
constexpr double kRestitutionRel = 1e-3;  // 4x the measured 2.5e-4 (the brief's bar is 0.5 %)
// The recorded deviation of the law from e_input (limitForce off) is also asserted, so a change of the
// beta formula or the sqrt(5/6) constant fails here: RK4 reproduces it to 1e-6, 1e-5 leaves margin.
constexpr double kLawVsInputRel = 1e-5;
// RK4 step: 1/100000 of the elastic contact time. The d^{1/4} damping makes the ODE non-smooth at
// d = 0, so the order drops there; halving the step must not move e by more than kRk4Converged.
constexpr double kRk4StepsPerContact = 1e5;
constexpr double kRk4Converged = 1e-6;
// DEM step for Test 3: t_c/4000. Velocity Verlet evaluates the dashpot with the half-step velocity
// (the force is computed between the two half kicks, as in LIGGGHTS), an O(dt) error in e; at
// t_c/4000 it is < 3e-4 (measured), a twentieth of the tolerance.
constexpr double kTest3StepsPerContact = 4000.0;

class ChungOoiTest3 : public ::testing::TestWithParam<dem::Material> {};

TEST_P(ChungOoiTest3, ReboundMatchesLiggghtsDampingLaw) {
  const dem::Material mat = GetParam();
  const double r = 2.5e-3, v = 3.9;
  const double m = sphere_mass(r, mat.density);
  const double ys = y_star(mat, rigid_wall_for(mat));
  const HertzImpact h = hertz_impact(ys, r, m, v);
  std::printf("[Test3 %s] elastic t_c %.4g s, F_max %.4g N\n", mat.name.c_str(), h.t_c, h.f_max);
  for (bool limit : {false, true}) {
    const char* tag = limit ? "limitForce on " : "limitForce off";
    std::printf("[Test3 %s %s]  e_input  e_law(RK4)  e_DEM       DEM/law-1   law/input-1  min F_n/F_max\n",
                mat.name.c_str(), tag);
    for (double e_in : {0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0}) {
      SCOPED_TRACE(std::string(tag) + " e_input = " + std::to_string(e_in));
      const double beta = beta_of(e_in);
      const double h_rk4 = h.t_c / kRk4StepsPerContact;
      const RestitutionReference ref = rk4_restitution(ys, r, m, beta, v, h_rk4, limit);
      const RestitutionReference ref2 = rk4_restitution(ys, r, m, beta, v, 0.5 * h_rk4, limit);
      ASSERT_LT(std::fabs(ref.e - ref2.e), kRk4Converged) << "RK4 reference not converged";
      const ImpactOutcome o = plane_impact(mat, {0.0, e_in, 0.0}, r, v, 0.0, h.t_c / kTest3StepsPerContact, limit);
      const double e_dem = o.v.z() / v;
      std::printf("[Test3 %s %s]  %.2f     %.7f   %.7f   %+.2e   %+.3e   %+.3e\n", mat.name.c_str(), tag, e_in,
                  ref.e, e_dem, e_dem / ref.e - 1, ref.e / e_in - 1, o.rec.min_normal_force / h.f_max);
      const std::string key = std::string(limit ? "limit_" : "") + std::to_string(e_in).substr(0, 3);
      record("e_law_" + key, ref.e);
      record("e_dem_" + key, e_dem);
      record("dev_law_vs_input_" + key, ref.e / e_in - 1);
      EXPECT_LT(rel_err(e_dem, ref.e), kRestitutionRel);
      if (!limit) {
        EXPECT_LT(rel_err(ref.e, e_in), kLawVsInputRel);
        if (e_in < 1.0) {
          EXPECT_LT(o.rec.min_normal_force, 0.0) << "expected the attractive tail (limitForce off)";
        }
      } else {
        EXPECT_GE(o.rec.min_normal_force, 0.0) << "limitForce on must clamp F_n >= 0";
        if (e_in < 1.0) {
          EXPECT_GT(ref.e, e_in) << "dropping the attractive tail removes dissipation";
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AlOxideAndCastIron, ChungOoiTest3, ::testing::Values(kAlOxide, kCastIron),
                         [](const auto& info) { return info.param.name; });

// ------------------------------------------------------------------------------------------------
// Test 4: oblique impacts at |v| = 3.9 m/s, theta = 5..85 deg from the normal, mu = 0.092, e = 0.98,
// no initial spin. Rigid-body impulse theory (science.md §4.2): gross sliding for the whole impact
// when vt/vn >= 7/2 mu (1 + e) (theta >= 32.5 deg); then
//   e_t = v't/vt = 1 - mu (1 + e) vn/vt,   R w' = 5/2 mu (1 + e) vn.
// e is the normal restitution measured from v'n (0.98000, Test 3), so the check isolates the
// tangential model.
// The spin prediction includes the LIGGGHTS lever arm R - delta/2: the angular impulse is
// mu N (R - <delta>_F/2), <delta>_F = 0.818 delta_max(vn) (hertz_mean_overlap_fraction). Without it
// the spin is 0.1 % (Al oxide) to 1.1 % (polyethylene, Test 5) below the rigid-body line.
// Sliding-branch tolerance: 0.1 %, a tenth of the brief's 1 % (measured: < 1e-4 for e_t, < 3e-4 for
// the spin), so dropping the lever arm R - delta/2 (0.1-1.1 % on the spin) fails.
constexpr double kSlidingRel = 1e-3;
// First angle asserted on the sliding branch: the first sweep angle past the 32.5 deg threshold.
constexpr double kSlidingFromDeg = 35.0;
// Angular momentum about the contact point: m (vt - v't) c = I w' for any tangential history, so
// R w' = 5/2 (vt - v't) c/R. Holds in both regimes to the lever-arm variation (delta/R).
constexpr double kImpulseSpinRel = 1e-3;
// Robust bounds in the sticking regime (theta < 32.5 deg): the rigid-body value e_t = 5/7 is NOT
// asserted, because tangential compliance (Mindlin spring) lets the contact point reverse, which
// moves e_t away from 5/7 (Maw, Barber & Fawcett 1976; Kharaz et al. 2001). Physically robust are:
//   * Coulomb bound: |Delta vt| <= mu (1 + e) vn (the tangential impulse cannot exceed mu N);
//   * the contact-point tangential COR beta_t = (7 e_t - 5)/2 lies in [-1, 1] (a passive spring can
//     at most reverse the contact-point velocity), i.e. 3/7 <= e_t <= 1;
//   * no energy gain.
constexpr double kBoundSlack = 2e-3;

struct Oblique {
  double theta_deg, vn, vt, e_n, e_t, rw;
  double lever;  // expected mean lever arm / R for a sliding contact: 1 - 0.409 delta_max(vn)/R
};

std::vector<Oblique> oblique_sweep(const dem::Material& mat, double mu, double e, double r, double speed,
                                   const std::vector<double>& angles) {
  const double m = sphere_mass(r, mat.density);
  const double ys = y_star(mat, rigid_wall_for(mat));
  const double tc_min = hertz_impact(ys, r, m, speed).t_c;  // shortest contact (largest vn)
  std::vector<Oblique> out;
  for (double th : angles) {
    const double vn = speed * std::cos(th * std::numbers::pi / 180), vt = speed * std::sin(th * std::numbers::pi / 180);
    const ImpactOutcome o = plane_impact(mat, {mu, e, 0.0}, r, vn, vt, tc_min / kStepsPerContact);
    const double lever = 1.0 - 0.5 * hertz_mean_overlap_fraction() * hertz_impact(ys, r, m, vn).delta_max / r;
    out.push_back({th, vn, vt, o.v.z() / vn, o.v.x() / vt, r * o.w.y(), lever});
    const double ke0 = 0.5 * m * speed * speed;
    const double ke1 = 0.5 * m * o.v.squaredNorm() + 0.5 * 0.4 * m * r * r * o.w.squaredNorm();
    EXPECT_LE(ke1, ke0 * (1 + 1e-9)) << "energy gained at theta " << th;
  }
  return out;
}

class ChungOoiTest4 : public ::testing::TestWithParam<dem::Material> {};

TEST_P(ChungOoiTest4, TangentialRestitutionAndSpinFollowImpulseTheory) {
  const dem::Material mat = GetParam();
  const double mu = 0.092, e = 0.98, r = 2.5e-3, speed = 3.9;
  std::vector<double> angles;
  for (double th = 5; th <= 85; th += 5) angles.push_back(th);
  const auto rows = oblique_sweep(mat, mu, e, r, speed, angles);
  const double threshold = std::atan(3.5 * mu * (1 + e)) * 180 / std::numbers::pi;
  std::printf("[Test4 %s] sliding threshold %.2f deg\n", mat.name.c_str(), threshold);
  std::printf("[Test4 %s] theta  e_n      e_t      e_t(rigid)  err      Rw'       Rw'(rigid)  err\n", mat.name.c_str());
  for (const Oblique& o : rows) {
    SCOPED_TRACE("theta = " + std::to_string(o.theta_deg));
    const bool sliding = o.vt / o.vn >= 3.5 * mu * (1 + o.e_n);
    const double et_rigid = sliding ? 1 - mu * (1 + o.e_n) * o.vn / o.vt : 5.0 / 7.0;
    const double rw_rigid = sliding ? 2.5 * mu * (1 + o.e_n) * o.vn * o.lever : 5.0 / 7.0 * o.vt;
    std::printf("[Test4 %s] %4.0f  %.5f  %.5f  %.5f    %+.2e  %.5f  %.5f     %+.2e  %s\n", mat.name.c_str(),
                o.theta_deg, o.e_n, o.e_t, et_rigid, o.e_t / et_rigid - 1, o.rw, rw_rigid, o.rw / rw_rigid - 1,
                sliding ? "sliding" : "sticking (rigid theory; not asserted)");
    // spin and tangential impulse are tied by angular momentum about the contact point
    EXPECT_LT(rel_err(o.rw, 2.5 * (o.vt - o.e_t * o.vt) * o.lever), kImpulseSpinRel);
    if (o.theta_deg >= kSlidingFromDeg) {
      EXPECT_LT(rel_err(o.e_t, et_rigid), kSlidingRel);
      EXPECT_LT(rel_err(o.rw, rw_rigid), kSlidingRel);
    } else if (!sliding) {
      EXPECT_LE(o.vt * (1 - o.e_t), mu * (1 + o.e_n) * o.vn * (1 + kBoundSlack));  // Coulomb
      EXPECT_GE(o.e_t, 3.0 / 7.0 - kBoundSlack);
      EXPECT_LE(o.e_t, 1.0 + kBoundSlack);
    }
    record("e_t_" + std::to_string(static_cast<int>(o.theta_deg)), o.e_t);
  }
}

INSTANTIATE_TEST_SUITE_P(AlOxideAndAlAlloy, ChungOoiTest4, ::testing::Values(kAlOxide, kAlAlloyT4),
                         [](const auto& info) { return info.param.name; });

// ------------------------------------------------------------------------------------------------
// Test 5: constant vn = 5 m/s, vt = 0.1 ... 70 m/s, R = 10 um, mu = 0.3, e = 1 (science.md §4.2).
// Normalised incidence psi = vt/(mu vn), recoil psi' = v't/(mu v'n) (centre velocity) and spin
// Omega = R w'/(mu vn). Gross-sliding branch (psi >= 7/2 (1 + e) = 7): psi' = (psi - (1 + e))/e and
// Omega = 5/2 (1 + e). The contact-point recoil psi'_cp = (v't - R w')/(mu v'n) = (psi - 7/2(1+e))/e
// is the line of Maw's diagram; both are checked. Spin with the lever-arm factor as in Test 4
// (delta_max/R = 2.7 % for polyethylene at 5 m/s). Tolerance as Test 4.
// First psi asserted on the branch: the first sweep point past psi = 7 (vt = 10.5 m/s).
constexpr double kTest5SlidingFromPsi = 7.0;

class ChungOoiTest5 : public ::testing::TestWithParam<dem::Material> {};

TEST_P(ChungOoiTest5, NormalisedRecoilAndSpinOnSlidingBranch) {
  const dem::Material mat = GetParam();
  const double mu = 0.3, e = 1.0, r = 10e-6, vn = 5.0;
  const double m = sphere_mass(r, mat.density);
  const double ys = y_star(mat, rigid_wall_for(mat));
  const HertzImpact h = hertz_impact(ys, r, m, vn);
  const double dt = h.t_c / kStepsPerContact;
  const double lever = 1.0 - 0.5 * hertz_mean_overlap_fraction() * h.delta_max / r;
  std::printf("[Test5 %s]  psi      psi'      psi'(line)  err       psi'_cp   line_cp   Omega    err\n",
              mat.name.c_str());
  for (double vt : {0.1, 0.5, 1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0}) {
    SCOPED_TRACE("vt = " + std::to_string(vt));
    const ImpactOutcome o = plane_impact(mat, {mu, e, 0.0}, r, vn, vt, dt);
    const double en = o.v.z() / vn;
    const double psi = vt / (mu * vn);
    const double psi_r = o.v.x() / (mu * o.v.z());
    const double psi_cp = (o.v.x() - r * o.w.y()) / (mu * o.v.z());
    const double omega = r * o.w.y() / (mu * vn);
    const double omega_line = 2.5 * (1 + en) * lever;
    const double line = (psi - (1 + en)) / en, line_cp = line - omega_line / en;
    const bool branch = psi >= kTest5SlidingFromPsi;
    std::printf("[Test5 %s] %7.3f  %8.4f  %8.4f    %+.2e  %8.4f  %8.4f  %7.4f  %+.2e  %s\n", mat.name.c_str(), psi,
                psi_r, line, psi_r / line - 1, psi_cp, line_cp, omega, omega / omega_line - 1,
                branch ? "sliding branch" : "below branch (line not applicable)");
    if (branch) {
      EXPECT_LT(rel_err(psi_r, line), kSlidingRel);
      EXPECT_LT(rel_err(psi_cp, line_cp), kSlidingRel);
      EXPECT_LT(rel_err(omega, omega_line), kSlidingRel);
    } else {
      // below the branch: bounded by the sliding value, positive forward spin (robust bounds as Test 4)
      EXPECT_LE(omega, omega_line * (1 + kBoundSlack));
      EXPECT_GT(omega, 0.0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SteelAndPolyethylene, ChungOoiTest5, ::testing::Values(kSteel, kPolyethylene),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace demlab::test::phys
