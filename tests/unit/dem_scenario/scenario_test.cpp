// Scenario loading: the shipped scenarios load; every kind of bad input is an InputError that names
// the file, the key, the value and what is allowed, before anything runs.
#include "scenario/scenario.hpp"
#include "scenario/prepare.hpp"

#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "core/forces.hpp"

#include "util/errors.hpp"

namespace demlab::scn {
namespace {

const std::string kQuick = std::string(DEMLAB_SOURCE_DIR) + "/scenarios/quick.toml";

std::string quick_text() {
  std::ifstream f(kQuick);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Replaces the first line starting with `key =` after the [section] header with `replacement`.
std::string edit(const std::string& section, const std::string& key, const std::string& replacement) {
  std::string t = quick_text();
  const auto s = t.find("[" + section + "]");
  EXPECT_NE(s, std::string::npos) << section;
  const std::regex re("\n" + key + " *=[^\n]*");
  std::smatch m;
  std::string tail = t.substr(s);
  if (!std::regex_search(tail, m, re)) {
    ADD_FAILURE() << "no key " << key << " in [" << section << "]";
    return t;
  }
  return t.substr(0, s) + m.prefix().str() + "\n" + replacement + m.suffix().str();
}

// Expects an InputError whose message contains every fragment.
void expect_error(const std::string& text, const std::vector<std::string>& fragments) {
  try {
    Scenario sc = parse_scenario(text, "bad.toml");
    dem::Model m = build_model(sc);
    dem::State s;
    create_grains(sc, m, s);
    ADD_FAILURE() << "accepted; expected an error mentioning " << fragments.front();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "message: " << msg << "\nmissing: " << f;
    EXPECT_NE(msg.find("bad.toml"), std::string::npos) << "message does not name the file: " << msg;
  }
}

TEST(Scenario, ShippedScenariosLoadAndMatchThePaperNumbers) {
  const Scenario q = load_scenario(kQuick);
  EXPECT_EQ(q.grains.count, 6937);
  EXPECT_DOUBLE_EQ(q.box.width, 0.15);
  EXPECT_DOUBLE_EQ(q.foundation.width, 0.025);
  const Scenario p = load_scenario(std::string(DEMLAB_SOURCE_DIR) + "/scenarios/paper.toml");
  EXPECT_EQ(p.grains.count, 27746);
  EXPECT_DOUBLE_EQ(p.box.width, 0.30);
  EXPECT_DOUBLE_EQ(p.box.thickness, 0.02);
  EXPECT_DOUBLE_EQ(p.foundation.width, 0.05);
  const dem::Model m = build_model(p);
  EXPECT_DOUBLE_EQ(m.dt, 1.2e-5);
  const auto pdms = m.materials.find("pdms");
  EXPECT_DOUBLE_EQ(m.materials.pair(pdms, pdms).friction, 0.59);
  EXPECT_EQ(m.walls.size(), 5u);
}

TEST(Scenario, LoadLadderFollowsThePaperSchedule) {
  const Scenario q = load_scenario(kQuick);
  const auto l = load_ladder(q);
  ASSERT_GT(l.size(), 30u);
  EXPECT_NEAR(l[0], 5.886, 1e-9);
  EXPECT_NEAR(l[9], 14.715, 1e-9);   // 0.981 kPa steps up to 1.5 kg
  EXPECT_NEAR(l[10], 16.677, 1e-9);  // then 1.962 kPa steps
  EXPECT_NEAR(l[33], 61.803, 1e-9);  // LIGGGHTS case a failed at this step
}

TEST(Scenario, UnknownKeyIsNamedWithItsLine) {
  expect_error(edit("grains", "count", "count = 6937\ncuont = 5"), {"cuont", "[grains]", "unknown key"});
}

TEST(Scenario, UnknownSectionIsNamed) { expect_error(quick_text() + "\n[foo]\nx = 1\n", {"foo", "unknown section"}); }

TEST(Scenario, WrongTypeIsNamed) {
  expect_error(edit("box", "width", "width = \"wide\""), {"[box] width", "expected a number"});
}

TEST(Scenario, NonPositiveRadiusIsRejected) {
  expect_error(edit("grains", "diameter_min", "diameter_min = 0.0"), {"diameter_min", "must be > 0"});
}

TEST(Scenario, NegativeFrictionIsRejected) {
  expect_error(edit("interaction", "friction", "friction = -0.1"), {"friction", "-0.1", ">= 0"});
}

TEST(Scenario, RestitutionOutsideRangeIsRejected) {
  expect_error(edit("interaction", "restitution", "restitution = 1.2"), {"restitution", "1.2", "(0.05, 1]"});
  expect_error(edit("interaction", "restitution", "restitution = 0.0"), {"restitution", "(0.05, 1]"});
}

TEST(Scenario, PoissonOutsideRangeIsRejected) {
  expect_error(edit("material", "poisson_ratio", "poisson_ratio = 0.5"), {"poisson_ratio", "0.5", "(-1, 0.5)"});
}

TEST(Scenario, TimeStepAboveRayleighTimeIsRejected) {
  expect_error(edit("time", "step", "step = 1e-4"), {"[time] step", "Rayleigh time"});
}

TEST(Scenario, LargeButStableTimeStepOnlyWarns) {
  const Scenario sc = parse_scenario(edit("time", "step", "step = 3.0e-5"), "ok.toml");
  std::vector<std::string> notes;
  build_model(sc, &notes);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("Rayleigh"), std::string::npos);
}

// The lubrication cap m*/(2 dt) binds first between the smallest grains at the closest gap: for quick.toml
// (R = 1.625 mm PDMS of 970 kg/m^3, dt = 1.2e-5 s) at eta = 0.29 Pa s with a 10 um gap, 1.17 Pa s with the
// default 40 um. Above it the scenario is accepted with a warning that names the key and the remedy.
TEST(Scenario, ViscosityAboveTheLubricationCapWarns) {
  // equal grains: m* = m/2 = (2/3) pi rho r^3 and R* = r/2, so m*/(2 dt) = 6 pi eta (r/2)^2 / h at
  // eta = (2/9) rho r h / dt
  const double r = 1.625e-3;
  EXPECT_NEAR(dem::lubrication_cap_viscosity(r, 970.0, 1.2e-5, 1e-5), 2.0 / 9.0 * 970.0 * r * 1e-5 / 1.2e-5, 1e-12);
  EXPECT_NEAR(dem::lubrication_cap_viscosity(r, 970.0, 1.2e-5, 1e-5), 0.2919, 1e-4);
  EXPECT_NEAR(dem::lubrication_cap_viscosity(r, 970.0, 1.2e-5, 4e-5), 1.1676, 1e-4);
  const auto notes_for = [](const std::string& text) {
    std::vector<std::string> notes;
    build_model(parse_scenario(text, "drag.toml"), &notes);
    return notes;
  };
  EXPECT_TRUE(notes_for(quick_text() + "\n[effects]\nfluid_viscosity = 1.0\n").empty());
  const auto over = notes_for(quick_text() + "\n[effects]\nfluid_viscosity = 1.5\n");
  ASSERT_EQ(over.size(), 1u);
  for (const char* k : {"drag.toml", "fluid_viscosity = 1.5", "lubrication_min_gap", "[time] step"})
    EXPECT_NE(over[0].find(k), std::string::npos) << k << " in: " << over[0];
  EXPECT_EQ(notes_for(quick_text() + "\n[effects]\nfluid_viscosity = 0.5\nlubrication_min_gap = 1e-5\n").size(), 1u);
  EXPECT_TRUE(notes_for(quick_text() + "\n[effects]\nfluid_viscosity = 0.5\nlubrication_max_gap = 0\n").empty());   // no lubrication
}

TEST(Scenario, InsertionRegionOutsideTheBoxIsRejected) {
  expect_error(edit("grains", "insertion_height", "insertion_height = 0.5"), {"insertion_height", "inside the box"});
}

TEST(Scenario, MoreGrainsThanFitIsRejected) {
  expect_error(edit("grains", "count", "count = 200000"), {"count = 200000", "does not fit"});
}

TEST(Scenario, UnknownMaterialIsRejected) {
  expect_error(edit("grains", "material", "material = \"sand\""), {"sand", "no such material"});
}

TEST(Scenario, MissingInteractionIsRejected) {
  std::string t = quick_text();
  const auto a = t.find("[[interaction]]\nmaterials = [\"pdms\", \"steel\"]");
  ASSERT_NE(a, std::string::npos);
  const auto b = t.find("[contact]");
  t.erase(a, b - a);
  expect_error(t, {"no [[interaction]]", "steel"});
}

TEST(Scenario, UnknownRollingModelListsTheKnownOnes) {
  expect_error(edit("contact", "rolling_model", "rolling_model = \"epsd9\""), {"epsd9", "\"cdt\"", "\"epsd2\""});
}

TEST(Scenario, SyntaxErrorGivesTheLine) { expect_error("[box\nwidth = 1\n", {"bad.toml:1", "syntax"}); }

TEST(Scenario, UnreadableFileIsNamed) {
  try {
    load_scenario("/nonexistent/x.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.toml"), std::string::npos);
  }
}

TEST(Scenario, DeadLoadFoundationNeedsAMass) {
  expect_error(edit("foundation", "control", "control = \"dead_load\""), {"mass", "dead_load"});
}

TEST(Scenario, ServoFasterThanTheSkinAllowsIsRejected) {
  // LIGGGHTS enforces vel_max < skin/(2 dt) = 41.7 m/s here
  try {
    Scenario sc = parse_scenario(edit("foundation", "servo_vmax", "servo_vmax = 50.0"), "bad.toml");
    dem::Model m = build_model(sc);
    dem::State s;
    create_grains(sc, m, s);
    place_foundation(sc, m, s);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("servo_vmax"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace demlab::scn

namespace demlab::scn {
namespace {

TEST(Scenario, ImportsTheLiggghtsSettledBed) {
  const std::string path = std::string(DEMLAB_SOURCE_DIR) + "/scenarios/quick-liggghts-bed.toml";
  const Scenario sc = load_scenario(path);
  dem::Model m = build_model(sc);
  dem::State s;
  create_grains(sc, m, s);
  ASSERT_EQ(s.n, 6937);
  // the import is exact: the dump's own figures, read from settled_a.dump.gz with zcat and awk
  // (max z + r 0.0836304 m, min r 0.00162504 m, mean x 0.0750214521 m; the dump has 6 digits)
  double top = 0, rmin = 1, xsum = 0;
  for (int i = 0; i < s.n; ++i) {
    top = std::max(top, s.x(2, i) + s.radius[i]);
    rmin = std::min(rmin, s.radius[i]);
    xsum += s.x(0, i);
  }
  EXPECT_NEAR(top, 0.0836304, 1e-9);
  EXPECT_NEAR(rmin, 0.00162504, 1e-12);
  EXPECT_NEAR(xsum / s.n, 0.0750214521, 1e-9);
  EXPECT_DOUBLE_EQ(m.dt, 1.2e-5);
}

TEST(Scenario, DumpWithAnUnmappedTypeIsRefused) {
  std::ifstream f(std::string(DEMLAB_SOURCE_DIR) + "/scenarios/quick-liggghts-bed.toml");
  std::stringstream ss;
  ss << f.rdbuf();
  std::string t = ss.str();
  const auto p = t.find("dump_types = [\"pdms\", \"-\", \"-\"]");
  ASSERT_NE(p, std::string::npos);
  t.replace(p, 32, "dump_types = [\"-\", \"-\", \"-\"]");
  try {
    Scenario sc = parse_scenario(t, std::string(DEMLAB_SOURCE_DIR) + "/scenarios/x.toml");
    dem::Model m = build_model(sc);
    dem::State s;
    create_grains(sc, m, s);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no material mapped"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace demlab::scn

namespace demlab::scn {
namespace {

// polydispersity: the grains' diameters are uniform on [diameter_min, diameter_max] (mean, spread and
// bounds of the 6,937 generated grains against the uniform distribution's)
TEST(Effects, PolydispersityGivesAUniformSizeSpread) {
  const double dmin = 2.6e-3, dmax = 4.2e-3;
  std::string t = edit("grains", "diameter_min", "diameter_min = 2.6e-3");
  const auto p = t.find("diameter_max");
  t.replace(p, t.find('\n', p) - p, "diameter_max = 4.2e-3");
  const auto q = t.find("lattice_spacing");
  t.replace(q, t.find('\n', q) - q, "lattice_spacing = 4.4e-3");
  t.replace(t.find("count = 6937"), 12, "count = 3000");
  Scenario sc = parse_scenario(t, "poly.toml");
  dem::Model m = build_model(sc);
  dem::State s;
  create_grains(sc, m, s);
  ASSERT_EQ(s.n, 3000);
  const Eigen::VectorXd d = 2.0 * s.radius;
  const double mean = d.mean();
  const double sd = std::sqrt((d.array() - mean).square().sum() / (s.n - 1));
  EXPECT_GE(d.minCoeff(), dmin);
  EXPECT_LE(d.maxCoeff(), dmax);
  EXPECT_NEAR(mean, 0.5 * (dmin + dmax), 3 * (dmax - dmin) / std::sqrt(12.0 * s.n));
  EXPECT_NEAR(sd, (dmax - dmin) / std::sqrt(12.0), 0.05 * (dmax - dmin) / std::sqrt(12.0));
}

TEST(Effects, BadEffectValuesAreNamed) {
  expect_error(quick_text() + "\n[effects]\nfluid_density = 1200.0\n", {"fluid_density", "float"});
  expect_error(quick_text() + "\n[effects]\ncreep_fraction = 1.5\n", {"creep_fraction", "allowed range"});
  expect_error(quick_text() + "\n[effects]\nfluid_viscosity = 0.1\nlubrication_max_gap = 0.02\n", {"lubrication_max_gap", "allowed range"});
  expect_error(quick_text() + "\n[effects]\nsurface_tension = 1.0\n", {"surface_tension"});
  const std::string rate = edit("loading", "start_kPa", "start_kPa = 5.886\nrate_kPa_per_s = -1.0");
  expect_error(rate, {"rate_kPa_per_s", "allowed range"});
}

}  // namespace
}  // namespace demlab::scn

namespace demlab::scn {
namespace {

// The bed is prepared without the viscous forces (scenario/prepare.cpp): with a viscous liquid the
// prepared bed is the dry one, bit for bit, and the viscosity is back on for the loading.
TEST(Prepare, ViscousForcesAreOffWhileTheBedIsPrepared) {
  std::ifstream f(std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny.toml");
  std::stringstream ss;
  ss << f.rdbuf();
  // a small bed, settled for 5 chunks: the comparison needs no settled bed, only the same one
  std::string text = std::regex_replace(ss.str(), std::regex("\ncount = 1100"), "\ncount = 200");
  text = std::regex_replace(text, std::regex("\nmax_chunks = 30"), "\nmax_chunks = 5");
  const auto prepared = [&](double viscosity, double& eta_after) {
    const Scenario sc = parse_scenario(text + "\n[effects]\nfluid_viscosity = " + std::to_string(viscosity) + "\n",
                                       std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny.toml");
    dem::Model m = build_model(sc);
    dem::State s;
    dem::Workspace ws;
    create_grains(sc, m, s);
    prepare_run(sc, m, s, ws);
    eta_after = m.effects.fluid_viscosity;
    return s;
  };
  double eta_dry = -1, eta_wet = -1;
  const dem::State dry = prepared(0.0, eta_dry);
  const dem::State wet = prepared(0.9, eta_wet);
  EXPECT_EQ(eta_dry, 0.0);
  EXPECT_EQ(eta_wet, 0.9);
  ASSERT_EQ(dry.n, wet.n);
  EXPECT_EQ(dry.step, wet.step);
  double dx = 0;
  for (int i = 0; i < dry.n; ++i) dx = std::max(dx, (dry.x.col(i) - wet.x.col(i)).norm());
  EXPECT_EQ(dx, 0.0);
  EXPECT_EQ(dry.foundation.z, wet.foundation.z);
}

}  // namespace
}  // namespace demlab::scn
