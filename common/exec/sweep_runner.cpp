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

#include "exec/executor.hpp"
#include "exec/plot_script.hpp"
#include "exec/sweep_runner.hpp"
#include "core/physics.hpp"
#include "scenario/sweep.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json.hpp"
#include "util/json_read.hpp"
#include "util/version.hpp"

namespace demlab::exec {

namespace fs = std::filesystem;

namespace {

// A summary.json value as the aggregate table writes it: numbers with 10 digits, booleans as
// true/false, empty when absent.
std::string summary_cell(const JsonValue& j, const std::string& key) {
  const JsonValue* v = j.at(key);
  if (!v) return "";
  if (v->kind == JsonValue::Kind::kBool) return v->boolean ? "true" : "false";
  if (v->kind == JsonValue::Kind::kString) return v->string;
  if (!v->is_number()) return "";
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v->number);
  return b;
}

}  // namespace

int run_sweep(const SweepOptions& o) {
  const std::string& path = o.path;
  const int jobs = o.jobs;
  const std::string& executor = o.executor;
  const int retries = o.retries;
  const bool dry = o.dry;
  long threads = o.threads;
  const std::string& out_opt = o.out_opt;
  const std::string& partition = o.partition;
  const std::string& self = o.self;
  if (jobs < 1 || jobs > 256) throw InputError("demlab sweep: -j " + std::to_string(jobs) + "; allowed 1-256");
  if (retries < 0 || retries > 100) throw InputError("demlab sweep: --retries " + std::to_string(retries) + "; allowed 0-100");
  if (executor != "local" && executor != "slurm") throw InputError("demlab sweep: --executor '" + executor + "'; use local or slurm");
  const scn::Sweep sw = scn::load_sweep(path, dem::physics_fingerprint());
  const fs::path out = out_opt.empty() ? fs::path("results") / sw.name : fs::path(out_opt);
  if (threads <= 0) threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / jobs);

  std::printf("demlab sweep: %s: %zu cases (%s of %zu parameters) from %s, results in %s\n", sw.name.c_str(), sw.cases.size(),
              sw.combine.c_str(), sw.parameters.size(), sw.base_path.c_str(), out.string().c_str());
  fs::create_directories(out / "cases");
  std::map<std::string, CaseStatus> state;
  for (const auto& c : sw.cases) {
    const fs::path d = out / "cases" / c.id;
    fs::create_directories(d);
    if (!fs::exists(d / "scenario.toml") || read_file_or_empty(d / "scenario.toml") != c.scenario_text) write_atomic(d / "scenario.toml", c.scenario_text);
    state[c.id] = case_status(d);
  }

  auto write_outputs = [&] {
    JsonWriter m;
    m.begin_object();
    m.field("sweep", sw.name);
    m.field("sweep_file", fs::absolute(path).string());
    m.field("base", fs::absolute(sw.base_path).string());
    m.field("combine", sw.combine);
    m.field("software_version", std::string(DEMLAB_VERSION));
    m.field("commit", std::string(demlab::git_commit()));
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    m.field("host", std::string(host));
    m.field("executor", executor);
    m.field("updated_utc", utc_now());
    m.key("cases").begin_array();
    for (const auto& c : sw.cases) {
      const CaseStatus& s = state[c.id];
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
      JsonValue s;
      if (fs::exists(run / "summary.json")) {
        try {
          s = read_json_file((run / "summary.json").string());
        } catch (const InputError& e) {
          std::fprintf(stderr, "demlab sweep: warning: %s\n", e.what());
        }
      }
      t << "," << state[c.id].status << "," << summary_cell(s, "failure.detected") << "," << summary_cell(s, "failure.load_before_kPa")
        << "," << summary_cell(s, "failure.load_after_kPa") << "," << summary_cell(s, "failure.settlement_mm");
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
      t << "," << summary_cell(s, "last_load_kPa") << "," << summary_cell(s, "last_settlement_mm") << "," << summary_cell(s, "wall_time_s") << "\n";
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

  ExecConfig ec;
  ec.executor = executor;
  ec.jobs = jobs;
  ec.threads = static_cast<int>(threads);
  ec.retries = retries;
  ec.partition = partition;
  ec.self = self;
  ec.job_name = sw.name;
  execute_cases(out, todo, state, ec, write_outputs);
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

}  // namespace demlab::exec
