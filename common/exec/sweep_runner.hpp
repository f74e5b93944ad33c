// `demlab sweep`: one `demlab run` case folder per parameter set of a sweep file, run by an executor
// (executor.hpp), with manifest.json (every case's parameters and status, rewritten on every change)
// and aggregate.csv (one row per case from its summary.json and load_settlement.csv). Resumable: a
// case whose folder says done is not run again (docs/sweep.md).
#pragma once

#include <string>

namespace demlab::exec {

struct SweepOptions {
  std::string path;          // the sweep file
  int jobs = 1;              // cases at once
  std::string executor = "local";   // local | slurm
  int retries = 1;           // extra attempts per case
  bool dry = false;          // list the cases, run nothing
  long threads = 0;          // threads per case (0: the cores / jobs)
  std::string out_opt;       // the sweep folder (empty: results/<name>)
  std::string partition;     // Slurm partition
  std::string self;          // the demlab binary each case runs
};

// Runs (or, dry, lists) the sweep. Returns 0 when every case is done, 5 when some failed.
// Throws InputError for a bad option value or sweep file.
int run_sweep(const SweepOptions& o);

}  // namespace demlab::exec
