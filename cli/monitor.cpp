// `demlab monitor ENDPOINT [--chains EP] [--count N] [--timeout-s S]`: a live terminal client of a
// running dem-solver's data socket (and, with --chains, the analyzer's reports). Any number can watch
// at once; a subscriber never slows the solver (PUB drops for a slow reader, and the monitor counts
// those gaps from the sequence numbers); joining late shows the state at the next chunk (progress is
// published after every chunk of every hold); leaving disturbs nothing.
#include "cli/cli.hpp"
#include "bus/monitor.hpp"

namespace demlab::cli {

int cmd_monitor(const Args& args) {
  const std::string ep = args.positional(0, "ENDPOINT (the dem-solver's data socket, e.g. tcp://127.0.0.1:5556)");
  const std::string chains = args.option("--chains", "");
  const long count = args.integer("--count", 0);
  const long timeout_s = args.integer("--timeout-s", 0);
  const std::string curve_keys = args.option("--curve-keys", "");
  const std::string curve_server = args.option("--curve-server-key", "");
  args.reject_unknown();
  bus::MonitorOptions o;
  o.ep = ep;
  o.chains = chains;
  o.count = count;
  o.timeout_s = timeout_s;
  o.curve_keys = curve_keys;
  o.curve_server = curve_server;
  return bus::run_monitor(o);
}

}  // namespace demlab::cli
