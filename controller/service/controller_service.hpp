// load-controller as a service: owns the run. It configures and prepares the dem-solver, applies the
// loading program step by step (each held to equilibrium by the solver's hold rule), records the
// load-settlement table, detects bearing failure (core/loading.hpp), fetches a snapshot of every load
// step over the lossless control link and writes the results folder:
//   results.h5 (+ results.xmf), load_settlement.csv, summary.json, run_state.json, checkpoints/.
// The solver's liveness comes from its heartbeats on the data socket; a silent solver ends the run
// with exit code 4 and a message naming the load step in flight.
#pragma once

#include <string>

namespace demlab::ctl {

struct ControllerOptions {
  std::string scenario_path;
  std::string out_dir;
  std::string control;              // dem-solver ROUTER endpoint
  std::string data;                 // dem-solver PUB endpoint (heartbeats)
  std::string chains;               // analyzer PUB endpoint (optional)
  int threads = 0;                  // 0 = the scenario's value
  bool resume = false;
  // no heartbeat for this long = solver lost. 10 s was too short on a busy machine: 11 paper-size runs of
  // a diagnosis, on 2 cores shared with 4 other CPU-bound processes, were given up while alive
  int solver_timeout_ms = 60000;
  int connect_timeout_ms = 30000;   // handshake
  int chains_drain_ms = 3000;       // wait for the last chain reports at the end
  unsigned snapshot_every_steps = 0;
  std::string command_line;         // provenance
  std::string curve_keys;           // CURVE: this client's key pair file; empty = off
  std::string curve_server_key;     // CURVE: the servers' public key (Z85 or key file)
};

// Returns 0 when the run completed (failure detected or program exhausted), 4 when the solver was
// lost, 1 on other errors. Throws InputError for bad options or a bad scenario.
int run_controller(const ControllerOptions& opt);

}  // namespace demlab::ctl
