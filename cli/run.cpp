// `demlab run SCENARIO.toml [--out DIR] [--resume] [--overwrite] [--threads T] [--tcp|--ipc] [--quiet]`
// Starts the three processes on this machine (dem-solver, analyzer, load-controller), shows a progress
// line fed by the solver's data socket, and leaves one results folder (docs/results.md).
// The scenario is validated before any process starts. Exit code: the load-controller's (0 = run
// complete, 4 = solver lost, 2 = bad input, 1 = other error).
#include <filesystem>
#include <string>

#include "cli/cli.hpp"
#include "exec/cosim_run.hpp"
#include "util/errors.hpp"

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
  const long dashboard_port = args.integer("--dashboard", -1);  // demlab_main turns a bare --dashboard into 8765
  args.reject_unknown();
  if (args.has("--dashboard") && (dashboard_port < 0 || dashboard_port > 65535))
    throw InputError("demlab run: --dashboard " + std::to_string(dashboard_port) + ": give a port 1-65535, 0 for any free one, or none for 8765");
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
  o.dashboard_port = dashboard_port;
  return exec::run_cosim(o);
}

}  // namespace demlab::cli
