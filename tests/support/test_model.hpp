// Helpers for tests: small models with named materials, and a fixture that fails on any warning
// (MuJoCo's MujocoTest: numerical trouble in a test is a failure, not noise).
#pragma once

#include <gtest/gtest.h>

#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::test {

using dem::Vec3;

// A model with the given materials and one interaction coefficient set for every pair.
inline dem::Model make_model(const std::vector<dem::Material>& mats, const dem::PairCoefficients& c,
                             double dt, double skin) {
  dem::Model m;
  for (const auto& mat : mats) m.materials.add(mat);
  for (int a = 0; a < m.materials.size(); ++a)
    for (int b = a; b < m.materials.size(); ++b) m.materials.set_pair(a, b, c);
  m.materials.finalize();
  m.dt = dt;
  m.skin = skin;
  m.gravity = Vec3::Zero();
  return m;
}

inline void expect_no_warnings(const dem::State& s) {
  EXPECT_EQ(s.warnings.non_finite, 0) << "first particle id " << s.warnings.non_finite_first;
  EXPECT_EQ(s.warnings.left_box, 0) << "first particle id " << s.warnings.left_box_first;
  EXPECT_EQ(s.warnings.excess_overlap, 0) << "first particle id " << s.warnings.excess_overlap_first;
  EXPECT_EQ(s.warnings.inside_foundation, 0) << "first particle id " << s.warnings.inside_foundation_first;
}

}  // namespace demlab::test
