// demlab sweep with the local executor: one case folder per parameter set, DONE markers, manifest,
// aggregate table, resume after an interruption, and bad sweep files rejected with the key named.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include "support/cli_run.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kSweep = std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny-sweep.toml";

using demlab::test::demlab;
using demlab::test::read;


std::vector<std::vector<std::string>> csv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream f(p);
  for (std::string line; std::getline(f, line);) {
    std::vector<std::string> r;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) r.push_back(c);
    rows.push_back(r);
  }
  return rows;
}

TEST(Sweep, RunsEveryCaseResumesAndAggregates) {
  const fs::path out = fs::temp_directory_path() / ("demlab-sweep-" + std::to_string(getpid()));
  fs::remove_all(out);
  ASSERT_EQ(demlab("sweep " + kSweep + " -j 2 --threads 1 --out " + out.string(), out.string() + ".log"), 0) << read(out.string() + ".log");
  const auto rows = csv(out / "aggregate.csv");
  ASSERT_EQ(rows.size(), 3u);
  ASSERT_EQ(rows[0][0], "case");
  EXPECT_EQ(rows[0][1], "mu");
  double after[2] = {0, 0};
  for (int k = 1; k <= 2; ++k) {
    EXPECT_EQ(rows[k][2], "done");
    EXPECT_EQ(rows[k][3], "true");  // failure detected
    after[k - 1] = std::atof(rows[k][5].c_str());
    EXPECT_TRUE(fs::exists(out / "cases" / rows[k][0] / "DONE"));
    EXPECT_TRUE(fs::exists(out / "cases" / rows[k][0] / "run" / "results.h5"));
  }
  // the paper's friction trend: lower mu, failure at a lower load
  EXPECT_LT(after[1], after[0]) << "mu = 0.3 failed at " << after[1] << " kPa, mu = 0.59 at " << after[0];
  EXPECT_TRUE(fs::exists(out / "settlement.png"));
  EXPECT_NE(read(out / "report.html").find("Aggregate"), std::string::npos);
  const std::string manifest = read(out / "manifest.json");
  EXPECT_NE(manifest.find("\"commit\""), std::string::npos);
  EXPECT_NE(manifest.find("\"status\": \"done\""), std::string::npos);
  // resume: nothing left to run, the table is unchanged
  const std::string before = read(out / "aggregate.csv");
  ASSERT_EQ(demlab("sweep " + kSweep + " --out " + out.string(), out.string() + ".2.log"), 0);
  EXPECT_NE(read(out.string() + ".2.log").find("2 done, 0 to run"), std::string::npos) << read(out.string() + ".2.log");
  EXPECT_EQ(read(out / "aggregate.csv"), before);
}

// The pids of the `demlab run` processes working in `out` (their command line names it).
std::vector<pid_t> runs_in(const fs::path& out) {
  std::vector<pid_t> pids;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = read(e.path() / "cmdline");
    for (char& c : cmd) if (c == '\0') c = ' ';
    if (cmd.find(" run ") != std::string::npos && cmd.find(out.string()) != std::string::npos) pids.push_back(std::stoi(name));
  }
  return pids;
}

// Those still there after waiting up to `wait` for them to end.
std::vector<pid_t> runs_after(const fs::path& out, std::chrono::milliseconds wait) {
  std::vector<pid_t> left = runs_in(out);
  for (auto t = 0ms; t < wait && !left.empty(); t += 100ms) {
    std::this_thread::sleep_for(100ms);
    left = runs_in(out);
  }
  return left;
}

// `demlab sweep` on the test sweep as a child in its own process group (output to `log` if given).
pid_t start_sweep(const fs::path& out, const std::string& log = "") {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    if (!log.empty()) {
      // both streams append (O_APPEND): with stdout at its own offset, its lines overwrote stderr's
      std::ofstream(log, std::ios::trunc);
      freopen(log.c_str(), "a", stdout);
      freopen(log.c_str(), "a", stderr);
    }
    execl(DEMLAB_BINARY, DEMLAB_BINARY, "sweep", kSweep.c_str(), "--threads", "1", "--out", out.c_str(), nullptr);
    _exit(127);
  }
  setpgid(pid, pid);
  return pid;
}

// Waits (up to 60 s) until a case has completed a few load steps (its run_state.json exists).
bool a_case_started(const fs::path& out) {
  for (int k = 0; k < 600; ++k) {
    std::this_thread::sleep_for(100ms);
    std::error_code ec;
    if (!fs::exists(out / "cases", ec)) continue;
    for (const auto& e : fs::directory_iterator(out / "cases", ec))
      if (fs::exists(e.path() / "run" / "run_state.json", ec)) return true;
  }
  return false;
}

// After a stopped sweep: no run of it is left behind, and the next sweep finishes both cases.
void expect_nothing_left_and_resume(const fs::path& out) {
  const std::vector<pid_t> left = runs_after(out, 10s);
  EXPECT_TRUE(left.empty()) << left.size() << " run(s) left behind";
  for (pid_t p : left) kill(p, SIGKILL);
  ASSERT_EQ(demlab("sweep " + kSweep + " --threads 1 --out " + out.string(), out.string() + ".log"), 0) << read(out.string() + ".log");
  const auto rows = csv(out / "aggregate.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][2], "done");
  EXPECT_EQ(rows[2][2], "done");
}

TEST(Sweep, InterruptedSweepResumesTheUnfinishedCase) {
  const fs::path out = fs::temp_directory_path() / ("demlab-sweep-int-" + std::to_string(getpid()));
  fs::remove_all(out);
  const pid_t pid = start_sweep(out);
  // wait until the first case has completed a few load steps, then kill the whole sweep
  ASSERT_TRUE(a_case_started(out));
  kill(-pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  // the case was told to stop when its parent died, even by SIGKILL
  expect_nothing_left_and_resume(out);
}

// SIGTERM to the sweep alone (a scheduler's or a user's kill, not the whole process group): the sweep
// stops its running case, which keeps a resumable folder, and ends by the signal; no run is left
// behind, and the next sweep finishes the job.
TEST(Sweep, TerminatedSweepStopsItsRunsAndResumes) {
  const fs::path out = fs::temp_directory_path() / ("demlab-sweep-term-" + std::to_string(getpid()));
  fs::remove_all(out);
  const pid_t pid = start_sweep(out, out.string() + ".first.log");
  ASSERT_TRUE(a_case_started(out));
  ASSERT_FALSE(runs_in(out).empty());
  kill(pid, SIGTERM);
  int st = 0;
  waitpid(pid, &st, 0);
  EXPECT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGTERM) << "status " << st << "\n" << read(out.string() + ".first.log");
  // it says so, and how to go on
  const std::string said = read(out.string() + ".first.log");
  EXPECT_NE(said.find("terminated; stopping"), std::string::npos) << said;
  EXPECT_NE(said.find("their folders resume: run the same command again"), std::string::npos) << said;
  // nothing of the sweep is left running (the run's own processes take a moment to end)
  expect_nothing_left_and_resume(out);
}

// Two sweeps on one folder at once (two orchestrators, or a rerun beside a run left behind by a
// killed one): each case folder is run by one process; the other waits for it and takes its result.
TEST(Sweep, TwoSweepsOnOneFolderRunEachCaseOnce) {
  const fs::path out = fs::temp_directory_path() / ("demlab-sweep-two-" + std::to_string(getpid()));
  fs::remove_all(out);
  const std::string args = "sweep " + kSweep + " -j 2 --threads 1 --out " + out.string();
  int code_b = -1;
  std::thread b([&] { code_b = demlab(args, out.string() + ".b.log"); });
  const int code_a = demlab(args, out.string() + ".a.log");
  b.join();
  ASSERT_EQ(code_a, 0) << read(out.string() + ".a.log");
  ASSERT_EQ(code_b, 0) << read(out.string() + ".b.log");
  int cases = 0;
  for (const auto& e : fs::directory_iterator(out / "cases")) {
    ++cases;
    EXPECT_TRUE(fs::exists(e.path() / "DONE")) << e.path();
    // a finished run prints its summary (with its run id) to the case's run.log, once per run
    const std::string log = read(e.path() / "run.log");
    std::size_t runs = 0;
    for (std::size_t at = log.find("\"run_id\""); at != std::string::npos; at = log.find("\"run_id\"", at + 1)) ++runs;
    EXPECT_EQ(runs, 1u) << e.path() << ":\n" << log;
  }
  EXPECT_EQ(cases, 2);
  const auto rows = csv(out / "aggregate.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][2], "done");
  EXPECT_EQ(rows[2][2], "done");
}

TEST(Sweep, BadSweepFilesNameTheKey) {
  const fs::path d = fs::temp_directory_path() / ("demlab-sweep-bad-" + std::to_string(getpid()));
  fs::create_directories(d);
  fs::copy_file(std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny.toml", d / "tiny.toml", fs::copy_options::overwrite_existing);
  std::ofstream(d / "a.toml") << "[sweep]\nbase = \"tiny.toml\"\nbogus = 1\n[[parameter]]\nkey = \"run.seed\"\nvalues = [1]\n";
  EXPECT_EQ(demlab("sweep " + (d / "a.toml").string() + " --dry-run", d / "a.log"), 2);
  EXPECT_NE(read(d / "a.log").find("bogus"), std::string::npos) << read(d / "a.log");
  std::ofstream(d / "b.toml") << "[sweep]\nbase = \"tiny.toml\"\n[[parameter]]\nkey = \"interaction.pdms/pdms.friction\"\nvalues = [-1]\n";
  EXPECT_EQ(demlab("sweep " + (d / "b.toml").string() + " --dry-run", d / "b.log"), 2);
  EXPECT_NE(read(d / "b.log").find("friction"), std::string::npos) << read(d / "b.log");
  std::ofstream(d / "c.toml") << "[sweep]\nbase = \"tiny.toml\"\n[[parameter]]\nkey = \"interaction.pdms/glass.friction\"\nvalues = [0.3]\n";
  EXPECT_EQ(demlab("sweep " + (d / "c.toml").string() + " --dry-run", d / "c.log"), 2);
  EXPECT_NE(read(d / "c.log").find("pdms/glass"), std::string::npos) << read(d / "c.log");
}

}  // namespace

namespace {

// The Slurm executor for real: a single-node Slurm (scripts/slurm-local.sh, Debian's slurm-wlm and
// munge) runs the sweep as a job array; every case must end done with the same table the local
// executor gives.
TEST(Sweep, SlurmExecutorRunsTheCasesAsAJobArray) {
  if (geteuid() != 0) GTEST_SKIP() << "the single-node Slurm of this test needs root (CI runs as root)";
  if (!fs::exists("/usr/sbin/slurmctld") || !fs::exists("/usr/sbin/munged"))
    GTEST_SKIP() << "slurm-wlm / munge not installed (scripts/install-deps.sh installs them)";
  const fs::path d = fs::temp_directory_path() / ("demlab-slurm-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string script = std::string(DEMLAB_SOURCE_DIR) + "/scripts/slurm-local.sh";
  ASSERT_EQ(std::system(("bash " + script + " start " + (d / "slurm").string() + " > " + (d / "start.log").string() + " 2>&1").c_str()), 0)
      << read(d / "start.log") << read(d / "slurm" / "slurmctld.log");
  setenv("SLURM_CONF", (d / "slurm" / "slurm.conf").c_str(), 1);
  const int code = demlab("sweep " + kSweep + " --executor slurm -j 2 --threads 1 --out " + (d / "slurm-out").string(), d / "sweep.log");
  const int local = demlab("sweep " + kSweep + " -j 2 --threads 1 --out " + (d / "local-out").string(), d / "local.log");
  std::system(("bash " + script + " stop " + (d / "slurm").string()).c_str());
  unsetenv("SLURM_CONF");
  ASSERT_EQ(code, 0) << read(d / "sweep.log") << read(d / "slurm-out" / "slurm" / "sbatch.out");
  ASSERT_EQ(local, 0) << read(d / "local.log");
  EXPECT_NE(read(d / "slurm-out" / "slurm" / "array.sh").find("#SBATCH --array=0-1%2"), std::string::npos);
  const auto rows = csv(d / "slurm-out" / "aggregate.csv");
  ASSERT_EQ(rows.size(), 3u);
  for (int k = 1; k <= 2; ++k) {
    EXPECT_EQ(rows[k][2], "done");
    const fs::path a = d / "slurm-out" / "cases" / rows[k][0] / "run" / "load_settlement.csv";
    const fs::path b = d / "local-out" / "cases" / rows[k][0] / "run" / "load_settlement.csv";
    EXPECT_EQ(read(a), read(b)) << rows[k][0];
  }
}

}  // namespace
