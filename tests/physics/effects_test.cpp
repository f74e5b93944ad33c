// The optional physics of Model::effects (science.md 7), each against its own closed form:
//   buoyancy   free fall at g (1 - rho_f / rho_p);
//   drag       Stokes terminal velocity and exponential approach, rotational decay;
//   lubrication F = 6 pi eta R*^2 v_n / h between two approaching spheres;
//   adhesion   the SJKR force k A (A from the lens geometry) and the static overlap of a grain on a floor;
//   creep      a grain under a dead load creeps as a standard linear solid, u(t) = F/K + c F/(K (1 - c))
//              (1 - exp(-(1 - c) t / tau)), u = delta^1.5, including across a neighbour-list rebuild.
// The expectations are written from the formulas, not from solver/core/forces.cpp.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "support/physics_cases.hpp"

namespace demlab::test::phys {
namespace {

constexpr double kPi = std::numbers::pi;
const dem::Material kPdms{"pdms", 2.0e6, 0.45, 970.0};
constexpr double kR = 1.7e-3;   // grain radius [m]
constexpr double kG = 9.81;

// One grain far above a floor (no contact), gravity on.
void free_grain(SpherePlaneCase& c, const dem::EffectsSpec& fx, const Vec3& v0 = Vec3::Zero(), const Vec3& w0 = Vec3::Zero()) {
  setup_sphere_plane(c, kPdms, rigid_wall_for(kPdms), {0.5, 0.5, 0.0}, kR, 1e-5, 0.5e-3, v0, w0, 1.0);
  c.model.gravity = Vec3(0, 0, -kG);
  c.model.effects = fx;
  dem::set_threads(c.ws, 1);
  dem::prepare(c.model, c.state, c.ws);
}

TEST(Buoyancy, FreeFallAtReducedGravity) {
  dem::EffectsSpec fx;
  fx.fluid_density = 800.0;
  SpherePlaneCase c;
  free_grain(c, fx);
  const int n = 2000;
  dem::run(c.model, c.state, c.ws, n);
  const double t = n * c.model.dt;
  const double g_eff = kG * (1.0 - fx.fluid_density / kPdms.density);
  EXPECT_NEAR(c.state.v(2, 0), -g_eff * t, 1e-12);
  EXPECT_NEAR(c.state.v(0, 0), 0.0, 1e-15);
}

TEST(FluidDrag, StokesTerminalVelocityAndApproach) {
  dem::EffectsSpec fx;
  fx.fluid_density = 500.0;
  fx.fluid_viscosity = 0.5;   // tau = m / (6 pi eta R) = 2.1 ms
  SpherePlaneCase c;
  free_grain(c, fx, Vec3::Zero(), Vec3(0, 300.0, 0));
  const double m = sphere_mass(kR, kPdms.density), vol = 4.0 / 3.0 * kPi * kR * kR * kR;
  const double tau = m / (6 * kPi * fx.fluid_viscosity * kR);
  const double v_t = (m - fx.fluid_density * vol) * kG / (6 * kPi * fx.fluid_viscosity * kR);
  const double tau_r = 0.4 * m * kR * kR / (8 * kPi * fx.fluid_viscosity * kR * kR * kR);
  const int n = static_cast<int>(std::lround(tau / c.model.dt));
  dem::run(c.model, c.state, c.ws, n);
  double t = n * c.model.dt;
  // velocity Verlet with a velocity-dependent force: first-order accurate in dt/tau = 5e-3
  EXPECT_NEAR(c.state.v(2, 0), -v_t * (1 - std::exp(-t / tau)), 5e-3 * v_t);
  EXPECT_NEAR(c.state.omega(1, 0), 300.0 * std::exp(-t / tau_r), 5e-3 * 300.0);
  dem::run(c.model, c.state, c.ws, 9 * n);
  t = 10 * n * c.model.dt;
  EXPECT_NEAR(c.state.v(2, 0), -v_t * (1 - std::exp(-t / tau)), 1e-3 * v_t);
}

// Two grains at gap h approaching at speed v, no gravity: the force of the first pass.
TEST(FluidDrag, LubricationBetweenApproachingSpheres) {
  dem::EffectsSpec fx;
  fx.fluid_viscosity = 0.1;
  fx.lubrication_max_gap = 2e-4;
  fx.lubrication_min_gap = 1e-5;
  for (double h : {5e-6, 3e-5, 1.5e-4, 3e-4}) {
    dem::Model m = make_model({kPdms}, {0.5, 0.5, 0.0}, 1e-6, 0.5e-3);
    m.effects = fx;
    m.validate();
    dem::State s;
    dem::Workspace ws;
    dem::resize_state(s, 2);
    const double r2 = 1.2e-3;
    dem::set_particle(m, s, 0, 0, 0, kR, Vec3(0, 0, 0));
    dem::set_particle(m, s, 1, 1, 0, r2, Vec3(kR + r2 + h, 0, 0));
    dem::update_derived(s);
    const double v = 0.02;
    s.v.col(0) = Vec3(v, 0, 0);   // closing at 2v
    s.v.col(1) = Vec3(-v, 0, 0);
    dem::set_threads(ws, 1);
    dem::prepare(m, s, ws);
    const double re = kR * r2 / (kR + r2);
    const double m_eff = 1.0 / (1.0 / sphere_mass(kR, kPdms.density) + 1.0 / sphere_mass(r2, kPdms.density));
    const double c = std::min(6 * kPi * fx.fluid_viscosity * re * re / std::max(h, fx.lubrication_min_gap), 0.5 * m_eff / m.dt);
    const double lub = h < fx.lubrication_max_gap ? c * (2 * v) : 0.0;
    const double stokes0 = 6 * kPi * fx.fluid_viscosity * kR * v;
    // grain 0 moves in +x towards grain 1: both forces push it back (-x)
    EXPECT_NEAR(s.force(0, 0), -lub - stokes0, 1e-12 + 1e-9 * lub) << "h = " << h;
    EXPECT_NEAR(s.force(0, 0) + s.force(0, 1), -stokes0 - 6 * kPi * fx.fluid_viscosity * r2 * (-v), 1e-12) << "h = " << h;
  }
}

// PDMS grains in a liquid of viscosity eta [Pa s] with lubrication between min_gap and max_gap [m],
// at the half-scale step 1.2e-5 s.
dem::Model lubricated_model(double eta, double min_gap, double max_gap) {
  dem::Model m = make_model({kPdms}, {0.5, 0.5, 0.0}, 1.2e-5, 0.5e-3);
  m.effects.fluid_viscosity = eta;
  m.effects.lubrication_min_gap = min_gap;
  m.effects.lubrication_max_gap = max_gap;
  m.validate();
  return m;
}

// The lubrication coefficient is capped at m*/(2 dt): two grains meeting head-on in a viscous liquid stay
// finite and lose energy, where the uncapped dashpot (c dt / m* > 2) would blow up.
TEST(FluidDrag, StiffLubricationStaysStable) {
  dem::Model m = lubricated_model(2.0, 1e-6, 2e-4);
  dem::State s;
  dem::Workspace ws;
  dem::resize_state(s, 2);
  dem::set_particle(m, s, 0, 0, 0, kR, Vec3(0, 0, 0));
  dem::set_particle(m, s, 1, 1, 0, kR, Vec3(2 * kR + 1.5e-4, 0, 0));
  dem::update_derived(s);
  s.v.col(0) = Vec3(0.01, 0, 0);
  s.v.col(1) = Vec3(-0.01, 0, 0);
  dem::set_threads(ws, 1);
  dem::prepare(m, s, ws);
  const double e0 = s.v.col(0).squaredNorm() + s.v.col(1).squaredNorm();
  dem::run(m, s, ws, 2000);
  const double e1 = s.v.col(0).squaredNorm() + s.v.col(1).squaredNorm();
  EXPECT_TRUE(std::isfinite(e1));
  EXPECT_LT(e1, e0);
}

// A grain has up to 12 lubricated neighbours in a dense packing, and their dashpots add on it, so the
// per-pair cap m*/(2 dt) must also hold a crowd stable. An FCC cluster with 12 neighbours per inner
// grain at a 10 um gap, in a liquid viscous enough that every pair sits at its cap, moving along x with
// the sign of its x layer (8 of the 12 neighbours move against each grain), only ever loses kinetic
// energy. (With the cap 100 times higher the energy grows 4e7-fold in the first 10 steps.)
TEST(FluidDrag, LubricatedClusterOnlyLosesEnergy) {
  dem::Model m = lubricated_model(1.0, 1e-5, 1e-4);
  const int n = 4;                                   // 4 x 4 x 4 FCC cells, 256 grains
  const double a = std::sqrt(2.0) * (2 * kR + 1e-5);  // nearest neighbours 2R + 10 um apart
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  dem::State s;
  dem::Workspace ws;
  dem::resize_state(s, 4 * n * n * n);
  int id = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis) {
          dem::set_particle(m, s, id, id, 0, kR, Vec3((i + b[0]) * a, (j + b[1]) * a, (k + b[2]) * a));
          ++id;
        }
  dem::update_derived(s);
  for (int p = 0; p < id; ++p) {
    const Vec3 x = s.x.col(p);
    const int parity = static_cast<int>(std::lround(2 * x.x() / a)) % 2;  // 8 of 12 neighbours opposite
    s.v.col(p) = Vec3(parity ? 1e-4 : -1e-4, 0, 0);
  }
  dem::set_threads(ws, 1);
  dem::prepare(m, s, ws);
  auto kinetic = [&] {
    double e = 0;
    for (int p = 0; p < id; ++p) e += 0.5 * s.mass[p] * s.v.col(p).squaredNorm();
    return e;
  };
  const double e0 = kinetic();
  double last = e0;
  for (int chunk = 0; chunk < 50; ++chunk) {
    dem::run(m, s, ws, 10);
    const double e = kinetic();
    ASSERT_TRUE(std::isfinite(e)) << "chunk " << chunk;
    ASSERT_LE(e, last * (1 + 1e-9)) << "kinetic energy grew in chunk " << chunk << " (" << e / e0 << " of the start)";
    last = e;
  }
  EXPECT_LT(last, 0.5 * e0);
}

TEST(Adhesion, SjkrForceOfALens) {
  dem::EffectsSpec fx;
  fx.cohesion_energy_density = 2e4;   // [J/m^3]
  dem::Model m = make_model({kPdms}, {0.5, 0.5, 0.0}, 1e-6, 0.5e-3);
  m.effects = fx;
  m.validate();
  dem::Model dry = m;
  dry.effects = {};
  const double delta = 0.02 * kR;
  dem::State s, d;
  dem::Workspace ws, wd;
  for (dem::State* st : {&s, &d}) {
    dem::resize_state(*st, 2);
    dem::set_particle(m, *st, 0, 0, 0, kR, Vec3(0, 0, 0));
    dem::set_particle(m, *st, 1, 1, 0, kR, Vec3(2 * kR - delta, 0, 0));
    dem::update_derived(*st);
  }
  dem::set_threads(ws, 1);
  dem::set_threads(wd, 1);
  dem::prepare(m, s, ws);
  dem::prepare(dry, d, wd);
  // equal spheres at distance r: the contact disk has radius^2 = R^2 - (r/2)^2
  const double r = 2 * kR - delta;
  const double area = kPi * (kR * kR - 0.25 * r * r);
  EXPECT_NEAR(s.force(0, 0) - d.force(0, 0), fx.cohesion_energy_density * area, 1e-9 * fx.cohesion_energy_density * area);
  EXPECT_LT(d.force(0, 0), 0.0) << "dry: grain 0 is pushed away from grain 1 (-x); adhesion pulls it back (+x)";
}

// A grain on a floor comes to rest where K delta^1.5 - k pi (R^2 - (R - delta)^2) = m g.
TEST(Adhesion, StaticOverlapOnAFloor) {
  dem::EffectsSpec fx;
  fx.cohesion_energy_density = 2e4;
  SpherePlaneCase c;
  const dem::Material wall = rigid_wall_for(kPdms);
  setup_sphere_plane(c, kPdms, wall, {0.5, 0.3, 0.0}, kR, 1e-6, 0.5e-3, Vec3::Zero(), Vec3::Zero(), -1e-6);
  c.model.gravity = Vec3(0, 0, -kG);
  c.model.effects = fx;
  dem::set_threads(c.ws, 1);
  dem::prepare(c.model, c.state, c.ws);
  dem::run(c.model, c.state, c.ws, 200000);
  const double k_h = 4.0 / 3.0 * y_star(kPdms, wall) * std::sqrt(kR), w = sphere_mass(kR, kPdms.density) * kG;
  double d = std::pow(w / k_h, 2.0 / 3.0);
  for (int it = 0; it < 50; ++it) {   // Newton on f(d) = K d^1.5 - k pi (2 R d - d^2) - w
    const double f = k_h * std::pow(d, 1.5) - fx.cohesion_energy_density * kPi * (2 * kR * d - d * d) - w;
    const double df = 1.5 * k_h * std::sqrt(d) - fx.cohesion_energy_density * kPi * (2 * kR - 2 * d);
    d -= f / df;
  }
  const double dry = std::pow(w / k_h, 2.0 / 3.0);
  ASSERT_GT(d, 1.5 * dry) << "the case must be adhesion-dominated to test anything";
  EXPECT_NEAR(plane_overlap(c.state), d, 1e-3 * d);
}

// A grain pressed on a floor by a dead load F creeps as a standard linear solid.
TEST(ViscoelasticCreep, SettlementUnderADeadLoadFollowsTheStandardLinearSolid) {
  dem::EffectsSpec fx;
  fx.creep_fraction = 0.4;
  fx.creep_time = 0.01;
  const dem::Material wall = rigid_wall_for(kPdms);
  const double k_h = 4.0 / 3.0 * y_star(kPdms, wall) * std::sqrt(kR);
  const double f = 0.05;                              // dead load, >> the grain's weight (no gravity)
  const double u0 = f / k_h;
  SpherePlaneCase c;
  setup_sphere_plane(c, kPdms, wall, {0.5, 0.2, 0.0}, kR, 1e-6, 0.5e-3, Vec3::Zero(), Vec3::Zero(), -std::pow(u0, 2.0 / 3.0));
  c.model.effects = fx;
  c.state.external_force.col(0) = Vec3(0, 0, -f);
  dem::set_threads(c.ws, 1);
  dem::prepare(c.model, c.state, c.ws);
  const double rate = (1 - fx.creep_fraction) / fx.creep_time;
  const auto u_of = [&](double t) { return u0 + fx.creep_fraction * u0 / (1 - fx.creep_fraction) * (1 - std::exp(-rate * t)); };
  double t = 0;
  for (double t_next : {0.5 * fx.creep_time, 1.0 * fx.creep_time, 2.0 * fx.creep_time, 6.0 * fx.creep_time}) {
    const long n = std::lround((t_next - t) / c.model.dt);
    dem::run(c.model, c.state, c.ws, n / 2);
    dem::invalidate_lists(c.state);   // the history must survive a list rebuild
    dem::run(c.model, c.state, c.ws, n - n / 2);
    t = t_next;
    const double u = std::pow(plane_overlap(c.state), 1.5);
    EXPECT_NEAR(u, u_of(t), 3e-3 * u_of(t)) << "t = " << t;
  }
  // relaxed: u -> F / (K (1 - c)), 1.67x the instantaneous value
  EXPECT_GT(std::pow(plane_overlap(c.state), 1.5), 1.6 * u0);
}

// A crept contact carries at most mu |F_n| of the normal force it actually carries, not of the
// instantaneous Hertz force: a grain pressed on a floor by a dead load creeps for 3 tau, then a
// sideways push 4 mu F (more than the 7/2 mu F a rolling sphere can take) makes it slide. Restitution 1
// (no dashpots), so that the cap bounds the tangential force in stick as in slip: |F_t| <= mu |F_n| to
// 1e-12 at every step. With the cap on the un-crept force it was up to 1 / (1 - c) = 1.67 times that.
TEST(ViscoelasticCreep, ASlidingContactNeverExceedsCoulomb) {
  dem::EffectsSpec fx;
  fx.creep_fraction = 0.4;
  fx.creep_time = 0.01;
  const dem::Material wall = rigid_wall_for(kPdms);
  const double mu = 0.5;
  const double k_h = 4.0 / 3.0 * y_star(kPdms, wall) * std::sqrt(kR);
  const double f = 0.05;   // dead load [N] (no gravity)
  SpherePlaneCase c;
  setup_sphere_plane(c, kPdms, wall, {mu, 1.0, 0.0}, kR, 1e-6, 0.5e-3, Vec3::Zero(), Vec3::Zero(),
                     -std::pow(f / k_h, 2.0 / 3.0));
  c.model.effects = fx;
  c.state.external_force.col(0) = Vec3(0, 0, -f);
  dem::set_threads(c.ws, 1);
  dem::prepare(c.model, c.state, c.ws);
  dem::run(c.model, c.state, c.ws, std::lround(3 * fx.creep_time / c.model.dt));
  c.state.external_force.col(0) = Vec3(4 * mu * f, 0, -f);
  long slipping = 0;
  double worst = -1;
  for (int k = 0; k < 5000; ++k) {
    dem::step(c.model, c.state, c.ws);
    const Vec3 contact = c.state.force.col(0) - c.state.external_force.col(0);
    const double fn = contact.z(), ft = contact.head<2>().norm();
    ASSERT_GT(fn, 0.5 * f) << "the grain must stay pressed on the floor";
    worst = std::max(worst, ft / (mu * fn) - 1.0);
    if (ft > (1 - 1e-9) * mu * fn) ++slipping;
  }
  record("creep_sliding_excess_over_coulomb", worst);
  EXPECT_GT(slipping, 4000) << "the grain must slide";
  EXPECT_LE(worst, 1e-12) << "a crept contact carries more than mu |F_n|";
  EXPECT_GT(c.state.x(0, 0), 1e-5) << "the grain must have moved";
}

// Lubrication acts from the first step a pair comes within lubrication_max_gap, also when its gap was
// larger than the skin at the last list build: two grains 0.52 mm apart (skin 0.5 mm, range 0.1 mm)
// close at 2v, and no list is rebuilt before they are in range (each moves less than skin/2). At the
// first step in range the force on grain 0 is the Stokes drag plus 6 pi eta R*^2 v_n / h of the
// velocities the force pass saw (v at the half step, recovered from the kick).
TEST(FluidDrag, LubricationReachesPairsThatWereBeyondTheSkinAtTheLastBuild) {
  dem::EffectsSpec fx;
  fx.fluid_viscosity = 0.05;
  fx.lubrication_max_gap = 1e-4;
  fx.lubrication_min_gap = 1e-5;
  const double skin = 0.5e-3, r2 = 1.2e-3, g0 = skin + 0.2 * fx.lubrication_max_gap, v = 0.05;
  dem::Model m = make_model({kPdms}, {0.5, 0.5, 0.0}, 1e-6, skin);
  m.effects = fx;
  m.validate();
  dem::State s;
  dem::Workspace ws;
  dem::resize_state(s, 2);
  dem::set_particle(m, s, 0, 0, 0, kR, Vec3(0, 0, 0));
  dem::set_particle(m, s, 1, 1, 0, r2, Vec3(kR + r2 + g0, 0, 0));
  dem::update_derived(s);
  s.v.col(0) = Vec3(v, 0, 0);
  s.v.col(1) = Vec3(-v, 0, 0);
  dem::set_threads(ws, 1);
  dem::prepare(m, s, ws);
  const std::int64_t builds = s.neighbor_builds;
  const double re = kR * r2 / (kR + r2), m0 = sphere_mass(kR, kPdms.density), m1 = sphere_mass(r2, kPdms.density);
  bool in_range = false;
  for (int k = 0; k < 20000 && !in_range; ++k) {
    dem::step(m, s, ws);
    const double h = s.x(0, 1) - s.x(0, 0) - kR - r2;
    const double vh0 = s.v(0, 0) - 0.5 * m.dt * s.force(0, 0) / m0;   // the velocities of the force pass
    const double vh1 = s.v(0, 1) - 0.5 * m.dt * s.force(0, 1) / m1;
    const double stokes0 = -6 * kPi * fx.fluid_viscosity * kR * vh0;
    if (h >= fx.lubrication_max_gap) {
      ASSERT_NEAR(s.force(0, 0), stokes0, 1e-15) << "lubrication beyond its range, h = " << h;
      continue;
    }
    in_range = true;
    const double c = 6 * kPi * fx.fluid_viscosity * re * re / std::max(h, fx.lubrication_min_gap);
    const double lub = -c * (vh0 - vh1);   // on grain 0, along +x; the grains close, so it pushes 0 back
    ASSERT_LT(lub, 0.0);
    EXPECT_NEAR(s.force(0, 0), stokes0 + lub, 1e-9 * std::fabs(lub)) << "first step in range, h = " << h;
  }
  ASSERT_TRUE(in_range) << "the grains never came within lubrication range";
  EXPECT_EQ(s.neighbor_builds, builds) << "the case must enter the range before a list rebuild";
}

// A grain dropped off-centre on a grain resting on the floor: impact, sliding off, rest.
void two_grain_drop(const dem::EffectsSpec& fx, dem::Model& m, dem::State& s, dem::Workspace& ws) {
  m = make_model({kPdms, rigid_wall_for(kPdms)}, {0.5, 0.5, 0.0}, 1e-6, 0.5e-3);
  m.walls.push_back({"bottom", Vec3(0, 0, 1), 0.0, 1});
  m.gravity = Vec3(0, 0, -kG);
  m.effects = fx;
  m.validate();
  dem::resize_state(s, 2);
  dem::set_particle(m, s, 0, 0, 0, kR, Vec3(0, 0, kR));
  dem::set_particle(m, s, 1, 1, 0, kR, Vec3(0.6 * kR, 0, 3.2 * kR));   // off-centre: it slides off
  dem::update_derived(s);
  s.v.col(1) = Vec3(0, 0, -0.05);
  dem::set_threads(ws, 1);
  dem::prepare(m, s, ws);
}

// Effects off (the defaults, and a set parameter of an effect that stays off) is the dry law bit for
// bit, through the two-grain drop's impact, sliding and rest.
TEST(Effects, AllOffIsTheDryLawBitForBit) {
  dem::EffectsSpec fx;
  fx.creep_time = 3.0;   // a non-default value of a parameter whose effect is off
  ASSERT_FALSE(fx.any());
  dem::Model ma, mb;
  dem::State a, b;
  dem::Workspace wa, wb;
  two_grain_drop({}, ma, a, wa);
  two_grain_drop(fx, mb, b, wb);
  dem::run(ma, a, wa, 100000);
  dem::run(mb, b, wb, 100000);
  EXPECT_GT(a.x(0, 1), 0.8 * kR) << "the upper grain must have been pushed aside by the contact";
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.omega, b.omega);
}

// The effects path (a separate compilation of the force pass) evaluates every contact as the dry path
// does: with a creep too slow to act (tau = 1e9 s), a grain dropped on a grain resting on a floor moves
// as in the dry run, through impact, sliding and rest, to 1e-12 m.
TEST(Effects, EffectsPathWithANegligibleEffectFollowsTheDryLaw) {
  dem::EffectsSpec slow;
  slow.creep_fraction = 0.5;
  slow.creep_time = 1e9;
  dem::Model ma, mb;
  dem::State a, b;
  dem::Workspace wa, wb;
  two_grain_drop({}, ma, a, wa);
  two_grain_drop(slow, mb, b, wb);
  ASSERT_TRUE(mb.effects.any());
  dem::run(ma, a, wa, 100000);
  dem::run(mb, b, wb, 100000);
  EXPECT_GT(a.x(0, 1), 0.8 * kR) << "the upper grain must have been pushed aside by the contact";
  EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((a.omega - b.omega).cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace demlab::test::phys
