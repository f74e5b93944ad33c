// Neighbour lists: the Verlet list holds exactly the pairs a brute-force search finds within
// R_i + R_j + skin, and contact history survives rebuilds.
#include "core/neighbor/neighbor.hpp"

#include <set>

#include <gtest/gtest.h>

#include "core/packing.hpp"
#include "core/random.hpp"
#include "core/step.hpp"
#include "support/test_model.hpp"

namespace demlab::dem {
namespace {

TEST(VerletList, MatchesBruteForce) {
  Model m = test::make_model({{"g", 1e7, 0.3, 1000}}, {0.3, 0.5, 0}, 1e-5, 0.7e-3);
  State s;
  resize_state(s, 800);
  Rng rng(3);
  for (int i = 0; i < s.n; ++i)
    set_particle(m, s, i, i + 1, 0, rng.uniform(0.5e-3, 2e-3),
                 Vec3(rng.uniform(0, 0.04), rng.uniform(0, 0.02), rng.uniform(0, 0.03)));
  update_derived(s);
  Workspace ws;
  build_lists(m, s, ws);
  std::set<std::pair<int, int>> listed, expected;
  for (int i = 0; i < s.n; ++i) {
    for (int k = s.pairs.row[i]; k < s.pairs.row[i + 1]; ++k) {
      EXPECT_GT(s.pairs.col[k], i);
      if (k > s.pairs.row[i]) {
        EXPECT_GT(s.pairs.col[k], s.pairs.col[k - 1]) << "row not ascending";
      }
      listed.insert({i, s.pairs.col[k]});
    }
    for (int j = i + 1; j < s.n; ++j) {
      const double cut = s.radius[i] + s.radius[j] + m.skin;
      if ((s.x.col(i) - s.x.col(j)).squaredNorm() < cut * cut) expected.insert({i, j});
    }
  }
  EXPECT_EQ(listed, expected);
}

TEST(VerletList, HistorySurvivesRebuild) {
  // two grains pressed together and sheared: a forced rebuild must not change the trajectory
  Model m = test::make_model({{"g", 1e7, 0.3, 1000}}, {0.5, 0.5, 0}, 1e-6, 1e-3);
  auto setup = [&](State& s) {
    resize_state(s, 2);
    set_particle(m, s, 0, 1, 0, 1e-3, Vec3(0, 0, 0));
    set_particle(m, s, 1, 2, 0, 1e-3, Vec3(1.99e-3, 0, 0));
    update_derived(s);
    s.v.col(1) = Vec3(0, 0.02, 0);
    // pressed together so the contact lasts and its tangential spring loads
    s.external_force.col(0) = Vec3(5e-3, 0, 0);
    s.external_force.col(1) = Vec3(-5e-3, 0, 0);
  };
  State a, b;
  Workspace wa, wb;
  setup(a);
  setup(b);
  prepare(m, a, wa);
  prepare(m, b, wb);
  for (int k = 0; k < 400; ++k) {
    step(m, a, wa);
    if (k % 50 == 0) build_lists(m, b, wb);  // rebuild before the force evaluation of the next step
    step(m, b, wb);
  }
  ASSERT_NE(a.pairs.shear[1], 0.0) << "the test needs a loaded tangential spring";
  EXPECT_EQ(a.pairs.shear, b.pairs.shear);
  EXPECT_EQ((a.x - b.x).cwiseAbs().maxCoeff(), 0.0);
}

TEST(VerletList, RebuildTriggersWithinHalfASkin) {
  Model m = test::make_model({{"g", 1e7, 0.3, 1000}}, {0.3, 0.5, 0}, 1e-5, 1e-3);
  State s;
  resize_state(s, 1);
  set_particle(m, s, 0, 1, 0, 1e-3, Vec3(0, 0, 0));
  update_derived(s);
  Workspace ws;
  build_lists(m, s, ws);
  s.x(0, 0) = 0.49e-3;
  EXPECT_FALSE(lists_need_rebuild(m, s));
  s.x(0, 0) = 0.51e-3;
  EXPECT_TRUE(lists_need_rebuild(m, s));
}

}  // namespace
}  // namespace demlab::dem

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "util/errors.hpp"

namespace demlab::dem {
namespace {

TEST(LiggghtsDump, MalformedAtomCountIsNamedWithFileAndLine) {
  Model m = test::make_model({{"g", 1e7, 0.3, 1000}}, {0.3, 0.5, 0}, 1e-5, 1e-3);
  const auto path = std::filesystem::temp_directory_path() / ("demlab_bad_dump_" + std::to_string(::getpid()));
  std::ofstream(path) << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\nmany\nITEM: ATOMS id type radius x y z\n";
  State s;
  try {
    import_liggghts_dump(m, s, path.string(), {0});
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path.string() + ":4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("number of atoms"), std::string::npos) << msg;
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace demlab::dem
