// Force-chain analysis against cases with known answers: the stress of a sphere under diametral
// compression, a straight loaded column (one chain of all its grains), a zig-zag column beyond alpha
// (no chain), the strong network threshold, the bulb under a foundation and chain evolution.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/chains.hpp"

namespace {

using namespace demlab::ana;

// A vertical column of n touching spheres of radius R carrying F, the foundation on top, the floor below.
Frame column(int n, double R, double F, double dx = 0.0) {
  Frame f;
  f.n = n;
  for (int k = 0; k < n; ++k) {
    f.id.push_back(100 + k);
    f.radius.push_back(R);
    f.position.insert(f.position.end(), {(k % 2) * dx, 0.0, R + 2 * R * k});
  }
  auto contact = [&](int i, int j, double fz, double pz) {
    f.ci.push_back(i);
    f.cj.push_back(j);
    f.force.insert(f.force.end(), {0.0, 0.0, fz});
    f.point.insert(f.point.end(), {f.position[3 * i], 0.0, pz});
    f.normal_force.push_back(std::fabs(fz));
  };
  contact(0, -1, F, 0.0);  // floor pushes up on the bottom grain
  for (int k = 0; k + 1 < n; ++k) contact(k + 1, k, F, 2 * R * (k + 1));  // the lower grain pushes up on the upper
  contact(n - 1, -6, -F, 2 * R * n);  // the foundation pushes down on the top grain
  f.foundation_z = 2 * R * n;
  f.foundation_x_center = 0.0;
  return f;
}

TEST(ParticleStress, DiametralCompressionOfOneSphere) {
  const double R = 2e-3, F = 3.0;
  const Frame f = column(1, R, F);
  const auto s = particle_stress(f);
  // sigma_zz = (1/V) (F (-R) + (-F)(R)) = -2 F R / V, all else zero
  const double V = 4.0 / 3.0 * std::numbers::pi * R * R * R;
  EXPECT_NEAR(s[8], -2 * F * R / V, 1e-9 * F * R / V);
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(s[k], 0.0, 1e-12);
}

TEST(PetersChains, StraightColumnIsOneChainOfAllGrains) {
  const Frame f = column(7, 2e-3, 1.5);
  ChainOptions o;
  o.stress_filter = false;  // every grain carries the same stress: the filter (> mean) would drop all
  const ChainAnalysis a = analyze_chains(f, o);
  ASSERT_EQ(a.chains.size(), 1u);
  EXPECT_EQ(a.chains[0].members.size(), 7u);
  EXPECT_NEAR(a.mean_orientation_deg, 0.0, 1e-6);
  EXPECT_EQ(a.chains[0].branch_points, 0);
  EXPECT_NEAR(a.load_share, 1.0, 1e-12);  // its links are every grain-grain contact
  EXPECT_NEAR(a.bulb_depth, 2 * 2e-3 * 7, 1e-12);  // the whole column hangs from the foundation
  EXPECT_EQ(a.length_histogram[4], 1);    // 7 grains: bin 7 - 3
}

TEST(PetersChains, StressFilterKeepsOnlyGrainsAboveTheMean) {
  Frame f = column(7, 2e-3, 1.5);
  // double the load on the upper four grains' links: only they exceed the mean stress
  for (std::size_t c = 0; c < f.ci.size(); ++c) {
    const int i = f.ci[c];
    if (i >= 3 || f.cj[c] == -6) {
      f.force[3 * c + 2] *= (f.cj[c] == -6 || i >= 4) ? 2.0 : 1.0;
      f.normal_force[c] = std::fabs(f.force[3 * c + 2]);
    }
  }
  const ChainAnalysis a = analyze_chains(f, ChainOptions{});
  ASSERT_EQ(a.chains.size(), 1u);
  EXPECT_EQ(a.chains[0].members.size(), 3u);  // grains 4, 5, 6 carry 2F on both sides
}

TEST(PetersChains, ZigZagBeyondAlphaIsNoChain) {
  // grains offset sideways so the branch vectors are 60 degrees off the vertical load direction
  const double R = 2e-3;
  Frame f = column(5, R, 1.0, 2 * R * std::sin(std::numbers::pi / 3));
  for (int k = 0; k < f.n; ++k) f.position[3 * k + 2] = R + 2 * R * std::cos(std::numbers::pi / 3) * k;
  ChainOptions o;
  o.stress_filter = false;
  o.alpha_deg = 30;
  EXPECT_EQ(analyze_chains(f, o).chains.size(), 0u);
}

TEST(StrongNetwork, ContactsAboveTheMeanForce) {
  Frame f = column(5, 2e-3, 1.0);
  // grain-grain normal forces 1, 1, 1, 5: mean 2, one strong contact carrying 5/8
  f.normal_force[4] = 5.0;
  const ChainAnalysis a = analyze_chains(f, ChainOptions{});
  EXPECT_EQ(a.grain_contacts, 4);
  EXPECT_DOUBLE_EQ(a.mean_normal_force, 2.0);
  EXPECT_DOUBLE_EQ(a.strong_fraction, 0.25);
  EXPECT_DOUBLE_EQ(a.strong_load_share, 5.0 / 8.0);
}

TEST(ChainEvolution, CreatedBrokenPersisting) {
  const std::vector<std::vector<int>> prev = {{1, 2, 3, 4}, {10, 11, 12}, {20, 21, 22}};
  const std::vector<std::vector<int>> cur = {{1, 2, 3, 5}, {30, 31, 32}, {20, 21, 40, 41, 42}};
  const Evolution e = compare_chains(prev, cur);
  EXPECT_EQ(e.persisting, 1);  // {1,2,3,4} -> {1,2,3,5}: Jaccard 3/5
  EXPECT_EQ(e.broken, 2);      // {10..12} gone; {20,21,22} vs {20,21,40,41,42}: 2/6 < 0.5
  EXPECT_EQ(e.created, 2);
}

}  // namespace
