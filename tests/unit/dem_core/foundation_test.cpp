// The rigid foundation: box-sphere geometry, and both controls reaching static equilibrium with the
// bed (force balance: the grains carry the load plus the foundation's weight).
#include <gtest/gtest.h>

#include "core/hold.hpp"
#include "util/errors.hpp"
#include "core/measures.hpp"
#include "core/neighbor/neighbor.hpp"
#include "core/packing.hpp"
#include "core/step.hpp"
#include "support/test_model.hpp"

namespace demlab::dem {
namespace {

// lattice_top bounds the generated lattice from above by no more than a layer, whether the top layer is
// full, partial, square or staggered: it is what insertion_height must clear.
TEST(Lattice, TopBoundsTheGeneratedGrainsWithinALayer) {
  const Model m = test::make_model({{"g", 2e7, 0.45, 1000}, {"w", 2e11, 0.3, 7800}}, {0.5, 0.6, 0.0}, 1.2e-5, 8e-4);
  for (const int count : {1, 25, 41, 300, 1117}) {
    for (const double dmax : {3.2e-3, 4.1e-3}) {
      LatticeSpec p;
      p.count = count;
      p.d_min = 2.8e-3;
      p.d_max = dmax;
      p.width = 0.05;
      p.thickness = 0.02;
      p.spacing_x = std::max(3.5e-3, 1.1 * dmax);
      State s;
      generate_lattice(m, s, p);
      double top = 0;
      for (int i = 0; i < s.n; ++i) top = std::max(top, s.x(2, i) + s.radius[i]);
      const double bound = lattice_top(p);
      EXPECT_LE(top, bound + 1e-12) << count << " grains, d_max " << dmax;
      EXPECT_GT(top, bound - 1.2 * dmax) << count << " grains, d_max " << dmax;
    }
  }
}

TEST(FoundationGeometry, DistanceAndNormalOutsideAndInside) {
  FoundationSpec f;
  f.x_center = 0.0;
  f.width = 0.02;
  f.y_min = 0.0;
  f.y_max = 0.01;
  f.height = 0.005;
  Vec3 n;
  EXPECT_DOUBLE_EQ(foundation_distance(f, 0.1, Vec3(0.0, 0.005, 0.099), n), 0.001);  // under the base
  EXPECT_EQ(n, Vec3(0, 0, -1));
  EXPECT_NEAR(foundation_distance(f, 0.1, Vec3(0.013, 0.005, 0.102), n), 0.003, 1e-15);  // beside it
  EXPECT_EQ(n, Vec3(1, 0, 0));
  const double d = foundation_distance(f, 0.1, Vec3(0.011, 0.005, 0.099), n);  // below the corner edge
  EXPECT_NEAR(d, std::sqrt(2.0) * 1e-3, 1e-15);
  EXPECT_NEAR(n.x(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(n.z(), -std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(foundation_distance(f, 0.1, Vec3(0.0, 0.005, 0.1002), n), -0.0002, 1e-15);  // inside
  EXPECT_EQ(n, Vec3(0, 0, -1));
}

// A settled bed of 450 grains in a 4 cm x 1.2 cm box (settled once for the suite), foundation
// B = 1.6 cm on top.
class FoundationOnBed : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    bed_ = new FoundationOnBed::Bed;
    Bed& b = *bed_;
    Model& m = b.m;
    State& s = b.s;
    Workspace ws;
    m = test::make_model({{"g", 2e7, 0.45, 1000}, {"w", 2e11, 0.3, 7800}}, {0.5, 0.6, 0.0}, 1.2e-5, 8e-4);
    m.gravity = Vec3(0, 0, -9.81);
    m.walls = {{"bottom", Vec3(0, 0, 1), 0, 1}, {"left", Vec3(1, 0, 0), 0, 1}, {"right", Vec3(-1, 0, 0), -W, 1},
               {"front", Vec3(0, 1, 0), 0, 1}, {"back", Vec3(0, -1, 0), -T, 1}};
    m.box_hi = Vec3(W, T, 0.2);
    LatticeSpec p;
    p.count = 450;
    p.d_min = 2.9e-3;
    p.d_max = 3.1e-3;
    p.width = W;
    p.thickness = T;
    p.spacing_x = 3.3e-3;
    generate_lattice(m, s, p);
    SettleSpec ss;
    ss.v_rms_quiet = 1e-3;
    ss.chunk_steps = 1000;
    ss.max_chunks = 40;
    b.settled = settle(m, s, ws, ss).settled;
  }
  static void TearDownTestSuite() { delete bed_; }
  void SetUp() override {
    ASSERT_TRUE(bed_->settled);
    m = bed_->m;
    s = bed_->s;
  }
  void place(FoundationControl c, double mass, double target) {
    FoundationSpec& f = m.foundation;
    f.enabled = true;
    f.x_center = 0.5 * W;
    f.width = B;
    f.y_min = 5e-5;
    f.y_max = T - 5e-5;
    f.height = 0.005;
    f.material = 1;
    f.mass = mass;
    f.control = c;
    f.servo_gain = 0.5;  // [m/(s N)]: seats in ~20 ms; G K dt ~ 0.1 << 2, stable
    f.servo_vmax = 0.02;
    double top = 0;
    for (int i = 0; i < s.n; ++i)
      if (std::fabs(s.x(0, i) - f.x_center) < 0.5 * B + s.radius[i]) top = std::max(top, s.x(2, i) + s.radius[i]);
    s.foundation.z = top + 2e-4;
    s.foundation.target_force = target;
    m.validate();
    prepare(m, s, ws);
  }
  // The engine's hold rule at the load steps' defaults: quiet when the footing moves less than 1 um
  // in a 250-step chunk, measured from where it stands now.
  HoldSpec quiet_hold(int max_chunks) const {
    HoldSpec h;
    h.chunk_steps = 250;
    h.min_chunks = 3;
    h.max_chunks = max_chunks;
    h.tolerance = 1e-6;
    h.reference_z = s.foundation.z;
    return h;
  }
  // Mean upward grain force on the foundation over n steps.
  double mean_grain_force(long n) {
    double sum = 0;
    for (long k = 0; k < n; ++k) {
      step(m, s, ws);
      sum += s.foundation.grain_force.z();
    }
    return sum / n;
  }
  static constexpr double W = 0.04, T = 0.012, B = 0.016;
  struct Bed {
    Model m;
    State s;
    bool settled = false;
  };
  static Bed* bed_;
  Model m;
  State s;
  Workspace ws;
};

FoundationOnBed::Bed* FoundationOnBed::bed_ = nullptr;

TEST_F(FoundationOnBed, ServoHoldsTheTargetForce) {
  const double target = 0.2;  // [N] = 1 kPa on 1.6 x 1.2 cm, well below this small bed's capacity
  place(FoundationControl::kServo, 0.0, target);
  run(m, s, ws, 10000);
  const double f = mean_grain_force(2000);
  // servo: v = -G (F_t - F), so while the bed under the footing still creeps (~1 mm/s at 0.1 s) the
  // force lags by |v|/G ~ 0.002 N = 1 %: 2 % covers it; a servo that failed to act would be far off
  EXPECT_NEAR(f / target, 1.0, 0.02) << "foundation speed " << s.foundation.vz << " m/s";
  EXPECT_GT(s.foundation.base_force, 0.9 * target) << "the load must be carried by the base";
  test::expect_no_warnings(s);
}

TEST_F(FoundationOnBed, DeadLoadIsCarriedWithItsOwnWeight) {
  const double target = 0.1, mass = 0.005;  // 0.1 N load + 0.049 N weight
  place(FoundationControl::kDeadLoad, mass, target);
  run(m, s, ws, 10000);
  const double f = mean_grain_force(3000);
  // static balance of a rigid body: F_grains = F_target + m g; 1 % for the decaying oscillation
  EXPECT_NEAR(f / (target + mass * 9.81), 1.0, 0.01);
  EXPECT_LT(std::fabs(s.foundation.vz), 1e-3);
  test::expect_no_warnings(s);
}

// Settlement grows with the load between states of rest: a fixed number of steps would not do, since
// the bed under a fresh footing creeps for a long time (0.8 mm over 6,000 steps at 0.3 N), so each
// load is held by the engine's hold rule until the footing is quiet (1 um per 250-step chunk).
TEST_F(FoundationOnBed, MoreLoadMeansMoreSettlement) {
  place(FoundationControl::kServo, 0.0, 0.0);
  const HoldSpec h = quiet_hold(200);
  double z_before = s.foundation.z;
  for (const double target : {0.1, 0.2, 0.4}) {
    const HoldOutcome o = hold_load(m, s, ws, target, h);
    ASSERT_TRUE(o.converged) << target << " N: not at rest after " << o.chunks << " chunks, last move " << o.last_move << " m";
    EXPECT_NEAR(o.force_ratio, 1.0, 0.05) << target << " N";
    // ten times what a hold at rest may still move in a chunk
    EXPECT_GT(z_before - s.foundation.z, 10 * h.tolerance) << "doubling the load to " << target << " N must settle the footing further";
    z_before = s.foundation.z;
  }
}

// A loading rate is a ramp: the target rises linearly from the load held before to the new one over
// ramp_steps steps, and the footing's grain force follows it (servo control). Halfway through a
// 0.2 N ramp over 0.12 s the grains carry half the increment; a step change would carry all of it
// within a few ms (what the servo does at the ramp's end).
TEST_F(FoundationOnBed, RampRaisesTheLoadAtTheRateThenHolds) {
  place(FoundationControl::kServo, 0.0, 0.0);
  HoldSpec h = quiet_hold(200);
  ASSERT_TRUE(hold_load(m, s, ws, 0.1, h).converged);
  h.ramp_steps = 10000;   // 0.12 s
  double worst = 0;
  int ramp_chunks = 0;
  const auto follow = [&](int chunk, const HoldOutcome& o) {
    if (chunk != 0) return true;
    ++ramp_chunks;
    const double expected = 0.1 + 0.2 * static_cast<double>(o.ramp_steps) / static_cast<double>(h.ramp_steps);
    EXPECT_DOUBLE_EQ(s.foundation.target_force, expected) << "after " << o.ramp_steps << " steps";
    worst = std::max(worst, std::fabs(s.foundation.grain_force.z() - expected));
    return true;
  };
  const HoldOutcome o = hold_load(m, s, ws, 0.3, h, follow);
  EXPECT_EQ(o.ramp_steps, h.ramp_steps);
  EXPECT_EQ(ramp_chunks, h.ramp_steps / h.chunk_steps);
  EXPECT_EQ(o.steps, h.ramp_steps + o.chunks * h.chunk_steps);
  EXPECT_TRUE(o.converged) << "held to rest after the ramp";
  EXPECT_DOUBLE_EQ(s.foundation.target_force, 0.3);
  // the servo lags by |v|/G; the footing sinks at under 1 mm/s, so the lag is below 0.002 N: 0.01 N
  // (5 % of the increment) covers it, and half the increment (what a step change shows) does not
  EXPECT_LT(worst, 0.01) << "the grain force does not follow the ramp";
  test::expect_no_warnings(s);
}

}  // namespace
}  // namespace demlab::dem

namespace demlab::dem {
namespace {

// The hold rule (core/hold.hpp): converges once the footing is quiet, never before min_chunks, stops
// at the settlement limit, and the relative tolerance ends a creeping hold that the absolute one
// cannot (a footing moving 1.5 um per chunk for ever).
TEST_F(FoundationOnBed, HoldRuleConvergesStopsAndAdapts) {
  place(FoundationControl::kServo, 0.0, 0.0);
  const HoldSpec h = quiet_hold(80);
  const HoldOutcome a = hold_load(m, s, ws, 0.2, h);
  EXPECT_TRUE(a.converged);
  EXPECT_GE(a.chunks, 3);
  EXPECT_LT(a.last_move, 1e-6);
  EXPECT_NEAR(a.force_ratio, 1.0, 0.05);
  // the time course: the footing drops in its first chunk, by no more than the whole hold's drop
  // (the servo seats it in ~20 ms, 250 steps are a fraction of that), and is half-way down inside the hold
  const double whole = h.reference_z - s.foundation.z;   // the hold started at reference_z
  ASSERT_EQ(a.drop.size(), static_cast<std::size_t>(a.chunks)) << "one drop per chunk";
  EXPECT_DOUBLE_EQ(a.drop.back(), whole);
  EXPECT_EQ(a.first_move, a.drop.front());
  EXPECT_GT(a.first_move, 0.0);
  EXPECT_LT(a.first_move, whole);
  EXPECT_EQ(a.half_chunks, half_time_chunks(a.drop));
  EXPECT_GT(a.half_chunks, 0.0);
  // an impossible absolute tolerance never converges; the relative one does, after min_chunks
  HoldSpec strict = h;
  strict.tolerance = 1e-15;
  strict.max_chunks = 6;
  const HoldOutcome b = hold_load(m, s, ws, 0.3, strict);
  EXPECT_FALSE(b.converged);
  EXPECT_EQ(b.chunks, 6);
  HoldSpec rel = strict;
  rel.max_chunks = 40;
  rel.relative_tolerance = 0.05;
  const double z0 = s.foundation.z;
  const HoldOutcome c = hold_load(m, s, ws, 0.4, rel);
  EXPECT_TRUE(c.converged);
  EXPECT_LT(c.last_move, 0.05 * std::fabs(z0 - s.foundation.z) + 1e-18);
  // a settlement limit below the current drop stops the next hold at once
  HoldSpec stop = h;
  stop.stop_settlement = 1e-9;
  const HoldOutcome d = hold_load(m, s, ws, 0.4, stop);
  EXPECT_TRUE(d.stopped);
  EXPECT_EQ(d.chunks, 1);
  EXPECT_THROW(hold_load(m, s, ws, 0.4, HoldSpec{250, 5, 3, 1e-6, 0, 0, 0}), demlab::InputError);  // min > max
}

// The half-time of a hold's drop, interpolated within the chunk that crosses half the final drop.
TEST(HoldTimeCourse, HalfTimeInterpolatesTheFirstCrossing) {
  EXPECT_DOUBLE_EQ(half_time_chunks({1, 2, 3, 4}), 2.0);        // half = 2, reached at the end of chunk 2
  EXPECT_DOUBLE_EQ(half_time_chunks({4}), 0.5);                 // linear from 0 at the start
  EXPECT_DOUBLE_EQ(half_time_chunks({1, 1.5, 1.6, 2}), 1.0);    // half = 1, reached at the end of chunk 1
  EXPECT_NEAR(half_time_chunks({3, 1, 2}), 1.0 / 3.0, 1e-15);   // an overshoot: the first crossing counts
  EXPECT_DOUBLE_EQ(half_time_chunks({0.5, 0.5, 3.5, 4}), 2.5);  // 2 lies half-way from 0.5 to 3.5, in chunk 3
  EXPECT_EQ(half_time_chunks({}), 0.0);
  EXPECT_EQ(half_time_chunks({-1, -2}), 0.0);                   // the footing rose: no half-time
}

}  // namespace
}  // namespace demlab::dem
