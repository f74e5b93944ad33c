// `demlab gap library build|info` and `demlab gap --library` on the tiny box, as a user runs them: a
// build killed part-way resumes without redoing a finished run, runs made through the single-node
// Slurm are the local runs byte for byte, a confirmation simulates the best candidate, an observation is diagnosed with no DEM run and gap.json's
// schema, and a library of other physics or an observation of another protocol is refused by name.
// The tiny box's packings scatter too much for a verdict to be asserted (tests/integration/gap_test.cpp
// says by how much): the diagnosis's power is measured on the shipped library (docs/gap-library.md).
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support/cli_run.hpp"
#include "util/json_read.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using demlab::test::demlab;
using demlab::test::read;

const std::string kTiny = std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny.toml";
const std::string kBuild = "gap library build --scenario " + kTiny + " --seeds 2 --baseline-seeds 2 --candidates friction -j 2 --threads 1";

std::set<std::string> runs_of(const fs::path& lib) {
  std::set<std::string> s;
  if (!fs::exists(lib / "runs")) return s;
  for (const auto& e : fs::directory_iterator(lib / "runs"))
    if (fs::exists(e.path() / "point.json")) s.insert(e.path().filename().string());
  return s;
}

// The tiny library, built once per build of demlab and shared by the test processes: ctest runs each
// test in a process of its own, and the build (started, killed, resumed) takes about 70 s. The folder is
// keyed on the demlab binary's modification time, so a rebuilt binary builds its own library; a lock
// makes the other processes wait for the first one's build instead of racing it.
fs::path shared_fixture_dir() {
  const fs::path bin = DEMLAB_BINARY;
  const auto stamp = fs::last_write_time(bin).time_since_epoch().count();
  return bin.parent_path().parent_path() / "test-fixtures" / ("gap-library-" + std::to_string(stamp));
}

class GapLibrary : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("demlab-gap-library-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    shared_ = shared_fixture_dir();
    fs::create_directories(shared_);
    lib_ = shared_ / "lib";
    const int lock = open((shared_ / ".lock").c_str(), O_CREAT | O_RDWR, 0644);
    flock(lock, LOCK_EX);
    if (fs::exists(shared_ / "built")) {
      std::ifstream(shared_ / "built") >> killed_with_ >> second_;
    } else {
      fs::remove_all(lib_);
      build_killed_then_resumed();
      std::ofstream(shared_ / "built") << killed_with_ << " " << second_ << "\n";
    }
    flock(lock, LOCK_UN);
    close(lock);
  }
  // started, killed (the whole process group) once two runs are in the library, then run again
  static void build_killed_then_resumed() {
    const pid_t pid = fork();
    if (pid == 0) {
      setpgid(0, 0);
      const std::string cmd = std::string(DEMLAB_BINARY) + " " + kBuild + " --out " + lib_.string() + " > " + (shared_ / "first.log").string() + " 2>&1";
      execl("/bin/sh", "sh", "-c", cmd.c_str(), nullptr);
      _exit(127);
    }
    setpgid(pid, pid);
    for (int k = 0; k < 1800 && runs_of(lib_).size() < 2; ++k) std::this_thread::sleep_for(100ms);
    killed_with_ = runs_of(lib_).size();
    kill(-pid, SIGKILL);
    int st = 0;
    waitpid(pid, &st, 0);
    std::this_thread::sleep_for(1s);   // the runs' own processes end when their parent dies
    second_ = demlab(kBuild + " --out " + lib_.string(), shared_ / "second.log");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_, shared_, lib_;
  static std::size_t killed_with_;
  static int second_;
};
fs::path GapLibrary::dir_, GapLibrary::shared_, GapLibrary::lib_;
std::size_t GapLibrary::killed_with_ = 0;
int GapLibrary::second_ = -1;

TEST_F(GapLibrary, AKilledBuildResumesAndEveryRunIsInTheLibraryOnce) {
  ASSERT_GE(killed_with_, 2u) << read(shared_ / "first.log");
  ASSERT_EQ(second_, 0) << read(shared_ / "second.log");
  // 2 baseline runs + friction at 3 magnitudes in 2 directions on 2 seeds
  EXPECT_EQ(runs_of(lib_).size(), 14u);
  for (const auto& id : runs_of(lib_)) EXPECT_TRUE(fs::exists(lib_ / "runs" / id / "fields.csv")) << id;
  const demlab::JsonValue m = demlab::read_json_file((lib_ / "manifest.json").string());
  EXPECT_EQ(m.number_or("runs_done", 0), 14);
  EXPECT_EQ(m.number_or("runs_planned", 0), 14);
  EXPECT_GT(m.number_or("cap_kPa", 0), 0);
  EXPECT_GT(m.number_or("run_seconds", 0), 0);
  // the second invocation made only what the first had not exported
  const std::string said = read(shared_ / "second.log");
  EXPECT_NE(said.find("complete: 14 runs"), std::string::npos) << said;
  // a third runs nothing
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(demlab(kBuild + " --out " + lib_.string(), dir_ / "third.log"), 0) << read(dir_ / "third.log");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
  // a library committed or moved without its cache keeps its runs
  const fs::path moved = dir_ / "moved";
  fs::create_directories(moved);
  for (const char* part : {"manifest.json", "scenario.toml", "runs"}) fs::copy(lib_ / part, moved / part, fs::copy_options::recursive);
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_EQ(demlab(kBuild + " --out " + moved.string(), dir_ / "moved.log"), 0) << read(dir_ / "moved.log");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count(), 20.0);
  EXPECT_NE(read(dir_ / "moved.log").find("12 of the 12 runs of library: candidates are in the library already"), std::string::npos) << read(dir_ / "moved.log");
  EXPECT_EQ(runs_of(moved).size(), 14u);
  ASSERT_EQ(demlab("gap library info " + lib_.string(), dir_ / "info.log"), 0);
  EXPECT_NE(read(dir_ / "info.log").find("14 of 14 done"), std::string::npos) << read(dir_ / "info.log");
}

TEST_F(GapLibrary, DiagnosesAnObservationWithNoRunAndWritesTheSchema) {
  ASSERT_EQ(second_, 0);
  // an observation in the library's protocol: a run of its own, on a packing the library never used
  std::string text = read(kTiny);
  text.replace(text.find("seed = 12345"), 12, "seed = 777");
  std::ofstream(dir_ / "obs.toml") << text;
  ASSERT_EQ(demlab("run " + (dir_ / "obs.toml").string() + " --threads 1 --no-figures --quiet --out " + (dir_ / "obs").string(), dir_ / "obs.log"), 0)
      << read(dir_ / "obs.log");
  // its field observations at the library's first field load (a third of the baseline's median failure)
  const demlab::JsonValue man = demlab::read_json_file((lib_ / "manifest.json").string());
  ASSERT_NE(man.find("field_loads_kPa"), nullptr);
  ASSERT_FALSE(man.find("field_loads_kPa")->items.empty());
  const double field_load = man.find("field_loads_kPa")->items[0].number;
  ASSERT_EQ(demlab("gap fields " + (dir_ / "obs").string() + " --loads " + std::to_string(field_load) + " --out " + (dir_ / "obs" / "fields.h5").string(),
                   dir_ / "fields.log"),
            0)
      << read(dir_ / "fields.log");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(demlab("gap --observed " + (dir_ / "obs").string() + " --library " + lib_.string() + " --out " + (dir_ / "gap").string(), dir_ / "gap.log"), 0)
      << read(dir_ / "gap.log");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
  const demlab::JsonValue g = demlab::read_json_file((dir_ / "gap" / "gap.json").string());
  EXPECT_EQ(g.string_or("schema", ""), "demlab.gap/2");
  EXPECT_EQ(g.number_or("dem_runs", -1), 0);
  const std::set<std::string> verdicts = {"friction", "none", "unexplained", "ambiguous"};
  EXPECT_TRUE(verdicts.count(g.string_or("diagnosis.effect", ""))) << g.string_or("diagnosis.effect", "");
  EXPECT_FALSE(g.string_or("diagnosis.reason", "").empty());
  ASSERT_NE(g.find("ranking"), nullptr);
  ASSERT_EQ(g.find("ranking")->items.size(), 1u);
  EXPECT_EQ(g.find("ranking")->items[0].string_or("effect", ""), "friction");
  EXPECT_TRUE(fs::exists(dir_ / "gap" / "predictions.csv"));
  // the field rows are compared with the library's runs' fields.csv
  int strain_rows = 0;
  for (const auto& row : g.at("where.rows")->items) strain_rows += row.string_or("observable", "") == "shear_strain";
  EXPECT_GE(strain_rows, 1) << read(dir_ / "gap" / "gap.json");
}

TEST_F(GapLibrary, ConfirmSimulatesTheBestCandidateOnTheLibrarysSeeds) {
  ASSERT_EQ(second_, 0);
  // a library run of seed 1 as the observation: the confirmation's runs are new (another magnitude)
  fs::path obs;
  for (const auto& e : fs::directory_iterator(lib_ / "runs"))
    if (read(e.path() / "point.json").find("\"baseline\"") != std::string::npos && read(e.path() / "point.json").find("\"seed\": 1") != std::string::npos) obs = e.path();
  ASSERT_FALSE(obs.empty());
  const fs::path out = dir_ / "confirm";
  ASSERT_EQ(demlab("gap --observed " + obs.string() + " --library " + lib_.string() + " --confirm 2 -j 2 --threads 1 --out " + out.string(), dir_ / "confirm.log"), 0)
      << read(dir_ / "confirm.log");
  const demlab::JsonValue g = demlab::read_json_file((out / "gap.json").string());
  EXPECT_EQ(g.number_or("dem_runs", -1), 2);
  EXPECT_EQ(g.string_or("confirm.effect", ""), "friction");
  ASSERT_NE(g.at("confirm.runs"), nullptr);
  ASSERT_EQ(g.at("confirm.runs")->items.size(), 2u);
  for (const auto& id : g.at("confirm.runs")->items) EXPECT_TRUE(fs::exists(out / "cache" / "cases" / id.string / "run" / "summary.json"));
  EXPECT_GT(g.number_or("confirm.run_seconds", 0), 0);
  EXPECT_GT(g.number_or("confirm.emulator_check.rows", 0), 0);
  EXPECT_GE(g.number_or("confirm.emulator_check.p_value", -1), 0);
  EXPECT_NE(read(dir_ / "confirm.log").find("confirm: friction at"), std::string::npos) << read(dir_ / "confirm.log");
  // more runs than the library has seeds to pair them with
  EXPECT_EQ(demlab("gap --observed " + obs.string() + " --library " + lib_.string() + " --confirm 3 --out " + (dir_ / "confirm3").string(), dir_ / "confirm3.log"), 2);
  EXPECT_NE(read(dir_ / "confirm3.log").find("--confirm 3: allowed 1-2"), std::string::npos) << read(dir_ / "confirm3.log");
}

TEST_F(GapLibrary, ALibraryOfOtherPhysicsAndAnotherProtocolAreRefusedByName) {
  ASSERT_EQ(second_, 0);
  const fs::path stale = dir_ / "stale";
  fs::copy(lib_, stale, fs::copy_options::recursive);
  std::string m = read(stale / "manifest.json");
  m.replace(m.find("dem-physics-"), std::string("dem-physics-").size(), "dem-physics-0-");
  std::ofstream(stale / "manifest.json") << m;
  const fs::path obs = *fs::directory_iterator(lib_ / "runs");
  EXPECT_EQ(demlab("gap --observed " + obs.string() + " --library " + stale.string() + " --out " + (dir_ / "g2").string(), dir_ / "stale.log"), 2);
  EXPECT_NE(read(dir_ / "stale.log").find("Rebuild it: demlab gap library build"), std::string::npos) << read(dir_ / "stale.log");
  // an observation whose loads are not the library's ladder
  fs::create_directories(dir_ / "other");
  std::ofstream(dir_ / "other" / "load_settlement.csv") << "load_kPa,settlement_mm\n5.886,0\n7.0,0.1\n8.0,0.2\n";
  std::ofstream(dir_ / "other" / "failure.json") << R"({"failure": "none", "max_load_kPa": 8.0})";
  EXPECT_EQ(demlab("gap --observed " + (dir_ / "other").string() + " --library " + lib_.string() + " --out " + (dir_ / "g3").string(), dir_ / "other.log"), 2);
  EXPECT_NE(read(dir_ / "other.log").find("is not a step of the library's ladder"), std::string::npos) << read(dir_ / "other.log");
}

TEST_F(GapLibrary, TheSlurmExecutorMakesTheSameRuns) {
  if (geteuid() != 0) GTEST_SKIP() << "the single-node Slurm of this test needs root (CI runs as root)";
  if (!fs::exists("/usr/sbin/slurmctld") || !fs::exists("/usr/sbin/munged")) GTEST_SKIP() << "slurm-wlm / munge not installed (scripts/install-deps.sh installs them)";
  ASSERT_EQ(second_, 0);
  const std::string script = std::string(DEMLAB_SOURCE_DIR) + "/scripts/slurm-local.sh";
  ASSERT_EQ(std::system(("bash " + script + " start " + (dir_ / "slurm").string() + " > " + (dir_ / "slurm-start.log").string() + " 2>&1").c_str()), 0)
      << read(dir_ / "slurm-start.log");
  // the library moved without its cache and 4 of its runs removed: the Slurm build makes those 4 again
  const fs::path lib = dir_ / "slurm-lib";
  fs::create_directories(lib);
  for (const char* part : {"manifest.json", "scenario.toml", "runs"}) fs::copy(lib_ / part, lib / part, fs::copy_options::recursive);
  std::vector<std::string> removed;
  for (const auto& id : runs_of(lib_))
    if (removed.size() < 4) removed.push_back(id), fs::remove_all(lib / "runs" / id);
  setenv("SLURM_CONF", (dir_ / "slurm" / "slurm.conf").c_str(), 1);
  const int code = demlab(kBuild + " --executor slurm --out " + lib.string(), dir_ / "slurm.log");
  std::system(("bash " + script + " stop " + (dir_ / "slurm").string()).c_str());
  unsetenv("SLURM_CONF");
  ASSERT_EQ(code, 0) << read(dir_ / "slurm.log");
  EXPECT_EQ(runs_of(lib), runs_of(lib_));   // the same content-addressed runs
  for (const auto& id : removed) {
    EXPECT_EQ(read(lib / "runs" / id / "load_settlement.csv"), read(lib_ / "runs" / id / "load_settlement.csv")) << id;
    EXPECT_EQ(read(lib / "runs" / id / "hold_course.csv"), read(lib_ / "runs" / id / "hold_course.csv")) << id;
  }
}

}  // namespace
