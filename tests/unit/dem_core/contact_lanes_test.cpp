// The SIMD-lane law (hertz_mindlin_lanes.hpp) against the scalar laws it stands for
// (LiggghtsHertzMindlin::evaluate, and LiggghtsHertzMindlinCdt::evaluate with CDT rolling): every
// output bitwise equal, lane by lane.
#include "core/contact/hertz_mindlin_lanes.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <random>

#include "core/contact/contact_law.hpp"

namespace demlab::dem {
namespace {

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

struct Case {
  LaneGrain gi;
  LaneContacts c;
};

// Four random touching contacts of four grains: overlaps up to 5 % of R, speeds up to 0.5 m/s, spins up to
// 50 rad/s and histories up to 1e-4 m, so some lanes stick and others slip (checked below).
Case random_case(std::mt19937_64& rng, const PairParams& p) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  Case k;
  for (int l = 0; l < kLanes; ++l) {
    k.gi.r[l] = 1.7e-3 + 1e-4 * pos(rng);
    k.gi.m[l] = 2.0e-5 * (1.0 + 0.1 * pos(rng));
    k.gi.vx[l] = 0.5 * u(rng);
    k.gi.vy[l] = 0.5 * u(rng);
    k.gi.vz[l] = 0.5 * u(rng);
    k.gi.wx[l] = 50 * u(rng);
    k.gi.wy[l] = 50 * u(rng);
    k.gi.wz[l] = 50 * u(rng);
    const double rj = 1.7e-3 + 1e-4 * pos(rng);
    const double r = (k.gi.r[l] + rj) * (1.0 - 0.05 * pos(rng));
    double dx = u(rng), dy = u(rng), dz = u(rng);
    const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
    dx *= r / len;
    dy *= r / len;
    dz *= r / len;
    k.c.dx[l] = dx;
    k.c.dy[l] = dy;
    k.c.dz[l] = dz;
    k.c.r[l] = std::sqrt(dx * dx + dy * dy + dz * dz);
    k.c.rj[l] = rj;
    k.c.mj[l] = 2.0e-5 * (1.0 + 0.1 * pos(rng));
    k.c.vjx[l] = 0.5 * u(rng);
    k.c.vjy[l] = 0.5 * u(rng);
    k.c.vjz[l] = 0.5 * u(rng);
    k.c.wjx[l] = 50 * u(rng);
    k.c.wjy[l] = 50 * u(rng);
    k.c.wjz[l] = 50 * u(rng);
    k.c.y_eff[l] = p.y_eff;
    k.c.g_eff[l] = p.g_eff;
    k.c.beta[l] = p.beta;
    k.c.mu[l] = p.friction;
    k.c.ratio_t[l] = p.damping_ratio_t;
    k.c.mu_r[l] = p.rolling;
    k.c.xix[l] = 1e-4 * u(rng);
    k.c.xiy[l] = 1e-4 * u(rng);
    k.c.xiz[l] = 1e-4 * u(rng);
  }
  return k;
}

// Returns whether lane l slipped in the scalar law.
template <class Law = LiggghtsHertzMindlin>
bool expect_lane_matches(const Case& k, const LaneResult& o, int l, const PairParams& p, double dt, bool limit) {
  const LaneGrain& g = k.gi;
  const LaneContacts& c = k.c;
  const PairGeometry geo = sphere_sphere_geometry(
      V3(c.dx[l], c.dy[l], c.dz[l]), c.r[l], g.r[l], c.rj[l], effective_radius(g.r[l], c.rj[l]),
      effective_mass(g.m[l], c.mj[l]), V3(g.vx[l], g.vy[l], g.vz[l]), V3(c.vjx[l], c.vjy[l], c.vjz[l]),
      V3(g.wx[l], g.wy[l], g.wz[l]), V3(c.wjx[l], c.wjy[l], c.wjz[l]));
  double xi[3] = {c.xix[l], c.xiy[l], c.xiz[l]};
  LawOptions opt;
  opt.limit_force = limit;
  opt.shear_update = dt != 0.0;
  const ContactForce cf = Law::evaluate(p, geo, ContactHistory{xi, nullptr}, 1.2e-5, opt);
  EXPECT_EQ(bits(o.delta[l]), bits(geo.delta));
  EXPECT_EQ(bits(o.fx[l]), bits(cf.force.x));
  EXPECT_EQ(bits(o.fy[l]), bits(cf.force.y));
  EXPECT_EQ(bits(o.fz[l]), bits(cf.force.z));
  EXPECT_EQ(bits(o.tix[l]), bits(cf.torque_i.x));
  EXPECT_EQ(bits(o.tiy[l]), bits(cf.torque_i.y));
  EXPECT_EQ(bits(o.tiz[l]), bits(cf.torque_i.z));
  EXPECT_EQ(bits(o.tjx[l]), bits(cf.torque_j.x));
  EXPECT_EQ(bits(o.tjy[l]), bits(cf.torque_j.y));
  EXPECT_EQ(bits(o.tjz[l]), bits(cf.torque_j.z));
  EXPECT_EQ(bits(o.xix[l]), bits(xi[0]));
  EXPECT_EQ(bits(o.xiy[l]), bits(xi[1]));
  EXPECT_EQ(bits(o.xiz[l]), bits(xi[2]));
  const V3 s(xi[0], xi[1], xi[2]);
  const double kt = 8.0 * p.g_eff * std::sqrt(geo.r_eff * geo.delta);
  return kt * s.norm() >= p.friction * std::fabs(cf.fn) * (1.0 - 1e-12);
}

TEST(ContactLanes, EveryLaneIsBitwiseTheScalarLaw) {
  MaterialTable t;
  const int pdms = t.add({"pdms", 21.97e6, 0.495, 970.0});
  t.set_pair(pdms, pdms, {0.59, 0.6, 0.0});
  t.finalize();
  const PairParams& p = t.pair(pdms, pdms);
  std::mt19937_64 rng(36);
  int slipped = 0, stuck = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Case k = random_case(rng, p);
    const double dt = trial % 5 == 0 ? 0.0 : 1.2e-5;  // every fifth as in setup: history not integrated
    const bool limit = trial % 3 == 0;
    const LaneResult o = hertz_mindlin_lanes(k.gi, k.c, dt, limit);
    for (int l = 0; l < kLanes; ++l) (expect_lane_matches(k, o, l, p, dt, limit) ? slipped : stuck)++;
    if (testing::Test::HasFailure()) break;
  }
  EXPECT_GT(slipped, 500);  // both branches of the Coulomb select were exercised
  EXPECT_GT(stuck, 500);
}

// CDT rolling in the lanes: with and without relative spin (a lane whose two grains spin alike gets no
// rolling torque, as CdtRolling returns, while its neighbours' lanes divide by their spin).
TEST(ContactLanes, CdtRollingIsBitwiseTheScalarLaw) {
  MaterialTable t;
  const int pdms = t.add({"pdms", 21.97e6, 0.495, 970.0});
  t.set_pair(pdms, pdms, {0.59, 0.6, 0.15});
  t.finalize();
  const PairParams& p = t.pair(pdms, pdms);
  std::mt19937_64 rng(37);
  int slipped = 0, stuck = 0, spinless = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Case k = random_case(rng, p);
    if (trial % 7 == 0) {  // one lane without relative spin
      const int l = trial % kLanes;
      k.c.wjx[l] = k.gi.wx[l];
      k.c.wjy[l] = k.gi.wy[l];
      k.c.wjz[l] = k.gi.wz[l];
      ++spinless;
    }
    const double dt = trial % 5 == 0 ? 0.0 : 1.2e-5;
    const bool limit = trial % 3 == 0;
    const LaneResult o = hertz_mindlin_lanes<true>(k.gi, k.c, dt, limit);
    for (int l = 0; l < kLanes; ++l)
      (expect_lane_matches<LiggghtsHertzMindlinCdt>(k, o, l, p, dt, limit) ? slipped : stuck)++;
    if (testing::Test::HasFailure()) break;
  }
  EXPECT_GT(slipped, 500);
  EXPECT_GT(stuck, 500);
  EXPECT_GT(spinless, 250);
}

}  // namespace
}  // namespace demlab::dem
