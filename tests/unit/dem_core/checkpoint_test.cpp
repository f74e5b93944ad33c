// Checkpoint and restart: a restarted run continues bitwise identically (LIGGGHTS does not achieve
// this: its granular restarts drift by mm, docs/reference/ecosystem.md), and bad files are refused.
#include "core/checkpoint.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/packing.hpp"
#include "core/step.hpp"
#include "support/test_model.hpp"
#include "util/errors.hpp"

namespace demlab::dem {
namespace {

// A small box of falling, colliding grains with friction, rolling resistance and a servo foundation:
// every kind of history (pairs, walls, foundation, EPSD2 springs) is exercised.
struct Case {
  Model m;
  State s;
  Workspace ws;
  explicit Case(RollingModelKind rolling) {
    m = test::make_model({{"g", 5e6, 0.4, 1000}, {"w", 2e11, 0.3, 7800}}, {0.5, 0.6, 0.2}, 2e-5, 1e-3);
    m.gravity = Vec3(0, 0, -9.81);
    m.rolling = rolling;
    const int w = 1;
    m.walls = {{"bottom", Vec3(0, 0, 1), 0, w}, {"left", Vec3(1, 0, 0), 0, w}, {"right", Vec3(-1, 0, 0), -0.03, w},
               {"front", Vec3(0, 1, 0), 0, w}, {"back", Vec3(0, -1, 0), -0.012, w}};
    m.box_hi = Vec3(0.03, 0.012, 0.2);
    LatticeSpec p;
    p.count = 240;
    p.d_min = 2.8e-3;
    p.d_max = 3.2e-3;
    p.width = 0.03;
    p.thickness = 0.012;
    p.spacing_x = 3.5e-3;
    p.seed = 7;
    generate_lattice(m, s, p);
    m.foundation.enabled = true;
    m.foundation.x_center = 0.015;
    m.foundation.width = 0.01;
    m.foundation.y_min = 0;
    m.foundation.y_max = 0.012;
    m.foundation.height = 0.005;
    m.foundation.material = w;
    m.foundation.control = FoundationControl::kServo;
    m.foundation.servo_gain = 0.05;
    m.foundation.servo_vmax = 0.02;
    double top = 0;
    for (int i = 0; i < s.n; ++i) top = std::max(top, s.x(2, i) + s.radius[i]);
    s.foundation.z = top + 1e-3;
    s.foundation.target_force = 0.5;
    m.validate();
    prepare(m, s, ws);
  }
};

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("demlab_ckpt_") + name + "_" +
                                                   std::to_string(::getpid()))).string();
}

class RestartTest : public ::testing::TestWithParam<RollingModelKind> {};

TEST_P(RestartTest, RestartedRunIsBitwiseTheUninterruptedRun) {
  Case a(GetParam());
  run(a.m, a.s, a.ws, 3000);
  const std::string path = temp_path("restart");
  write_checkpoint(a.m, a.s, path);
  run(a.m, a.s, a.ws, 3000);  // uninterrupted
  ASSERT_GT(a.s.neighbor_builds, 2) << "the test must cross neighbour rebuilds";

  Case b(GetParam());  // same model, fresh process-like state
  read_checkpoint(b.m, b.s, path);
  resume(b.m, b.s, b.ws);
  run(b.m, b.s, b.ws, 3000);
  std::remove(path.c_str());
  EXPECT_EQ(state_hash(a.s), state_hash(b.s));
  EXPECT_EQ(a.s.step, b.s.step);
  EXPECT_EQ((a.s.x - b.s.x).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(a.s.foundation.z, b.s.foundation.z);
  test::expect_no_warnings(a.s);
}

INSTANTIATE_TEST_SUITE_P(AllRollingModels, RestartTest,
                         ::testing::Values(RollingModelKind::kNone, RollingModelKind::kCdt, RollingModelKind::kEpsd2));

TEST(Checkpoint, TruncatedFileIsRefusedAndNamed) {
  Case a(RollingModelKind::kNone);
  const std::string path = temp_path("trunc");
  write_checkpoint(a.m, a.s, path);
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  State t;
  try {
    read_checkpoint(a.m, t, path);
    FAIL() << "truncated checkpoint accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Checkpoint, FlippedByteIsDetected) {
  Case a(RollingModelKind::kNone);
  const std::string path = temp_path("flip");
  write_checkpoint(a.m, a.s, path);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x5a');
  }
  State t;
  EXPECT_THROW(read_checkpoint(a.m, t, path), InputError);
  std::remove(path.c_str());
}

TEST(Checkpoint, OtherModelIsRefused) {
  Case a(RollingModelKind::kNone);
  const std::string path = temp_path("model");
  write_checkpoint(a.m, a.s, path);
  Case b(RollingModelKind::kCdt);
  State t;
  try {
    read_checkpoint(b.m, t, path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("different model"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

// The minimum lubrication gap counts in the fingerprint only while drag is on, so a dry run's checkpoint
// does not depend on its default (1e-5 m until 2026-12-16, now 4e-5 m).
TEST(Checkpoint, FingerprintIgnoresTheLubricationGapOfADryModel) {
  Case a(RollingModelKind::kNone);
  Model b = a.m;
  a.m.effects.lubrication_min_gap = 1e-5;
  b.effects.lubrication_min_gap = 4e-5;
  EXPECT_EQ(model_fingerprint(a.m), model_fingerprint(b));
  // pinned: checkpoints written by earlier builds of the same physics version (core/physics.hpp) stay
  // readable only while this holds; a new physics version changes it on purpose
  EXPECT_EQ(model_fingerprint(a.m), 15283138910862968002ull);
  b.effects.creep_time *= 2;   // other parameters count as before, on or off
  EXPECT_NE(model_fingerprint(a.m), model_fingerprint(b));
  Model c = a.m, d = a.m;
  c.effects.fluid_viscosity = d.effects.fluid_viscosity = 0.5;
  d.effects.lubrication_min_gap = 4e-5;
  EXPECT_NE(model_fingerprint(c), model_fingerprint(d));
  EXPECT_NE(model_fingerprint(a.m), model_fingerprint(c));
}

TEST(Checkpoint, MissingFileIsNamed) {
  Case a(RollingModelKind::kNone);
  State t;
  try {
    read_checkpoint(a.m, t, "/nonexistent/ck.bin");
    FAIL() << "a missing checkpoint was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ck.bin"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace demlab::dem
