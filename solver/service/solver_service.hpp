// dem-solver as a service: owns the particle state, answers the load-controller's commands on a
// ROUTER socket and publishes progress, heartbeats and snapshots on a PUB socket.
//
//   control (ROUTER): Hello -> HelloReply (version check); Command -> Reply. Commands run one at a time;
//     during a long one (prepare, a load hold) the socket is still serviced between chunks: status
//     and heartbeats are answered, a repeated ApplyLoad for the running index re-targets its reply,
//     anything else gets "busy".
//   data (PUB): topics "progress" (every chunk), "heartbeat" (every heartbeat_ms), "snapshot" (a
//     ParticleFrame then its ContactChunks, one multipart message, at every load step and every
//     snapshot_every_steps), "event". Small send high-water mark: a slow subscriber loses snapshots
//     (it sees the seq gap), the solver never waits for it.
// Load steps are idempotent by index: an index already applied is answered from the record
// (replayed = true). When the controller falls silent for controller_timeout_ms, the solver writes a
// checkpoint (so `demlab run --resume` can continue) and waits for a controller to return; after
// orphan_exit_ms without one it exits.
#pragma once

#include <string>

namespace demlab::solver {

struct SolverOptions {
  std::string control_bind = "tcp://127.0.0.1:*";
  std::string data_bind = "tcp://127.0.0.1:*";
  std::string endpoints_file;        // written (atomically) with the bound endpoints, if set
  std::string run_id;                // default: generated
  int snapshot_hwm = 4;              // PUB send high-water mark [messages]
  int heartbeat_ms = 1000;
  int controller_timeout_ms = 5000;  // silence after which the solver checkpoints
  int orphan_exit_ms = 120000;       // silence after which the solver exits
  std::string lost_checkpoint;       // where to checkpoint when the controller is lost (default: none)
  std::string curve_keys;            // CURVE: this server's key pair file (both sockets); empty = off
  std::string curve_allow;           // CURVE: client public keys allowed in (required with curve_keys)
};

// Runs until Shutdown (returns 0) or until orphaned (returns 3). Throws InputError on bad options.
int run_solver(const SolverOptions& opt);

}  // namespace demlab::solver
