// The co-simulation as processes over real sockets (tests/data/tiny.toml: 1,100 grains, failure in
// about 6 s): a whole run, kills of each process, resume, bad input on every socket, version refusal,
// idempotent load steps.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bus/curve.hpp"
#include "bus/protocol.hpp"
#include "bus/socket.hpp"
#include "h5/results_file.hpp"

#include "support/cli_run.hpp"

namespace {

namespace fs = std::filesystem;
namespace pb = demlab::bus::pb;
using namespace std::chrono_literals;

const std::string kTiny = std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny.toml";

using demlab::test::read;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("demlab-cosim-" + std::to_string(getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Proc {
  pid_t pid = -1;
  int code = -1;
  Proc() = default;
  Proc(const Proc&) = delete;
  Proc(Proc&& o) noexcept : pid(o.pid), code(o.code) { o.pid = -1; }
  Proc& operator=(Proc&& o) noexcept {
    if (this != &o) {
      if (pid > 0) kill9();
      pid = o.pid;
      code = o.code;
      o.pid = -1;
    }
    return *this;
  }
  bool done() {
    if (code >= 0 || pid <= 0) return true;
    int st = 0;
    if (waitpid(pid, &st, WNOHANG) == pid) {
      code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      return true;
    }
    return false;
  }
  int wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end)
      if (done()) return code;
      else std::this_thread::sleep_for(20ms);
    kill9();
    return -1;
  }
  void kill9() {
    if (pid <= 0 || done()) return;
    kill(pid, SIGKILL);
    int st = 0;
    waitpid(pid, &st, 0);
    code = 137;
  }
  ~Proc() {
    if (pid > 0) kill9();
  }
};

Proc spawn(const std::vector<std::string>& argv, const fs::path& log) {
  Proc p;
  p.pid = fork();
  if (p.pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    _exit(127);
  }
  return p;
}

template <class Pred>
bool wait_for(Pred pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

std::string endpoint(const fs::path& file, const std::string& key) {
  std::string out;
  wait_for([&] {
    std::ifstream f(file);
    for (std::string k, v; f >> k >> v;)
      if (k == key) out = v;
    return !out.empty();
  }, 20s);
  return out;
}

int completed_steps(const fs::path& out) {
  const std::string s = read(out / "run_state.json");
  const auto p = s.find("\"completed_steps\"");
  return p == std::string::npos ? 0 : std::atoi(s.c_str() + s.find(':', p) + 1);
}

// The three processes started by hand, as on three hosts: fixed ipc endpoint for the analyzer so a
// restarted one is found again by the controller.
struct Trio {
  fs::path dir;
  Proc solver, analyzer, controller;
  std::string control, data, chains;
  void start_solver(const std::vector<std::string>& extra = {}, const std::string& controller_timeout_ms = "2000") {
    std::vector<std::string> a{DEMLAB_SOLVER_BIN, "--endpoints-file", (dir / "solver.ep").string(), "--lost-checkpoint",
                               (dir / "out" / "checkpoints" / "lost.ckpt").string(), "--controller-timeout-ms", controller_timeout_ms};
    a.insert(a.end(), extra.begin(), extra.end());
    solver = spawn(a, dir / "solver.log");
    control = endpoint(dir / "solver.ep", "control");
    data = endpoint(dir / "solver.ep", "data");
  }
  void start_analyzer(const std::vector<std::string>& extra = {}) {
    chains = "ipc://" + (dir / "chains.sock").string();
    std::vector<std::string> a{DEMLAB_ANALYZER_BIN, "--connect-data", data, "--bind", chains};
    a.insert(a.end(), extra.begin(), extra.end());
    analyzer = spawn(a, dir / "analyzer.log");
  }
  void start_controller(const std::vector<std::string>& extra = {}, const std::string& scenario = kTiny) {
    std::vector<std::string> a{DEMLAB_CONTROLLER_BIN, scenario, "--connect-control", control, "--connect-data", data,
                               "--connect-chains", chains, "--out", (dir / "out").string()};
    a.insert(a.end(), extra.begin(), extra.end());
    controller = spawn(a, dir / "controller.log");
  }
};

int run_demlab(const std::string& args, const fs::path& log) { return demlab::test::demlab(args, log); }

// The hold chunks of a load_settlement.csv, summed (its fifth column).
long long total_chunks(const std::string& table) {
  std::istringstream in(table);
  std::string line;
  std::getline(in, line);
  long long n = 0;
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    std::string cell;
    for (int c = 0; c < 5 && std::getline(cells, cell, ','); ++c) {}
    n += std::stoll(cell);
  }
  return n;
}

std::string reference_table() {
  static std::string table;
  if (table.empty()) {
    const fs::path d = fresh_dir("reference");
    if (run_demlab("run " + kTiny + " --out " + (d / "out").string() + " --quiet", d / "run.log") == 0)
      table = read(d / "out" / "load_settlement.csv");
  }
  return table;
}

TEST(CoSimulation, RunToFailureWritesACompleteResultsFolder) {
  const fs::path d = fresh_dir("run");
  const fs::path out = d / "out";
  ASSERT_EQ(run_demlab("run " + kTiny + " --out " + out.string(), d / "run.log"), 0) << read(d / "run.log");
  const std::string summary = read(out / "summary.json");
  EXPECT_NE(summary.find("\"detected\": true"), std::string::npos) << summary;
  for (const char* k : {"\"load_before_kPa\"", "\"load_after_kPa\"", "\"settlement_mm\"", "\"wall_time_s\"", "\"complete\": true"})
    EXPECT_NE(summary.find(k), std::string::npos) << k;
  // the CSV: one row per load step, settlement zeroed at the end of the first step (5.886 kPa)
  std::ifstream csv(out / "load_settlement.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("step,load_kPa,settlement_mm", 0), 0u);
  std::vector<std::string> rows;
  while (std::getline(csv, row)) rows.push_back(row);
  ASSERT_GE(rows.size(), 5u);
  EXPECT_EQ(rows[0].rfind("0,5.8860,0.00000,", 0), 0u) << rows[0];
  // HDF5: every load step, its snapshot and its chain report; the XDMF sidecar names the frames
  demlab::h5::ResultsFile h5((out / "results.h5").string(), demlab::h5::ResultsFile::Mode::kAppend);
  EXPECT_EQ(h5.table_rows("/load_steps"), static_cast<long long>(rows.size()));
  // the holds' time course: one row per chunk of every hold
  EXPECT_EQ(h5.table_rows("/hold_course"), total_chunks(read(out / "load_settlement.csv")));
  EXPECT_EQ(h5.members("/snapshots").size(), rows.size());
  EXPECT_EQ(h5.members("/chains").size(), rows.size());
  EXPECT_TRUE(h5.exists("/scenario"));
  EXPECT_TRUE(h5.exists("/snapshots/frame_000000/contacts/force"));
  const std::string xmf = read(out / "results.xmf");
  EXPECT_NE(xmf.find("results.h5:/snapshots/frame_000000/position"), std::string::npos);
  EXPECT_NE(xmf.find("Polyline"), std::string::npos);
  // the standard figures and the report (demlab plot all, demlab report)
  for (const char* f : {"settlement", "chains", "photoelastic", "strain"}) {
    const fs::path png = out / "figures" / (std::string(f) + ".png");
    ASSERT_TRUE(fs::exists(png)) << png << "\n" << read(d / "run.log");
    EXPECT_GT(fs::file_size(png), 10000u) << png;
    EXPECT_EQ(read(png).substr(1, 3), "PNG");
  }
  const std::string html = read(out / "report.html");
  EXPECT_NE(html.find("266.8-274.7 kPa"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  EXPECT_NE(html.find("Load-settlement table"), std::string::npos);
}

TEST(CoSimulation, SameScenarioSameTable) {
  // a run is bitwise repeatable at a fixed thread count: two runs give the same table
  const std::string a = reference_table();
  ASSERT_FALSE(a.empty());
  const fs::path d = fresh_dir("again");
  ASSERT_EQ(run_demlab("run " + kTiny + " --out " + (d / "out").string() + " --quiet --transport ipc", d / "run.log"), 0);
  EXPECT_EQ(read(d / "out" / "load_settlement.csv"), a);
}

TEST(CoSimulation, ControllerKilledSolverCheckpointsAndResumeGivesTheSameTable) {
  const std::string reference = reference_table();
  ASSERT_FALSE(reference.empty());
  Trio t;
  t.dir = fresh_dir("ctlkill");
  t.start_solver();
  t.start_analyzer();
  t.start_controller();
  ASSERT_TRUE(wait_for([&] { return completed_steps(t.dir / "out") >= 3; }, 60s)) << read(t.dir / "controller.log");
  t.controller.kill9();
  const int done = completed_steps(t.dir / "out");
  // the solver notices within seconds and checkpoints
  EXPECT_TRUE(wait_for([&] { return fs::exists(t.dir / "out" / "checkpoints" / "lost.ckpt"); }, 15s)) << read(t.dir / "solver.log");
  EXPECT_NE(read(t.dir / "solver.log").find("silent"), std::string::npos);
  {
    // every completed step is in the results file
    demlab::h5::ResultsFile h5((t.dir / "out" / "results.h5").string(), demlab::h5::ResultsFile::Mode::kAppend);
    EXPECT_GE(h5.table_rows("/load_steps"), done);
  }
  t.solver.kill9();
  t.analyzer.kill9();
  // resume with new processes: the same table as the uninterrupted run
  ASSERT_EQ(run_demlab("run " + kTiny + " --out " + (t.dir / "out").string() + " --resume --quiet", t.dir / "resume.log"), 0)
      << read(t.dir / "resume.log") << read(t.dir / "out" / "logs" / "load-controller.log");
  EXPECT_EQ(read(t.dir / "out" / "load_settlement.csv"), reference);
  demlab::h5::ResultsFile h5((t.dir / "out" / "results.h5").string(), demlab::h5::ResultsFile::Mode::kAppend);
  const long long rows = h5.table_rows("/load_steps");
  EXPECT_EQ(static_cast<std::size_t>(rows), h5.members("/snapshots").size());
  EXPECT_EQ(h5.table_rows("/hold_course"), total_chunks(reference));   // rebuilt from the replayed steps, none twice
}

// A settling chunk far longer than the solver's controller timeout: the controller's heartbeats wait
// unread on the control socket meanwhile, which is not silence (every prepare of the reduced box on a
// busy machine once logged the controller lost and back every 5 s)
TEST(CoSimulation, ALongChunkIsNoSilenceOfTheController) {
  Trio t;
  t.dir = fresh_dir("longchunk");
  std::string sc = read(kTiny);
  const std::string chunk = "\nchunk_steps = 2000\nmax_chunks = 30";
  ASSERT_NE(sc.find(chunk), std::string::npos);
  sc.replace(sc.find(chunk), chunk.size(), "\nchunk_steps = 40000\nmax_chunks = 2");   // 1,100 grains: about 6 s per chunk
  std::ofstream(t.dir / "long.toml") << sc;
  t.start_solver({"--heartbeat-ms", "100"}, "2500");   // the controller beats every second
  t.start_analyzer();
  t.start_controller({}, (t.dir / "long.toml").string());
  ASSERT_TRUE(wait_for([&] { return completed_steps(t.dir / "out") >= 1; }, 120s)) << read(t.dir / "controller.log");
  const std::string log = read(t.dir / "solver.log");
  EXPECT_NE(log.find("prepared"), std::string::npos) << log;
  EXPECT_EQ(log.find("silent"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(t.dir / "out" / "checkpoints" / "lost.ckpt"));
}

TEST(CoSimulation, SolverKilledControllerNamesTheStepInFlightAndResumeWorks) {
  Trio t;
  t.dir = fresh_dir("solverkill");
  t.start_solver();
  t.start_analyzer();
  t.start_controller({"--solver-timeout-ms", "3000"});
  ASSERT_TRUE(wait_for([&] { return completed_steps(t.dir / "out") >= 2; }, 60s)) << read(t.dir / "controller.log");
  t.solver.kill9();
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(t.controller.wait(20s), 4);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  const std::string log = read(t.dir / "controller.log");
  EXPECT_NE(log.find("in flight: load step"), std::string::npos) << log;
  const std::string summary = read(t.dir / "out" / "summary.json");
  EXPECT_NE(summary.find("\"complete\": false"), std::string::npos) << summary;
  {
    demlab::h5::ResultsFile h5((t.dir / "out" / "results.h5").string(), demlab::h5::ResultsFile::Mode::kAppend);
    EXPECT_GE(h5.table_rows("/load_steps"), completed_steps(t.dir / "out"));
  }
  t.analyzer.kill9();
  ASSERT_EQ(run_demlab("run " + kTiny + " --out " + (t.dir / "out").string() + " --resume --quiet", t.dir / "resume.log"), 0)
      << read(t.dir / "resume.log");
  EXPECT_EQ(read(t.dir / "out" / "load_settlement.csv"), reference_table());
}

TEST(CoSimulation, AnalyzerKilledRunGoesOnAndTheGapIsReported) {
  Trio t;
  t.dir = fresh_dir("anakill");
  t.start_solver();
  t.start_analyzer();
  t.start_controller();
  ASSERT_TRUE(wait_for([&] { return completed_steps(t.dir / "out") >= 2; }, 60s));
  t.analyzer.kill9();
  const int at_kill = completed_steps(t.dir / "out");
  ASSERT_TRUE(wait_for([&] { return completed_steps(t.dir / "out") >= at_kill + 2; }, 30s));
  t.start_analyzer();  // rejoins on the same endpoint
  EXPECT_EQ(t.controller.wait(60s), 0) << read(t.dir / "controller.log");
  const std::string summary = read(t.dir / "out" / "summary.json");
  EXPECT_NE(summary.find("\"detected\": true"), std::string::npos);
  demlab::h5::ResultsFile h5((t.dir / "out" / "results.h5").string(), demlab::h5::ResultsFile::Mode::kAppend);
  const long long steps = h5.table_rows("/load_steps");
  const long long reports = static_cast<long long>(h5.members("/chains").size());
  EXPECT_LT(reports, steps);
  EXPECT_NE(summary.find("\"chain_reports_missing\": " + std::to_string(steps - reports)), std::string::npos) << summary;
  EXPECT_NE(read(t.dir / "analyzer.log").find("skipped"), std::string::npos);
}

long peak_rss_kb(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

TEST(CoSimulation, SlowAnalyzerSkipsSnapshotsWithBoundedMemoryAndTheRunIsUnchanged) {
  const std::string reference = reference_table();
  ASSERT_FALSE(reference.empty());
  Trio t;
  t.dir = fresh_dir("slow");
  t.start_solver();
  t.start_analyzer({"--delay-ms", "1500"});
  t.start_controller();
  EXPECT_EQ(t.controller.wait(120s), 0) << read(t.dir / "controller.log");
  EXPECT_EQ(read(t.dir / "out" / "load_settlement.csv"), reference);  // the solver never waited for it
  const long rss = peak_rss_kb(t.analyzer.pid);
  EXPECT_GT(rss, 0);
  EXPECT_LT(rss, 100 * 1024) << "analyzer peak RSS " << rss << " kB";
  EXPECT_NE(read(t.dir / "analyzer.log").find("skipped"), std::string::npos);
  const std::string summary = read(t.dir / "out" / "summary.json");
  EXPECT_EQ(summary.find("\"chain_reports_missing\": 0,"), std::string::npos) << "a slow analyzer cannot have kept up: " << summary;
}

TEST(CoSimulation, MonitorsJoinLateAndLeaveWithoutDisturbingTheRun) {
  const std::string reference = reference_table();
  ASSERT_FALSE(reference.empty());
  Trio t;
  t.dir = fresh_dir("monitor");
  t.start_solver();
  t.start_analyzer();
  t.start_controller();
  ASSERT_TRUE(wait_for([&] { return completed_steps(t.dir / "out") >= 2; }, 60s));
  // two monitors join mid-run; one leaves after 5 updates, the other is killed
  Proc a = spawn({DEMLAB_BINARY, "monitor", t.data, "--chains", t.chains, "--count", "5", "--timeout-s", "30"}, t.dir / "mon_a.log");
  Proc b = spawn({DEMLAB_BINARY, "monitor", t.data, "--timeout-s", "30"}, t.dir / "mon_b.log");
  EXPECT_EQ(a.wait(30s), 0) << read(t.dir / "mon_a.log");
  b.kill9();
  EXPECT_EQ(t.controller.wait(60s), 0);
  EXPECT_EQ(read(t.dir / "out" / "load_settlement.csv"), reference);
  EXPECT_NE(read(t.dir / "mon_a.log").find("load"), std::string::npos);
}

// The processes whose command line names `needle` (a run's results folder), other than this one.
std::vector<pid_t> processes_naming(const std::string& needle) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name));
    if (pid == getpid()) continue;
    std::ifstream f(e.path() / "cmdline");
    std::string cmd((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (cmd.find(needle) != std::string::npos) out.push_back(pid);
  }
  return out;
}

// Ctrl-C on `demlab run` (or a scheduler's SIGTERM) stops all three processes, keeps the completed
// steps, and --resume finishes the run with the table of an uninterrupted one. The signal lands while
// the progress loop waits on its socket; that wait once threw "Interrupted system call" past the
// cleanup and left the solver and the controller running.
TEST(CoSimulation, InterruptedRunStopsItsProcessesAndResumes) {
  const std::string reference = reference_table();
  ASSERT_FALSE(reference.empty());
  const fs::path d = fresh_dir("sigint");
  const fs::path out = d / "out";
  Proc r = spawn({DEMLAB_BINARY, "run", kTiny, "--out", out.string(), "--quiet"}, d / "run.log");
  ASSERT_TRUE(wait_for([&] { return completed_steps(out) >= 2; }, 60s)) << read(d / "run.log");
  kill(r.pid, SIGINT);
  EXPECT_EQ(r.wait(30s), 130) << read(d / "run.log");
  EXPECT_NE(read(d / "run.log").find("interrupted"), std::string::npos) << read(d / "run.log");
  EXPECT_TRUE(wait_for([&] { return processes_naming(out.string()).empty(); }, 10s))
      << processes_naming(out.string()).size() << " processes of the run are still alive";
  for (pid_t p : processes_naming(out.string())) kill(p, SIGKILL);
  EXPECT_GE(completed_steps(out), 2);
  ASSERT_EQ(run_demlab("run " + kTiny + " --out " + out.string() + " --resume --quiet", d / "resume.log"), 0) << read(d / "resume.log");
  EXPECT_EQ(read(out / "load_settlement.csv"), reference);
}

TEST(CoSimulation, BadScenarioFailsBeforeAnyProcessStarts) {
  const fs::path d = fresh_dir("bad");
  std::ofstream(d / "bad.toml") << read(kTiny) << "\n[hold]\nchunk_stepz = 3\n";
  const fs::path out = d / "out";
  EXPECT_EQ(run_demlab("run " + (d / "bad.toml").string() + " --out " + out.string(), d / "run.log"), 2);
  const std::string log = read(d / "run.log");
  EXPECT_NE(log.find("bad.toml"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
  // an existing results folder is never overwritten silently
  ASSERT_EQ(run_demlab("run " + kTiny + " --out " + out.string() + " --quiet", d / "run1.log"), 0);
  const std::string before = read(out / "load_settlement.csv");
  EXPECT_EQ(run_demlab("run " + kTiny + " --out " + out.string(), d / "run2.log"), 2);
  EXPECT_NE(read(d / "run2.log").find("already holds a run"), std::string::npos);
  EXPECT_EQ(read(out / "load_settlement.csv"), before);
}

// A raw DEALER on the solver's control socket.
struct Client {
  zmq::context_t ctx{1};
  zmq::socket_t s{ctx, zmq::socket_type::dealer};
  demlab::bus::Stamper stamp{"load-controller", "test"};
  explicit Client(const std::string& ep) {
    demlab::bus::configure(s);
    // a guard against a hang, not a timing assertion: preparing the bed or holding a load can take
    // tens of seconds when the 2 cores are shared (CI runs two tests at a time); 10 s failed once there
    s.set(zmq::sockopt::rcvtimeo, 120000);
    s.connect(ep);
  }
  void raw(const std::string& bytes) { demlab::bus::send_frames(s, {bytes}); }
  pb::Envelope ask(pb::Envelope e) {
    if (e.seq() == 0) stamp.stamp(e);
    raw(e.SerializeAsString());
    std::vector<zmq::message_t> parts;
    pb::Envelope in;
    if (demlab::bus::recv_frames(s, parts)) in.ParseFromArray(parts[0].data(), static_cast<int>(parts[0].size()));
    return in;
  }
  pb::Envelope command(std::uint64_t id, const std::function<void(pb::Command&)>& f) {
    pb::Envelope e;
    e.mutable_command()->set_request_id(id);
    f(*e.mutable_command());
    return ask(e);
  }
};

TEST(CoSimulation, SolverRejectsBadFramesAndRefusesAnotherVersion) {
  Trio t;
  t.dir = fresh_dir("garbage");
  t.start_solver();
  Client c(t.control);
  // garbage, truncated and empty frames: each answered with an error reply, never a crash
  pb::Envelope no_body;
  c.stamp.stamp(no_body);
  const std::string valid = [&] {
    pb::Envelope e;
    e.mutable_command()->mutable_status();
    c.stamp.stamp(e);
    return e.SerializeAsString();
  }();
  for (const std::string& bad : {std::string("\x01\xff\xfe garbage"), std::string(), std::string(100, '\x0a'),
                                 valid.substr(0, valid.size() / 2), no_body.SerializeAsString()}) {
    c.raw(bad);
    std::vector<zmq::message_t> parts;
    ASSERT_TRUE(demlab::bus::recv_frames(c.s, parts)) << "no answer to a bad frame";
    pb::Envelope r;
    ASSERT_TRUE(r.ParseFromArray(parts[0].data(), static_cast<int>(parts[0].size())));
    ASSERT_TRUE(r.has_reply());
    EXPECT_FALSE(r.reply().ok());
    EXPECT_NE(r.reply().error().find("rejected"), std::string::npos) << r.reply().error();
  }
  pb::Envelope hello;
  hello.mutable_hello()->set_role("load-controller");
  c.stamp.stamp(hello);
  hello.set_schema_version(99);
  const pb::Envelope refusal = c.ask(hello);
  ASSERT_TRUE(refusal.has_hello_reply());
  EXPECT_FALSE(refusal.hello_reply().accepted());
  EXPECT_NE(refusal.hello_reply().reason().find("99"), std::string::npos) << refusal.hello_reply().reason();
  EXPECT_NE(refusal.hello_reply().reason().find("speaks 1"), std::string::npos);
  // a semantically bad command names the field
  const pb::Envelope bad = c.command(7, [](pb::Command& k) { k.mutable_apply_load()->set_load_kpa(-3); });
  ASSERT_TRUE(bad.has_reply());
  EXPECT_FALSE(bad.reply().ok());
  EXPECT_NE(bad.reply().error().find("load_kpa"), std::string::npos) << bad.reply().error();
  // still alive and answering
  const pb::Envelope st = c.command(8, [](pb::Command& k) { k.mutable_status(); });
  ASSERT_TRUE(st.has_reply());
  EXPECT_TRUE(st.reply().ok());
  EXPECT_EQ(st.reply().status().phase(), "idle");
  c.command(9, [](pb::Command& k) { k.mutable_shutdown(); });
  EXPECT_EQ(t.solver.wait(10s), 0);
}

TEST(CoSimulation, LoadStepsAreIdempotentByIndex) {
  Trio t;
  t.dir = fresh_dir("idem");
  t.start_solver();
  Client c(t.control);
  const std::string text = read(kTiny);
  auto r = c.command(1, [&](pb::Command& k) { k.mutable_configure()->set_scenario_text(text); });
  ASSERT_TRUE(r.reply().ok()) << r.reply().error();
  r = c.command(2, [](pb::Command& k) { k.mutable_prepare(); });
  ASSERT_TRUE(r.reply().ok()) << r.reply().error();
  auto load = [&](std::uint64_t id, std::uint32_t index, double p) {
    return c.command(id, [&](pb::Command& k) {
      auto* a = k.mutable_apply_load();
      a->set_index(index);
      a->set_load_kpa(p);
      a->mutable_hold()->set_chunk_steps(250);
      a->mutable_hold()->set_min_chunks(3);
      a->mutable_hold()->set_max_chunks(10);
      a->mutable_hold()->set_tolerance_m(1e-6);
    });
  };
  const pb::Envelope first = load(3, 0, 5.886);
  ASSERT_TRUE(first.reply().ok()) << first.reply().error();
  EXPECT_FALSE(first.reply().load_result().replayed());
  const pb::Envelope again = load(4, 0, 5.886);  // a retried command: answered, not applied twice
  ASSERT_TRUE(again.reply().ok());
  EXPECT_TRUE(again.reply().load_result().replayed());
  EXPECT_EQ(again.reply().load_result().step_end(), first.reply().load_result().step_end());
  EXPECT_EQ(again.reply().load_result().settlement_m(), first.reply().load_result().settlement_m());
  const pb::Envelope skip = load(5, 2, 20.0);
  EXPECT_FALSE(skip.reply().ok());
  EXPECT_NE(skip.reply().error().find("next load step is 1"), std::string::npos) << skip.reply().error();
  c.command(6, [](pb::Command& k) { k.mutable_shutdown(); });
  EXPECT_EQ(t.solver.wait(10s), 0);
}

TEST(CoSimulation, AnalyzerRejectsBadInputAndReportsOnAValidSnapshot) {
  const fs::path d = fresh_dir("anainput");
  zmq::context_t ctx(1);
  zmq::socket_t pub(ctx, zmq::socket_type::pub), sub(ctx, zmq::socket_type::sub);
  pub.bind("tcp://127.0.0.1:*");
  const std::string data = demlab::bus::last_endpoint(pub);
  const std::string chains = "ipc://" + (d / "chains.sock").string();
  Proc a = spawn({DEMLAB_ANALYZER_BIN, "--connect-data", data, "--bind", chains}, d / "analyzer.log");
  sub.set(zmq::sockopt::subscribe, "chains");
  sub.set(zmq::sockopt::rcvtimeo, 200);
  sub.connect(chains);
  std::this_thread::sleep_for(500ms);  // slow joiner: let both subscriptions land
  demlab::bus::Stamper st("dem-solver", "r1");
  // a loaded column of 5 grains with a foundation on top
  pb::Envelope pe;
  auto* f = pe.mutable_particles();
  f->set_frame_id(1);
  f->set_n(5);
  f->add_material_names("pdms");
  f->set_contact_chunks(1);
  f->set_contacts_total(6);
  f->set_foundation_z_m(0.02);
  pb::Envelope ce;
  auto* c = ce.mutable_contacts();
  c->set_frame_id(1);
  c->set_chunk_count(1);
  for (int k = 0; k < 5; ++k) {
    f->add_id(k + 1);
    f->add_material(0);
    f->add_radius(2e-3);
    f->add_position(0);
    f->add_position(0);
    f->add_position(2e-3 + 4e-3 * k);
  }
  auto contact = [&](int i, int j, double fz, double z) {
    c->add_i(i);
    c->add_j(j);
    c->add_force(0);
    c->add_force(0);
    c->add_force(fz);
    c->add_point(0);
    c->add_point(0);
    c->add_point(z);
    c->add_overlap(1e-5);
    c->add_normal_force(std::fabs(fz));
  };
  contact(0, -1, 1.0, 0.0);
  for (int k = 0; k < 4; ++k) contact(k + 1, k, 1.0, 4e-3 * (k + 1));
  contact(4, -6, -1.0, 0.02);
  st.stamp(pe);
  st.stamp(ce);
  pb::Envelope bad_index = ce;
  bad_index.mutable_contacts()->set_i(0, 99);  // names a particle the frame does not have
  const std::vector<std::vector<std::string>> garbage = {
      {"snapshot", "\x05garbage"}, {"snapshot"}, {"snapshot", pe.SerializeAsString()},  // no chunks
      {"snapshot", pe.SerializeAsString(), bad_index.SerializeAsString()}};
  for (int round = 0; round < 20; ++round) {
    for (const auto& g : garbage) demlab::bus::send_frames(pub, g);
    demlab::bus::send_frames(pub, {"snapshot", pe.SerializeAsString(), ce.SerializeAsString()});
    std::vector<zmq::message_t> parts;
    if (demlab::bus::recv_frames(sub, parts)) {
      pb::Envelope r;
      ASSERT_TRUE(r.ParseFromArray(parts[1].data(), static_cast<int>(parts[1].size())));
      ASSERT_TRUE(r.has_chains());
      EXPECT_EQ(r.chains().frame_id(), 1u);
      EXPECT_EQ(r.chains().contacts(), 4);
      EXPECT_FALSE(a.done()) << "the analyzer died";
      const std::string log = read(d / "analyzer.log");
      EXPECT_NE(log.find("rejected"), std::string::npos) << log;
      return;
    }
  }
  FAIL() << "no chain report; analyzer log:\n" << read(d / "analyzer.log");
}

}  // namespace

namespace {

// CURVE with a ZAP allow-list: an allowed client key gets in, an unknown key and a plain client do not.
TEST(CoSimulation, CurveRefusesClientsNotOnTheAllowList) {
  const fs::path d = fresh_dir("curve");
  const demlab::bus::KeyPair server = demlab::bus::generate_keypair(), good = demlab::bus::generate_keypair(),
                             bad = demlab::bus::generate_keypair();
  demlab::bus::write_keypair((d / "server.key").string(), server);
  std::ofstream(d / "allow.txt") << "# allowed\n" << good.public_key << "\n";
  Proc solver = spawn({DEMLAB_SOLVER_BIN, "--endpoints-file", (d / "ep").string(), "--curve-keys", (d / "server.key").string(),
                       "--curve-allow", (d / "allow.txt").string()},
                      d / "solver.log");
  const std::string control = endpoint(d / "ep", "control");
  ASSERT_FALSE(control.empty()) << read(d / "solver.log");
  auto hello = [&](const demlab::bus::KeyPair* client) {
    zmq::context_t ctx(1);
    zmq::socket_t s(ctx, zmq::socket_type::dealer);
    demlab::bus::configure(s);
    s.set(zmq::sockopt::linger, 0);
    s.set(zmq::sockopt::rcvtimeo, 2000);
    if (client) demlab::bus::make_curve_client(s, *client, server.public_key);
    s.connect(control);
    pb::Envelope e;
    e.mutable_hello()->set_role("load-controller");
    demlab::bus::Stamper st("load-controller", "");
    st.stamp(e);
    demlab::bus::send_frames(s, {e.SerializeAsString()}, true);
    std::vector<zmq::message_t> parts;
    pb::Envelope in;
    if (demlab::bus::recv_frames(s, parts) && in.ParseFromArray(parts[0].data(), static_cast<int>(parts[0].size())))
      return in.has_hello_reply() && in.hello_reply().accepted();
    return false;
  };
  EXPECT_TRUE(hello(&good));
  EXPECT_FALSE(hello(&bad));
  EXPECT_FALSE(hello(nullptr));
  const std::string log = read(d / "solver.log");
  EXPECT_NE(log.find("refused a client with public key " + bad.public_key), std::string::npos) << log;
}

TEST(CoSimulation, CurveRunEndToEnd) {
  const fs::path d = fresh_dir("curverun");
  ASSERT_EQ(run_demlab("run " + kTiny + " --out " + (d / "out").string() + " --curve --quiet", d / "run.log"), 0)
      << read(d / "run.log") << read(d / "out" / "logs" / "load-controller.log");
  EXPECT_EQ(read(d / "out" / "load_settlement.csv"), reference_table());
  EXPECT_NE(read(d / "out" / "summary.json").find("\"chain_reports_missing\": 0"), std::string::npos);
}

}  // namespace
