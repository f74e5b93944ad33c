// The catalogue of candidates: every override yields a valid scenario, and fluid_drag's range stops at
// the lubrication cap.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/gap.hpp"
#include "support/input_errors.hpp"
#include "scenario/scenario.hpp"
#include "scenario/sweep.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json_read.hpp"

#include "unit/gap/gap_test_support.hpp"

namespace demlab::gap {
namespace {

// fluid_drag's range ends at the viscosity where the smallest grains' lubrication reaches its stable
// cap m*/(2 dt) (core/fluid.hpp): on the reduced box that is 6 pi eta R*^2 / h_min = m* / (2 dt) at
// R = d_min / 2, h_min = 40 um, dt = 1.2e-5 s, 970 kg/m^3, about 1.2 Pa s, below the former 2 Pa s.
TEST(Catalogue, FluidDragStopsAtTheLubricationCap) {
  const std::string path = std::string(DEMLAB_SOURCE_DIR) + "/scenarios/quick.toml";
  const scn::Scenario base = scn::load_scenario(path);
  const dem::Model m = scn::build_model(base);
  const double r = 0.5 * base.grains.diameter_min, mass = 970.0 * 4.0 / 3.0 * M_PI * r * r * r, re = 0.5 * r;
  const double eta_cap = 0.5 * (0.5 * mass) / m.dt * base.effects.lubrication_min_gap / (6 * M_PI * re * re);
  for (const auto& c : catalogue(base))
    if (c.name == "fluid_drag") {
      EXPECT_NEAR(c.hi, eta_cap, 1e-12 * eta_cap);
      EXPECT_GT(c.hi, 1.0);
      EXPECT_LT(c.hi, 1.5);
      EXPECT_LT(c.trial_hi, c.hi);
      return;
    }
  FAIL() << "no fluid_drag candidate";
}

TEST(Catalogue, EveryCandidateYieldsAValidScenario) {
  // the reduced box and the paper-size box: every magnitude parses, and a lattice bed still fits under
  // its insertion height (a wider size spread needs a coarser lattice; at paper size it once did not)
  for (const std::string name : {"quick", "paper-experiment"}) {
    const std::string path = std::string(DEMLAB_SOURCE_DIR) + "/scenarios/" + name + ".toml";
    const scn::Scenario base = scn::load_scenario(path);
    const std::string text = read_file(path);
    const auto cands = catalogue(base);
    ASSERT_EQ(cands.size(), 11u) << name;
    for (const auto& c : cands) {
      EXPECT_LE(c.lo, c.screen) << c.name;
      EXPECT_LE(c.screen, c.hi) << c.name;
      EXPECT_NE(c.screen, c.baseline) << c.name;
      EXPECT_LE(c.trial_lo, c.trial_hi) << c.name;
      for (double v : {c.lo, c.screen, c.trial_hi, c.hi}) {
        const std::string t = scn::apply_overrides(text, path, c.overrides(v), fs::path(path).parent_path().string());
        scn::Scenario sc;
        ASSERT_NO_THROW(sc = scn::parse_scenario(t, path)) << name << ": " << c.name << " = " << v;
        EXPECT_LE(dem::lattice_top(scn::lattice_spec(sc)), sc.grains.insertion_height) << name << ": " << c.name << " = " << v;
      }
    }
  }
  const std::string path = std::string(DEMLAB_SOURCE_DIR) + "/scenarios/quick.toml";
  const std::string text = read_file(path);
  const auto cands = catalogue(scn::load_scenario(path));
  // the overrides do what they say
  const auto& buoy = cands[1];
  ASSERT_EQ(buoy.name, "buoyancy");
  const scn::Scenario b = scn::parse_scenario(scn::apply_overrides(text, path, buoy.overrides(400.0), ""), path);
  EXPECT_DOUBLE_EQ(b.effects.fluid_density, 400.0);
  // rolling resistance is LIGGGHTS's and the paper's CDT on a base without a rolling model, and on every
  // pair of the grains; a base that names its own model keeps it
  const auto& roll = cands[0];
  ASSERT_EQ(roll.name, "rolling_resistance");
  const scn::Scenario r = scn::parse_scenario(scn::apply_overrides(text, path, roll.overrides(0.1), ""), path);
  EXPECT_EQ(r.rolling_model, "cdt");
  for (const auto& it : r.interactions)
    if (it.a == r.grains.material || it.b == r.grains.material) {
      EXPECT_DOUBLE_EQ(it.rolling_friction, 0.1) << it.a << "/" << it.b;
    }
  const std::string epsd = scn::apply_overrides(text, path, {{"contact.rolling_model", "\"epsd2\""}}, "");
  const Candidate roll2 = catalogue(scn::parse_scenario(epsd, path))[0];
  EXPECT_EQ(scn::parse_scenario(scn::apply_overrides(epsd, path, roll2.overrides(0.1), ""), path).rolling_model, "epsd2");
}

}  // namespace
}  // namespace demlab::gap
