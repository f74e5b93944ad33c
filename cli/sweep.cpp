// `demlab sweep SWEEP.toml [-j N] [--out DIR] [--executor local|slurm] [--retries R] [--threads T] [--dry-run]`
// One case folder per parameter set (out/cases/<name>-<hash of the resolved scenario>/), each run by
// `demlab run`. Resume skips cases with a DONE marker (written atomically once the run's summary says
// complete) and resumes interrupted ones from their checkpoints; a failing case is retried up to
// --retries times. manifest.json (provenance, every case's status) and aggregate.csv are rewritten
// atomically after every case. Executors: a local process pool (-j N at once), or a Slurm job array
// (`--executor slurm`: sbatch --array=0-K%N; each task runs `demlab sweep --run-case DIR`).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include "cli/cli.hpp"
#include "scenario/sweep.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json.hpp"

#ifndef DEMLAB_VERSION
#define DEMLAB_VERSION "0.0.0"
#endif
#ifndef DEMLAB_GIT_COMMIT
#define DEMLAB_GIT_COMMIT "unknown"
#endif

namespace demlab::cli {

namespace fs = std::filesystem;

namespace {

std::string json_field(const std::string& s, const std::string& key) {
  const auto p = s.find("\"" + key + "\"");
  if (p == std::string::npos) return "";
  auto q = s.find(':', p) + 1;
  while (q < s.size() && s[q] == ' ') ++q;
  if (q < s.size() && s[q] == '"') return s.substr(q + 1, s.find('"', q + 1) - q - 1);
  return s.substr(q, s.find_first_of(",}\n", q) - q);
}

struct CaseState {
  std::string status = "pending";  // pending, running, done, failed
  int attempts = 0;
  int exit_code = -1;
  std::string started, ended;
};

// Runs one case folder with `demlab run` (resuming it if it was interrupted) and writes DONE when complete.
int run_case_dir(const fs::path& dir, int threads, const std::string& self) {
  const fs::path run = dir / "run";
  std::vector<std::string> argv{self, "run", (dir / "scenario.toml").string(), "--out",
                                run.string(), "--quiet"};
  argv.push_back(fs::exists(run / "run_state.json") ? "--resume" : "--overwrite");
  if (threads > 0) argv.insert(argv.end(), {"--threads", std::to_string(threads)});
  std::string cmd;
  for (const auto& a : argv) cmd += "'" + a + "' ";
  cmd += ">> '" + (dir / "run.log").string() + "' 2>&1";
  const int st = std::system(cmd.c_str());
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  if (code == 0 && json_field(read_file_or_empty(run / "summary.json"), "complete") == "true") write_atomic(dir / "DONE", utc_now() + "\n");
  return code;
}

}  // namespace

int cmd_sweep(const Args& args) {
  // resolved once: a rebuild during a long sweep replaces the file, and /proc/self/exe then names a deleted one
  const std::string self = fs::canonical("/proc/self/exe").string();
  if (args.has("--run-case")) {  // one case, as a Slurm task or a pool worker runs it
    const fs::path dir = args.option("--run-case", "");
    const int threads = static_cast<int>(args.integer("--threads", 0));
    args.reject_unknown();
    return run_case_dir(dir, threads, self);
  }
  const std::string path = args.positional(0, "SWEEP.toml");
  const int jobs = static_cast<int>(args.integer("--jobs", 1));
  const std::string executor = args.option("--executor", "local");
  const int retries = static_cast<int>(args.integer("--retries", 1));
  const bool dry = args.flag("--dry-run");
  long threads = args.integer("--threads", 0);
  std::string out_opt = args.option("--out", "");
  const std::string partition = args.option("--partition", "");
  args.reject_unknown();
  if (jobs < 1 || jobs > 256) throw InputError("demlab sweep: -j " + std::to_string(jobs) + "; allowed 1-256");
  if (retries < 0 || retries > 100) throw InputError("demlab sweep: --retries " + std::to_string(retries) + "; allowed 0-100");
  if (executor != "local" && executor != "slurm") throw InputError("demlab sweep: --executor '" + executor + "'; use local or slurm");
  const scn::Sweep sw = scn::load_sweep(path, DEMLAB_VERSION);
  const fs::path out = out_opt.empty() ? fs::path("results") / sw.name : fs::path(out_opt);
  if (threads <= 0) threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / jobs);

  std::printf("demlab sweep: %s: %zu cases (%s of %zu parameters) from %s, results in %s\n", sw.name.c_str(), sw.cases.size(),
              sw.combine.c_str(), sw.parameters.size(), sw.base_path.c_str(), out.string().c_str());
  fs::create_directories(out / "cases");
  std::map<std::string, CaseState> state;
  for (const auto& c : sw.cases) {
    const fs::path d = out / "cases" / c.id;
    fs::create_directories(d);
    if (!fs::exists(d / "scenario.toml") || read_file_or_empty(d / "scenario.toml") != c.scenario_text) write_atomic(d / "scenario.toml", c.scenario_text);
    CaseState s;
    if (fs::exists(d / "DONE")) s.status = "done";
    const std::string a = read_file_or_empty(d / "attempts");
    s.attempts = a.empty() ? 0 : std::atoi(a.c_str());
    state[c.id] = s;
  }

  auto write_outputs = [&] {
    JsonWriter m;
    m.begin_object();
    m.field("sweep", sw.name);
    m.field("sweep_file", fs::absolute(path).string());
    m.field("base", fs::absolute(sw.base_path).string());
    m.field("combine", sw.combine);
    m.field("software_version", std::string(DEMLAB_VERSION));
    m.field("commit", std::string(DEMLAB_GIT_COMMIT));
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    m.field("host", std::string(host));
    m.field("executor", executor);
    m.field("updated_utc", utc_now());
    m.key("cases").begin_array();
    for (const auto& c : sw.cases) {
      const CaseState& s = state[c.id];
      m.begin_object();
      m.field("id", c.id);
      m.key("parameters").begin_object();
      for (const auto& [k, v] : c.assignment) m.field(k, v);
      m.end_object();
      m.field("status", s.status);
      m.field("attempts", s.attempts);
      m.field("exit_code", s.exit_code);
      m.field("started_utc", s.started);
      m.field("ended_utc", s.ended);
      m.end_object();
    }
    m.end_array();
    m.end_object();
    write_atomic(out / "manifest.json", m.str() + "\n");
    // aggregate table
    std::ostringstream t;
    t << "case";
    for (const auto& p : sw.parameters) t << "," << p.label;
    t << ",status,failure_detected,failure_load_before_kPa,failure_load_after_kPa,failure_settlement_mm";
    for (double p : sw.settlement_at_kPa) t << ",settlement_mm_at_" << p << "_kPa";
    t << ",last_load_kPa,last_settlement_mm,wall_time_s\n";
    for (const auto& c : sw.cases) {
      t << c.id;
      for (const auto& [k, v] : c.assignment) t << "," << v;
      const fs::path run = out / "cases" / c.id / "run";
      const std::string s = read_file_or_empty(run / "summary.json");
      t << "," << state[c.id].status << "," << json_field(s, "detected") << "," << json_field(s, "load_before_kPa") << ","
        << json_field(s, "load_after_kPa") << "," << json_field(s, "settlement_mm");
      // settlements at the chosen loads, from the case's CSV
      std::map<long, std::string> at;
      std::ifstream csv(run / "load_settlement.csv");
      std::string line;
      std::getline(csv, line);
      while (std::getline(csv, line)) {
        std::stringstream ls(line);
        std::string step, load, settle;
        std::getline(ls, step, ',');
        std::getline(ls, load, ',');
        std::getline(ls, settle, ',');
        at[std::lround(std::atof(load.c_str()) * 1000)] = settle;
      }
      for (double p : sw.settlement_at_kPa) {
        const auto it = at.find(std::lround(p * 1000));
        t << "," << (it == at.end() ? "" : it->second);
      }
      t << "," << json_field(s, "last_load_kPa") << "," << json_field(s, "last_settlement_mm") << "," << json_field(s, "wall_time_s") << "\n";
    }
    write_atomic(out / "aggregate.csv", t.str());
  };
  write_outputs();
  std::vector<std::string> todo;
  for (const auto& c : sw.cases)
    if (state[c.id].status != "done") todo.push_back(c.id);
  std::printf("demlab sweep: %zu done, %zu to run (%s, %d at once, %ld thread(s) each)\n", sw.cases.size() - todo.size(), todo.size(),
              executor.c_str(), jobs, threads);
  if (dry) {
    for (const auto& c : sw.cases) {
      std::printf("  %s  %-7s", c.id.c_str(), state[c.id].status.c_str());
      for (const auto& [k, v] : c.assignment) std::printf("  %s = %s", k.c_str(), v.c_str());
      std::printf("\n");
    }
    return 0;
  }

  if (executor == "slurm") {
    // a job array over the cases still to run; each task runs one case folder
    fs::create_directories(out / "slurm");
    std::ostringstream list;
    for (const auto& id : todo) list << fs::absolute(out / "cases" / id).string() << "\n";
    write_atomic(out / "slurm" / "cases.txt", list.str());
    std::ostringstream sh;
    sh << "#!/bin/bash\n#SBATCH --job-name=" << sw.name << "\n#SBATCH --array=0-" << (todo.empty() ? 0 : todo.size() - 1) << "%" << jobs
       << "\n#SBATCH --cpus-per-task=" << threads << "\n#SBATCH --output=" << fs::absolute(out / "slurm").string() << "/task_%a.log\n";
    if (!partition.empty()) sh << "#SBATCH --partition=" << partition << "\n";
    sh << "dir=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " << fs::absolute(out / "slurm" / "cases.txt").string() << ")\n"
       << "exec " << self << " sweep --run-case \"$dir\" --threads " << threads << "\n";
    write_atomic(out / "slurm" / "array.sh", sh.str());
    if (todo.empty()) return 0;
    const std::string cmd = "sbatch --parsable --wait " + (out / "slurm" / "array.sh").string() + " > " + (out / "slurm" / "sbatch.out").string() + " 2>&1";
    std::printf("demlab sweep: submitting %s\n", (out / "slurm" / "array.sh").string().c_str());
    std::fflush(stdout);
    for (const auto& id : todo) {
      state[id].status = "running";
      state[id].started = utc_now();
    }
    write_outputs();
    const int st = std::system(cmd.c_str());
    for (const auto& id : todo) {
      CaseState& s = state[id];
      s.attempts += 1;
      write_atomic(out / "cases" / id / "attempts", std::to_string(s.attempts) + "\n");
      s.status = fs::exists(out / "cases" / id / "DONE") ? "done" : "failed";
      s.ended = utc_now();
    }
    write_outputs();
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0)
      std::fprintf(stderr, "demlab sweep: sbatch ended with status %d; see %s\n", WIFEXITED(st) ? WEXITSTATUS(st) : -1,
                   (out / "slurm" / "sbatch.out").string().c_str());
  } else {
    std::map<pid_t, std::string> running;
    std::map<std::string, int> tries;  // attempts in this invocation (the cap); `attempts` counts all of them
    std::size_t next = 0;
    std::vector<std::string> queue = todo;
    while (next < queue.size() || !running.empty()) {
      while (running.size() < static_cast<std::size_t>(jobs) && next < queue.size()) {
        const std::string id = queue[next++];
        CaseState& s = state[id];
        if (tries[id] > retries) {
          s.status = "failed";
          continue;
        }
        tries[id] += 1;
        s.attempts += 1;
        write_atomic(out / "cases" / id / "attempts", std::to_string(s.attempts) + "\n");
        s.status = "running";
        s.started = utc_now();
        const pid_t pid = fork();
        if (pid == 0) _exit(run_case_dir(out / "cases" / id, static_cast<int>(threads), self));
        running[pid] = id;
        std::printf("demlab sweep: started %s (attempt %d)\n", id.c_str(), s.attempts);
        std::fflush(stdout);
        write_outputs();
      }
      int st = 0;
      const pid_t pid = wait(&st);
      if (pid < 0) break;
      const auto it = running.find(pid);
      if (it == running.end()) continue;
      const std::string id = it->second;
      running.erase(it);
      CaseState& s = state[id];
      s.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      s.ended = utc_now();
      if (fs::exists(out / "cases" / id / "DONE")) {
        s.status = "done";
      } else if (tries[id] <= retries) {
        s.status = "pending";
        queue.push_back(id);  // retry
      } else {
        s.status = "failed";
      }
      std::printf("demlab sweep: %s %s (exit %d)\n", id.c_str(), s.status.c_str(), s.exit_code);
      std::fflush(stdout);
      write_outputs();
    }
  }
  int failed = 0, done = 0;
  for (const auto& [id, s] : state) {
    failed += s.status == "failed";
    done += s.status == "done";
  }
  if (done > 0 && (run_plot_script({"sweep", out.string()}, true) != 0 || run_plot_script({"report", out.string()}, true) != 0))
    std::fprintf(stderr, "demlab sweep: warning: settlement.png not drawn (needs python3-matplotlib)\n");
  std::printf("demlab sweep: %d of %zu cases done, %d failed; %s/{aggregate.csv,settlement.png,report.html}\n", done, sw.cases.size(),
              failed, out.string().c_str());
  return failed ? 5 : 0;
}

}  // namespace demlab::cli
