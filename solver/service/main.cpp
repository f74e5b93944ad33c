// dem-solver: the DEM engine as a co-simulation service (see solver_service.hpp).
//   dem-solver [--bind-control EP] [--bind-data EP] [--endpoints-file F] [--run-id ID]
//              [--heartbeat-ms N] [--controller-timeout-ms N] [--orphan-exit-ms N] [--lost-checkpoint PATH]
//              [--curve-keys KEYFILE --curve-allow ALLOWFILE]   (CURVE encryption + client allow-list)
#include <cstdio>

#include "service/solver_service.hpp"
#include "util/args.hpp"
#include "util/errors.hpp"

int main(int argc, char** argv) {
  try {
    const demlab::CommandSpec spec{"dem-solver", "dem-solver [--bind-control EP] [--bind-data EP] [--endpoints-file F] [--run-id ID] [--heartbeat-ms N] [--controller-timeout-ms N] [--orphan-exit-ms N] [--lost-checkpoint PATH] [--curve-keys KEYFILE --curve-allow ALLOWFILE]", "the DEM engine as a co-simulation service: owns the particle state, answers commands, publishes snapshots", {
        {"--bind-control", "EP", "the control socket (ROUTER) to bind"},
        {"--bind-data", "EP", "the data socket (PUB) to bind"},
        {"--endpoints-file", "F", "write the bound endpoints here (for tcp://127.0.0.1:*)"},
        {"--run-id", "ID", "the run id every envelope carries"},
        {"--snapshot-hwm", "N", "snapshots queued per subscriber before the oldest is dropped"},
        {"--heartbeat-ms", "N", "heartbeat period [ms]"},
        {"--controller-timeout-ms", "N", "how long the controller may stay silent [ms]"},
        {"--orphan-exit-ms", "N", "exit when no controller has spoken for this long [ms]"},
        {"--lost-checkpoint", "PATH", "where to write a checkpoint when the controller is lost"},
        {"--curve-keys", "KEYFILE", "this server's CURVE key pair"},
        {"--curve-allow", "ALLOWFILE", "the clients' public CURVE keys allowed to connect"},
}};
    const demlab::Args a(spec, argc - 1, argv + 1);
    if (a.help()) {
      std::printf("%s", a.help_text().c_str());
      return 0;
    }
    demlab::solver::SolverOptions o;
    o.control_bind = a.option("--bind-control", o.control_bind);
    o.data_bind = a.option("--bind-data", o.data_bind);
    o.endpoints_file = a.option("--endpoints-file", "");
    o.run_id = a.option("--run-id", "");
    o.snapshot_hwm = static_cast<int>(a.integer("--snapshot-hwm", o.snapshot_hwm));
    o.heartbeat_ms = static_cast<int>(a.integer("--heartbeat-ms", o.heartbeat_ms));
    o.controller_timeout_ms = static_cast<int>(a.integer("--controller-timeout-ms", o.controller_timeout_ms));
    o.orphan_exit_ms = static_cast<int>(a.integer("--orphan-exit-ms", o.orphan_exit_ms));
    o.lost_checkpoint = a.option("--lost-checkpoint", "");
    o.curve_keys = a.option("--curve-keys", "");
    o.curve_allow = a.option("--curve-allow", "");
    a.reject_unknown();
    if (o.heartbeat_ms < 10 || o.controller_timeout_ms < o.heartbeat_ms)
      throw demlab::InputError("dem-solver: need --heartbeat-ms >= 10 and --controller-timeout-ms >= --heartbeat-ms");
    return demlab::solver::run_solver(o);
  } catch (const demlab::InputError& e) {
    std::fprintf(stderr, "dem-solver: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dem-solver: error: %s\n", e.what());
    return 1;
  }
}
