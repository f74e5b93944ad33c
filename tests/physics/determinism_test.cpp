// Determinism across runs and thread counts (Box2D's determinism test): a 2,000-grain settling run
// hashed (FNV-1a over the bytes of x, v, omega) at checkpoints. The step loop writes one output slot
// per pair and sums per particle in a fixed order (step.hpp, stage 4), so the result must not depend
// on the OpenMP thread count or on scheduling.
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

// Random draws go through braced initialisers (Vec3{...}) so their order is defined by the language
// (function-argument order is not), and the set-up is the same with any compiler.

#include <gtest/gtest.h>
#include <omp.h>

#include "support/physics_cases.hpp"

namespace demlab::test::phys {
namespace {

// The project's grain (PDMS, contact-model.md) in a box of rigid walls, gravity on, friction, damping
// and rolling resistance (CDT, and EPSD2 whose spring history is carried through list rebuilds):
// every stage of the pipeline (lists with history carry-over, pair
// forces, gather, walls) is exercised. dt = 0.2 T_R(R_min) as in the project runs.
constexpr int kGrains = 2000;
// 4000 steps = 0.047 s: the lattice collapses onto the bottom, ~95 list rebuilds, ~4400 listed pairs.
// Kept short because the 2-thread runs pay ~12 OpenMP fork/joins per step, which on a loaded 2-core
// machine costs far more than the work (8000 steps took 90 s there, 4 s unloaded).
constexpr long kSteps = 4000;
constexpr long kCheckEvery = 500;

std::vector<std::uint64_t> settling_hashes(dem::RollingModelKind rolling, int threads) {
  const dem::Material pdms{"pdms", 21.97e6, 0.495, 970.0};
  const dem::Material wall{"wall", 2.1e11, 0.3, 0.0};
  const double r_min = 1.5e-3, r_max = 1.9e-3, spacing = 4.0e-3;
  dem::Model m = make_model({pdms, wall}, {0.5, 0.6, 0.1}, 0.2 * dem::rayleigh_time(r_min, pdms), 0.4e-3);
  m.gravity = Vec3(0, 0, -9.81);
  m.rolling = rolling;
  const int nx = 12, ny = 12;
  const double lx = nx * spacing, ly = ny * spacing;
  m.walls = {{"bottom", Vec3(0, 0, 1), 0.0, 1}, {"left", Vec3(1, 0, 0), 0.0, 1},
             {"right", Vec3(-1, 0, 0), -lx, 1}, {"front", Vec3(0, 1, 0), 0.0, 1},
             {"back", Vec3(0, -1, 0), -ly, 1}};
  m.validate();
  dem::State s;
  dem::resize_state(s, kGrains);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> ur(r_min, r_max), uj(-0.2e-3, 0.2e-3), uv(-0.1, 0.1);
  for (int i = 0; i < kGrains; ++i) {
    const int ix = i % nx, iy = (i / nx) % ny, iz = i / (nx * ny);
    // layers 0.95 spacing apart: neighbours in a column start slightly overlapping or touching, so
    // contacts exist from the first step
    const Vec3 x{spacing * (ix + 0.5) + uj(rng), spacing * (iy + 0.5) + uj(rng), r_max + 0.95 * spacing * iz};
    dem::set_particle(m, s, i, i, 0, ur(rng), x);
  }
  dem::update_derived(s);
  for (int i = 0; i < kGrains; ++i) s.v.col(i) = Vec3{uv(rng), uv(rng), uv(rng)};

  dem::Workspace ws;
  dem::set_threads(ws, threads);
  // the comparison across thread counts means nothing if the runtime quietly gives fewer threads
  // (OMP_THREAD_LIMIT, OMP_DYNAMIC): a region must get the team asked for
  int team = 0;
#pragma omp parallel
  {
#pragma omp single
    team = omp_get_num_threads();
  }
  EXPECT_EQ(team, threads) << "OpenMP gave a team of " << team << " threads for " << threads;
  dem::prepare(m, s, ws);
  std::vector<std::uint64_t> h;
  for (long k = 1; k <= kSteps; ++k) {
    dem::step(m, s, ws);
    if (k % kCheckEvery == 0) h.push_back(state_hash(s));
  }
  std::printf("[Determinism %s] threads %d: %ld steps, %ld list builds, %d pairs listed, max overlap/R %.3f, "
              "final hash %016llx\n",
              dem::rolling_model_name(rolling), threads, static_cast<long>(s.step),
              static_cast<long>(s.neighbor_builds), s.pairs.size(),
              s.warnings.max_overlap_ratio, static_cast<unsigned long long>(h.back()));
  EXPECT_GT(s.neighbor_builds, 3) << "run too short to exercise list rebuilds";
  EXPECT_GT(s.warnings.max_overlap_ratio, 0.0) << "no contacts formed";
  expect_no_warnings(s);
  return h;
}

class Determinism : public ::testing::TestWithParam<dem::RollingModelKind> {};

TEST_P(Determinism, SettlingHashIsIdenticalAcrossRunsAndThreadCounts) {
  const auto a1 = settling_hashes(GetParam(), 1);
  const auto b1 = settling_hashes(GetParam(), 1);
  const auto a2 = settling_hashes(GetParam(), 2);
  const auto b2 = settling_hashes(GetParam(), 2);
  dem::Workspace reset;
  dem::set_threads(reset, 1);  // leave the global OpenMP setting as the other physics tests expect
  EXPECT_EQ(a1, b1) << "1 thread: two runs differ";
  EXPECT_EQ(a2, b2) << "2 threads: two runs differ";
  for (std::size_t k = 0; k < a1.size() && k < a2.size(); ++k)
    EXPECT_EQ(a1[k], a2[k]) << "1 vs 2 threads differ first at step " << (k + 1) * kCheckEvery;
}

// none: the dry law runs in SIMD lanes (hertz_mindlin_lanes.hpp); cdt, epsd2: the scalar law
INSTANTIATE_TEST_SUITE_P(RollingModels, Determinism,
                         ::testing::Values(dem::RollingModelKind::kNone, dem::RollingModelKind::kCdt,
                                           dem::RollingModelKind::kEpsd2),
                         [](const auto& info) { return std::string(dem::rolling_model_name(info.param)); });

}  // namespace
}  // namespace demlab::test::phys
