// A live terminal client of a running dem-solver's data socket (and of the analyzer's reports), what
// `demlab monitor` runs. Any number can watch at once; a subscriber never slows the solver (PUB drops
// for a slow reader, and the monitor counts those gaps from the sequence numbers).
#pragma once

#include <string>

namespace demlab::bus {

struct MonitorOptions {
  std::string ep;             // the dem-solver's data socket (PUB), e.g. tcp://127.0.0.1:5556
  std::string chains;         // the analyzer's report socket, or empty
  long count = 0;             // stop after this many messages (0: until the run ends)
  long timeout_s = 0;         // stop when nothing arrives for this long [s] (0: never)
  std::string curve_keys;     // this client's CURVE key file, or empty
  std::string curve_server;   // the solver's public CURVE key
};

// Subscribes and prints until the run ends, `count` messages, or `timeout_s` of silence. Exit status 0,
// or 3 when it timed out before anything arrived.
int run_monitor(const MonitorOptions& o);

}  // namespace demlab::bus
