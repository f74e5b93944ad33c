// `demlab sweep SWEEP.toml [-j N] [--out DIR] [--executor local|slurm] [--retries R] [--threads T] [--dry-run]`
// One case folder per parameter set (out/cases/<name>-<hash of the resolved scenario>/), each run by
// `demlab run`. Resume skips cases with a DONE marker (written atomically once the run's summary says
// complete) and resumes interrupted ones from their checkpoints; a failing case is retried up to
// --retries times. manifest.json (provenance, every case's status) and aggregate.csv are rewritten
// atomically after every case. Executors: a local process pool (-j N at once), or a Slurm job array
// (`--executor slurm`: sbatch --array=0-K%N; each task runs `demlab sweep --run-case DIR`).
#include <string>

#include "cli/cli.hpp"
#include "exec/executor.hpp"
#include "exec/sweep_runner.hpp"

namespace demlab::cli {

namespace fs = std::filesystem;

int cmd_sweep(const Args& args) {
  // resolved once: a rebuild during a long sweep replaces the file, and /proc/self/exe then names a deleted one
  const std::string self = fs::canonical("/proc/self/exe").string();
  if (args.has("--run-case")) {  // one case, as a Slurm task or a pool worker runs it
    const fs::path dir = args.option("--run-case", "");
    const int threads = static_cast<int>(args.integer("--threads", 0));
    const bool figures = !args.flag("--no-figures");
    args.reject_unknown();
    return exec::run_case_dir(dir, threads, self, figures);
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
  exec::SweepOptions o;
  o.path = path;
  o.jobs = jobs;
  o.executor = executor;
  o.retries = retries;
  o.dry = dry;
  o.threads = threads;
  o.out_opt = out_opt;
  o.partition = partition;
  o.self = self;
  return exec::run_sweep(o);
}

}  // namespace demlab::cli
