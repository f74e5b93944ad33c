// load-controller: owns a run (see controller_service.hpp).
//   load-controller SCENARIO.toml --connect-control EP --connect-data EP [--connect-chains EP]
//                   --out DIR [--resume] [--threads T] [--solver-timeout-ms N] [--snapshot-every N]
#include <cstdio>

#include "service/controller_service.hpp"
#include "util/args.hpp"
#include "util/errors.hpp"

int main(int argc, char** argv) {
  try {
    const demlab::CommandSpec spec{"load-controller", "load-controller SCENARIO.toml --connect-control EP --connect-data EP [--connect-chains EP] --out DIR [--resume] [--threads T] [--solver-timeout-ms N] [--snapshot-every N]", "owns a run: the loading program, the equilibrium test of each step, failure detection, the results folder", {
        {"--connect-control", "EP", "the solver's control socket"},
        {"--connect-data", "EP", "the solver's data socket"},
        {"--connect-chains", "EP", "the analyzer's chain socket"},
        {"--connect-timeout-ms", "N", "how long to wait for the peers' handshakes [ms]"},
        {"--out", "DIR", "the results folder"},
        {"--resume", "", "continue from the folder's last checkpoint"},
        {"--threads", "T", "the solver's OpenMP threads"},
        {"--solver-timeout-ms", "N", "how long the solver may stay silent [ms]"},
        {"--snapshot-every", "N", "ask for a snapshot every N load steps"},
        {"--curve-keys", "KEYFILE", "this client's CURVE key pair"},
        {"--curve-server-key", "KEY", "the solver's public CURVE key"},
}};
    const demlab::Args a(spec, argc - 1, argv + 1);
    if (a.help()) {
      std::printf("%s", a.help_text().c_str());
      return 0;
    }
    demlab::ctl::ControllerOptions o;
    o.scenario_path = a.positional(0, "SCENARIO.toml");
    o.control = a.option("--connect-control", "");
    o.data = a.option("--connect-data", "");
    o.chains = a.option("--connect-chains", "");
    o.out_dir = a.option("--out", "");
    o.resume = a.flag("--resume");
    o.threads = static_cast<int>(a.integer("--threads", 0));
    o.solver_timeout_ms = static_cast<int>(a.integer("--solver-timeout-ms", o.solver_timeout_ms));
    o.connect_timeout_ms = static_cast<int>(a.integer("--connect-timeout-ms", o.connect_timeout_ms));
    o.snapshot_every_steps = static_cast<unsigned>(a.integer("--snapshot-every", 0));
    o.curve_keys = a.option("--curve-keys", "");
    o.curve_server_key = a.option("--curve-server-key", "");
    a.reject_unknown();
    if (o.out_dir.empty()) throw demlab::InputError("load-controller: --out DIR is required");
    for (int k = 0; k < argc; ++k) o.command_line += (k ? " " : "") + std::string(argv[k]);
    return demlab::ctl::run_controller(o);
  } catch (const demlab::InputError& e) {
    std::fprintf(stderr, "load-controller: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "load-controller: error: %s\n", e.what());
    return 1;
  }
}
