// The physics fingerprint (core/physics.hpp) must change whenever what the engine computes changes.
// A set of small probe runs, one per part of the model (the dry law at a pair and at a wall, CDT,
// EPSD2, SJKR cohesion, creep, Stokes drag with lubrication, buoyancy), is run here and compared with
// the values the same probes gave at the current kPhysicsVersion (tests/data/physics_probe.txt).
// Values that move by more than rounding (1e-9 of their scale) without a new version fail, naming the
// probe; a new version without new values fails too. To record the values of a new version:
//   DEMLAB_WRITE_PHYSICS_PROBE=1 build/tests/unit_dem_core --gtest_filter='PhysicsVersion.*'
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/physics.hpp"
#include "core/step.hpp"
#include "support/test_model.hpp"

namespace demlab::dem {
namespace {

const Material kGrain{"pdms", 2.2e7, 0.495, 970.0};
const Material kWall{"rigid", 2.1e11, 0.3, 7800.0};
constexpr double kR = 1.7e-3;

using Probe = std::vector<double>;

// The state of every particle after the run: x, v, omega (9 numbers each).
Probe final_state(const State& s) {
  Probe p;
  for (int i = 0; i < s.n; ++i)
    for (int c = 0; c < 3; ++c) {
      p.push_back(s.x(c, i));
      p.push_back(s.v(c, i));
      p.push_back(s.omega(c, i));
    }
  return p;
}

// Two grains meeting obliquely with spins (stick, slip, separation), 3000 steps of 1e-7 s.
Probe pair_probe(RollingModelKind rolling, const EffectsSpec& fx, double gap = 5e-6) {
  Model m = test::make_model({kGrain}, {0.4, 0.6, 0.1}, 1e-7, 5e-4);
  m.rolling = rolling;
  m.effects = fx;
  m.validate();
  State s;
  resize_state(s, 2);
  const double r2 = 1.3e-3;
  set_particle(m, s, 0, 0, 0, kR, Vec3(0, 0, 0));
  set_particle(m, s, 1, 1, 0, r2, Vec3(kR + r2 + gap, 0.3e-3, 0.1e-3));
  update_derived(s);
  s.v.col(0) = Vec3(0.2, 0.05, -0.03);
  s.v.col(1) = Vec3(-0.15, -0.04, 0.02);
  s.omega.col(0) = Vec3(20, -35, 10);
  s.omega.col(1) = Vec3(-15, 25, 40);
  Workspace ws;
  set_threads(ws, 1);
  prepare(m, s, ws);
  run(m, s, ws, 3000);
  return final_state(s);
}

// A grain dropped with spin on a floor under gravity, 4000 steps of 1e-6 s: impact, slip, rolling.
Probe wall_probe(RollingModelKind rolling, const EffectsSpec& fx) {
  Model m = test::make_model({kGrain, kWall}, {0.4, 0.7, 0.1}, 1e-6, 5e-4);
  m.walls.push_back({"bottom", Vec3(0, 0, 1), 0.0, 1});
  m.gravity = Vec3(0, 0, -9.81);
  m.rolling = rolling;
  m.effects = fx;
  m.validate();
  State s;
  resize_state(s, 1);
  set_particle(m, s, 0, 0, 0, kR, Vec3(0, 0, kR + 2e-6));
  update_derived(s);
  s.v.col(0) = Vec3(0.05, -0.02, -0.05);
  s.omega.col(0) = Vec3(10, 30, -5);
  Workspace ws;
  set_threads(ws, 1);
  prepare(m, s, ws);
  run(m, s, ws, 4000);
  return final_state(s);
}

std::map<std::string, Probe> probes() {
  std::map<std::string, Probe> p;
  p["pair_dry"] = pair_probe(RollingModelKind::kNone, {});
  p["pair_cdt"] = pair_probe(RollingModelKind::kCdt, {});
  p["pair_epsd2"] = pair_probe(RollingModelKind::kEpsd2, {});
  p["wall_dry"] = wall_probe(RollingModelKind::kNone, {});
  p["wall_cdt"] = wall_probe(RollingModelKind::kCdt, {});
  p["wall_epsd2"] = wall_probe(RollingModelKind::kEpsd2, {});
  EffectsSpec coh;
  coh.cohesion_energy_density = 2e5;
  p["pair_sjkr"] = pair_probe(RollingModelKind::kNone, coh);
  p["wall_sjkr"] = wall_probe(RollingModelKind::kNone, coh);
  EffectsSpec creep;
  creep.creep_fraction = 0.4;
  creep.creep_time = 1e-4;
  p["pair_creep"] = pair_probe(RollingModelKind::kNone, creep);
  p["wall_creep"] = wall_probe(RollingModelKind::kNone, creep);
  EffectsSpec liquid;
  liquid.fluid_density = 500;
  liquid.fluid_viscosity = 0.8;
  p["pair_liquid"] = pair_probe(RollingModelKind::kNone, liquid, 1.5e-4);
  p["wall_liquid"] = wall_probe(RollingModelKind::kNone, liquid);
  return p;
}

std::string probe_path() { return std::string(DEMLAB_SOURCE_DIR) + "/tests/data/physics_probe.txt"; }

void write_probes(const std::map<std::string, Probe>& p) {
  std::ofstream out(probe_path());
  out << "# probe values of tests/unit/dem_core/physics_version_test.cpp (x v omega per particle, %.17g)\n";
  out << "version " << kPhysicsVersion << "\n";
  char buf[40];
  for (const auto& [name, vals] : p) {
    out << name;
    for (double v : vals) {
      std::snprintf(buf, sizeof buf, " %.17g", v);
      out << buf;
    }
    out << "\n";
  }
}

TEST(PhysicsVersion, ProbesMatchTheValuesOfThisVersion) {
  const std::map<std::string, Probe> now = probes();
  if (std::getenv("DEMLAB_WRITE_PHYSICS_PROBE")) {
    write_probes(now);
    GTEST_SKIP() << "wrote " << probe_path() << " for physics version " << kPhysicsVersion;
  }
  std::ifstream in(probe_path());
  ASSERT_TRUE(in) << "cannot read " << probe_path();
  int version = -1;
  std::map<std::string, Probe> pinned;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "version") {
      ls >> version;
      continue;
    }
    Probe& p = pinned[key];
    for (double v; ls >> v;) p.push_back(v);
  }
  ASSERT_EQ(version, kPhysicsVersion) << probe_path() << " holds the values of physics version " << version
                                      << "; record this version's values (see the test's header)";
  for (const auto& [name, vals] : now) {
    ASSERT_TRUE(pinned.count(name)) << "probe " << name << " has no pinned values";
    const Probe& ref = pinned.at(name);
    ASSERT_EQ(ref.size(), vals.size()) << name;
    // scale per quantity (x, v, omega) of each particle: its largest magnitude across the probe
    for (std::size_t k = 0; k < vals.size(); ++k) {
      double scale = 0;
      for (std::size_t q = k % 3; q < vals.size(); q += 3) scale = std::max(scale, std::fabs(ref[q]));
      EXPECT_LE(std::fabs(vals[k] - ref[k]), 1e-9 * scale + 1e-300)
          << "probe " << name << " value " << k << " moved from " << ref[k] << " to " << vals[k]
          << ": what the engine computes changed, so raise kPhysicsVersion (core/physics.hpp) and record the new values";
    }
  }
}

// The probes exercise what they name: each effect and rolling model moves its probe's result.
TEST(PhysicsVersion, EveryProbeSeesItsModel) {
  const std::map<std::string, Probe> p = probes();
  for (const char* side : {"pair", "wall"})
    for (const char* model : {"cdt", "epsd2", "sjkr", "creep", "liquid"}) {
      const Probe& dry = p.at(std::string(side) + "_dry");
      const Probe& with = p.at(std::string(side) + "_" + model);
      double diff = 0, scale = 0;
      for (std::size_t k = 0; k < dry.size(); ++k) {
        diff = std::max(diff, std::fabs(with[k] - dry[k]));
        scale = std::max(scale, std::fabs(dry[k]));
      }
      EXPECT_GT(diff, 1e-6 * scale) << side << "_" << model << " does not differ from " << side << "_dry";
    }
}

}  // namespace
}  // namespace demlab::dem
