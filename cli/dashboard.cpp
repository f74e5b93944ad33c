// `demlab dashboard --connect-data EP [--connect-chains EP] [--results DIR] [--port 8765] [--bind 127.0.0.1]
//  [--token-file FILE] [--url-file FILE] [--curve-keys F --curve-server-key K]`: the live web page of a
// running co-simulation (dashboard/dashboard.hpp, docs/dashboard.md). Argument parsing only.
#include "cli/cli.hpp"
#include "dashboard/dashboard.hpp"
#include "util/errors.hpp"

namespace demlab::cli {

int cmd_dashboard(const Args& args) {
  dash::DashboardOptions o;
  o.connect_data = args.option("--connect-data", "");
  o.connect_chains = args.option("--connect-chains", "");
  o.results_dir = args.option("--results", "");
  o.bind = args.option("--bind", o.bind);
  o.port = static_cast<int>(args.integer("--port", o.port));
  o.token_file = args.option("--token-file", "");
  o.url_file = args.option("--url-file", "");
  o.curve_keys = args.option("--curve-keys", "");
  o.curve_server_key = args.option("--curve-server-key", "");
  args.reject_unknown();
  if (o.connect_data.empty())
    throw InputError("demlab dashboard: --connect-data EP is required (the dem-solver's data socket; `demlab run` prints it)");
  return dash::run_dashboard(o);
}

}  // namespace demlab::cli
