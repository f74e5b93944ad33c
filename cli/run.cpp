// `demlab run SCENARIO.toml [--out DIR] [--resume] [--overwrite] [--threads T] [--tcp|--ipc] [--quiet]`
// Starts the three processes on this machine (dem-solver, analyzer, load-controller), shows a progress
// line fed by the solver's data socket, and leaves one results folder (docs/results.md).
// The scenario is validated before any process starts. Exit code: the load-controller's (0 = run
// complete, 4 = solver lost, 2 = bad input, 1 = other error).
#include <filesystem>
#include <string>

#include "cli/cli.hpp"
#include "exec/cosim_run.hpp"

namespace demlab::cli {

namespace fs = std::filesystem;

int cmd_run(const Args& args) {
  const std::string path = args.positional(0, "SCENARIO.toml");
  const scn::Scenario sc = scn::load_scenario(path);  // every scenario error surfaces here, before any process
  const fs::path out = args.option("--out", sc.output_dir);
  const bool resume = args.flag("--resume");
  const bool overwrite = args.flag("--overwrite");
  const bool quiet = args.flag("--quiet");
  const int threads = static_cast<int>(args.integer("--threads", 0));
  const std::string transport = args.option("--transport", "tcp");
  const long snapshot_every = args.integer("--snapshot-every", 0);
  const bool curve = args.flag("--curve");
  const bool args_no_figures_ = args.flag("--no-figures");
  args.reject_unknown();
  exec::RunOptions o;
  o.path = path;
  o.sc = sc;
  o.out = out;
  o.resume = resume;
  o.overwrite = overwrite;
  o.quiet = quiet;
  o.threads = threads;
  o.transport = transport;
  o.snapshot_every = snapshot_every;
  o.curve = curve;
  o.no_figures = args_no_figures_;
  return exec::run_cosim(o);
}

}  // namespace demlab::cli
