// Running many case folders: the executors shared by `demlab sweep` and `demlab gap`.
// A case folder ROOT/cases/<id>/ holds scenario.toml; `demlab run` writes its results to <id>/run/,
// and DONE is written atomically once the run's summary says complete. An interrupted case resumes
// from its checkpoints. Executors: a local process pool (`jobs` at once), or a Slurm job array
// (sbatch --array=0-K%jobs --wait; each task runs `demlab sweep --run-case DIR`).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace demlab::exec {

struct CaseStatus {
  std::string status = "pending";  // pending, running, done, failed
  int attempts = 0;                // over every invocation (the case's `attempts` file)
  int exit_code = -1;
  std::string started, ended;      // UTC
};

struct ExecConfig {
  std::string executor = "local";  // local | slurm
  int jobs = 1;                    // cases at once
  int threads = 1;                 // threads per case
  int retries = 1;                 // extra attempts per case in one invocation
  std::string partition;           // slurm partition (empty: the default)
  std::string self;                // path of the demlab binary
  std::string job_name = "demlab";
  bool figures = true;             // let `demlab run` draw its figures and report
  bool verbose = true;             // a line per started / finished case
};

// Runs one case folder with `demlab run` (resuming it if it was interrupted); writes DONE when complete.
int run_case_dir(const std::filesystem::path& dir, int threads, const std::string& self, bool figures = true);

// Reads a case's status from its folder (DONE marker, attempts file).
CaseStatus case_status(const std::filesystem::path& dir);

// Runs the cases `todo` (ids under root/cases/) with the chosen executor, updating `state` and calling
// on_change() after every change (to rewrite manifests). Returns when every case is done or failed.
void execute_cases(const std::filesystem::path& root, const std::vector<std::string>& todo,
                   std::map<std::string, CaseStatus>& state, const ExecConfig& cfg, const std::function<void()>& on_change);

// The cases to run once case `id` has ended (done, or failed with its retries spent): a chain of runs
// where each depends on the one before (a 1-D search). Ids already queued or running are not queued
// twice; `more` is called once per case that ends.
using MoreCases = std::function<std::vector<std::string>(const std::string& id)>;

// As above, and as each case ends, the cases `more` returns are run too: the local pool starts them as
// soon as a slot is free, so independent chains keep every slot busy; Slurm runs them as the next job
// array once the current one has ended. Returns when nothing is left to run.
void execute_cases(const std::filesystem::path& root, const std::vector<std::string>& todo,
                   std::map<std::string, CaseStatus>& state, const ExecConfig& cfg, const std::function<void()>& on_change,
                   const MoreCases& more);

}  // namespace demlab::exec
