// analyzer as a service: subscribes to the dem-solver's snapshots, builds the force-chain graph of
// each (core/chains.hpp) and publishes one ChainReport per snapshot on its own PUB socket (topic
// "chains"). It may fall behind and skip snapshots (they are counted, from frame ids); it never slows
// the solver. Killed and restarted, it rejoins at the next snapshot and reports the frames it missed.
#pragma once

#include <string>

namespace demlab::ana {

struct AnalyzerOptions {
  std::string connect_data;              // dem-solver PUB endpoint
  std::string bind = "tcp://127.0.0.1:*";// chain reports
  std::string endpoints_file;
  double alpha_deg = 45;
  bool stress_filter = true;
  int heartbeat_ms = 1000;
  int idle_exit_ms = 0;                  // exit after this long without any solver message (0 = never)
  int delay_ms = 0;                      // test hook: sleep per snapshot (a slow analyzer)
  std::string curve_keys;                // CURVE: key pair (client of the solver, server of the reports)
  std::string curve_allow;               // CURVE: clients allowed on the report socket
  std::string curve_server_key;          // CURVE: the solver's public key
};

int run_analyzer(const AnalyzerOptions& opt);

}  // namespace demlab::ana
