// The demlab command as a user runs it: a small scenario packs, writes its results folder and exits 0;
// bad input exits 2 with a message naming the key, and writes nothing.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>

#include "support/cli_run.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int status;
  std::string output;
};

Result run(const std::string& args) {
  const std::string cmd = std::string(DEMLAB_BINARY) + " " + args + " 2>&1";
  Result r{-1, ""};
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  for (std::size_t k; (k = std::fread(buf, 1, sizeof buf, p)) > 0;) r.output.append(buf, k);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

using demlab::test::read;

// scenarios/quick.toml shrunk to 500 grains in a 4.5 cm box, so the whole job takes a second or two
std::string small_scenario() {
  std::string t = read(fs::path(DEMLAB_SOURCE_DIR) / "scenarios/quick.toml");
  t = std::regex_replace(t, std::regex("\ncount = 6937"), "\ncount = 500");
  t = std::regex_replace(t, std::regex("\nwidth = 0\\.15 [^\n]*"), "\nwidth = 0.045");
  t = std::regex_replace(t, std::regex("\nwidth = 0\\.025 [^\n]*"), "\nwidth = 0.012");
  t = std::regex_replace(t, std::regex("\nmax_chunks = 60\n\n\\[foundation\\]"), "\nmax_chunks = 20\n\n[foundation]");
  return t;
}

class CliPack : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("demlab_cli_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  }
  fs::path dir;
};

TEST_F(CliPack, SmallScenarioWritesTheResultsFolder) {
  const fs::path sc = write("small.toml", small_scenario());
  const Result r = run("pack " + sc.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"scenario.toml", "settled.dump", "prepared.dump", "prepared.ckpt", "packing.json"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  const std::string json = read(dir / "out/packing.json");
  EXPECT_NE(json.find("\"settled\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"grains\": 500"), std::string::npos) << json;
  // the settled bed is physical: porosity between random close and loose packing of spheres
  std::smatch m;
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"porosity_bulk\": ([0-9.]+)")));
  const double phi = std::stod(m[1]);
  EXPECT_GT(phi, 0.33);
  EXPECT_LT(phi, 0.50);
  // and it is the bed in settled.dump: 1 - (its grains' volume) / (W T H), W x T = 4.5 x 2 cm, H the
  // surface height packing.json reports. The dump is read here, not with the engine's own importer,
  // so that the check does not share the code it checks.
  ASSERT_TRUE(std::regex_search(json, m, std::regex("\"surface_height_m\": ([0-9.eE+-]+)")));
  const double h = std::stod(m[1]);
  std::ifstream dump(dir / "out/settled.dump");
  std::string line;
  int radius_col = -1, grains = 0;
  double volume = 0;
  while (std::getline(dump, line)) {
    if (line.rfind("ITEM: ATOMS", 0) == 0) {
      std::istringstream cols(line.substr(11));
      std::string c;
      for (int k = 0; cols >> c; ++k)
        if (c == "radius") radius_col = k;
      continue;
    }
    if (radius_col < 0) continue;
    std::istringstream row(line);
    std::string v;
    for (int k = 0; k <= radius_col; ++k) row >> v;
    const double r = std::stod(v);
    volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    ++grains;
  }
  ASSERT_EQ(grains, 500);
  EXPECT_NEAR(phi, 1.0 - volume / (0.045 * 0.02 * h), 1e-5);
  EXPECT_EQ(read(dir / "out/scenario.toml"), read(sc)) << "the results must hold the exact scenario text";
}

TEST_F(CliPack, BadScenarioExitsTwoNamesTheKeyAndWritesNothing) {
  std::string t = std::regex_replace(small_scenario(), std::regex("\nfriction = 0\\.59"), "\nfriction = -1");
  const fs::path sc = write("bad.toml", t);
  const Result r = run("pack " + sc.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("friction"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.toml"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out")) << "nothing may be written for bad input";
}

TEST_F(CliPack, UnknownOptionAndMissingFileAreErrors) {
  const fs::path sc = write("small.toml", small_scenario());
  Result r = run("pack " + sc.string() + " --thread 2");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--thread"), std::string::npos) << r.output;
  r = run("pack " + (dir / "missing.toml").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("missing.toml"), std::string::npos) << r.output;
  r = run("frobnicate");
  EXPECT_EQ(r.status, 2);
}

TEST_F(CliPack, BenchJsonHasTheDocumentedFields) {
  const Result r = run("bench --grains 3121 --threads 1 --steps 50 --repeat 1 --warmup 10 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* k : {"\"grains\":3121", "\"threads\":1", "\"steps\":50", "\"particle_steps_per_s\":", "\"bytes_per_grain\":"})
    EXPECT_NE(r.output.find(k), std::string::npos) << k << " in " << r.output;
}

}  // namespace

// `demlab CMD --help` prints that command's synopsis and runs nothing (it used to read --help as an
// option missing its value and exit 2); an unknown command is named, with the list of commands
TEST_F(CliPack, HelpAfterACommandPrintsItsSynopsisAndRunsNothing) {
  for (const char* cmd : {"run", "pack", "sweep", "gap", "bench"}) {
    const Result r = run(std::string(cmd) + " --out " + (dir / "never").string() + " --help");
    EXPECT_EQ(r.status, 0) << cmd << ": " << r.output;
    EXPECT_EQ(r.output.rfind("usage: demlab " + std::string(cmd) + " ", 0), 0u) << cmd << ": " << r.output;
  }
  const Result st = run("gap selftest -h");
  EXPECT_EQ(st.status, 0) << st.output;
  EXPECT_EQ(st.output.rfind("usage: demlab gap selftest ", 0), 0u) << st.output;
  EXPECT_FALSE(fs::exists(dir / "never"));
  const Result all = run("nonsense --help");
  EXPECT_EQ(all.status, 2) << all.output;
  EXPECT_NE(all.output.find("unknown command 'nonsense'"), std::string::npos) << all.output;
  EXPECT_NE(all.output.find("  sweep SWEEP.toml"), std::string::npos) << all.output;
}
