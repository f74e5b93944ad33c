// "Nothing is allocated inside step() once the buffers have grown to the run's size" (core/step.hpp):
// every heap allocation of this executable is counted (global operator new), and a settled bed of
// LIGGGHTS's (3,121 grains, five walls, gravity) is stepped after a warm-up that lets the lists grow.
// The steps counted include 20 neighbour-list builds (forced, as a moving bed would need them), each
// listing more than the last, and run on one and two threads,
// dry and with the effects that add per-contact history (drag with lubrication, viscoelastic creep).
// Its own executable: replacing operator new would count every other test's allocations too.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "benchmarks/beds.hpp"
#include "core/step.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace demlab::dem {
namespace {

struct Case {
  int threads;
  bool effects;
};

class NoAllocation : public ::testing::TestWithParam<Case> {};

TEST_P(NoAllocation, StepsAllocateNothingOnceTheBuffersHaveGrown) {
  const Case c = GetParam();
  const cli::Bed bed = cli::pick_bed(3121);
  Model m = cli::bench_model(bed.width, 0.02);
  if (c.effects) {
    m.effects.fluid_viscosity = 0.5;   // Stokes drag and lubrication at close approach
    m.effects.creep_fraction = 0.3;    // a relaxing history on every contact
    m.validate();
  }
  State s;
  cli::make_bed(m, s, bed);
  Workspace ws;
  set_threads(ws, c.threads);
  prepare(m, s, ws);
  // warm-up: the lists, their second buffers and their history grow to the bed's size over a few
  // builds (a list build is forced every 50 steps; the settled bed alone rebuilds about once in 6,000)
  for (int k = 0; k < 8; ++k) {
    run(m, s, ws, 50);
    invalidate_lists(s);
  }
  const std::int64_t builds = s.neighbor_builds;
  const double pairs0 = s.pairs.size();
  const long before = g_allocations.load();
  // the counted builds list more every time, as a bed compacting under a footing does: the skin grows
  // by 0.5 % a build (pairs and wall candidates grow by a few %)
  const double skin0 = m.skin;
  for (int k = 0; k < 20; ++k) {
    m.skin = skin0 * (1.0 + 0.005 * (k + 1));
    run(m, s, ws, 50);
    invalidate_lists(s);
  }
  run(m, s, ws, 500);   // and 500 steps as the bed creeps
  const long allocations = g_allocations.load() - before;
  const int pairs_grew_percent = static_cast<int>(100.0 * (static_cast<double>(s.pairs.size()) / pairs0 - 1.0));
  const std::int64_t rebuilt = s.neighbor_builds - builds;
  std::printf("%d thread(s), effects %s: %ld allocations in 1,500 steps with %lld list builds, the pair list %d %% longer\n", c.threads,
              c.effects ? "on" : "off", allocations, static_cast<long long>(rebuilt), pairs_grew_percent);
  EXPECT_GT(pairs_grew_percent, 0) << "the lists grew while counted";
  EXPECT_GE(rebuilt, 20) << "the counted steps include list builds, the steps that could allocate";
  EXPECT_EQ(allocations, 0);
}

INSTANTIATE_TEST_SUITE_P(Beds, NoAllocation, ::testing::Values(Case{1, false}, Case{2, false}, Case{1, true}, Case{2, true}),
                         [](const auto& info) {
                           return std::to_string(info.param.threads) + "Threads" + (info.param.effects ? "WithEffects" : "Dry");
                         });

}  // namespace
}  // namespace demlab::dem
