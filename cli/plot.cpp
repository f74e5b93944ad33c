// `demlab plot KIND DIR [...]` and `demlab report DIR [--out FILE]`: figures and the HTML report, drawn by
// scripts/plot/demlab_plot.py with Debian's python3-matplotlib (installed by scripts/install-deps.sh).
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "exec/plot_script.hpp"

namespace demlab::cli {

int cmd_plot(const Args& args) {
  const std::string kind = args.positional(0, "KIND (settlement, chains, photoelastic, strain, all, sweep)");
  const std::string dir = args.positional(1, "DIR (a demlab run or demlab sweep results folder)");
  std::vector<std::string> a{kind, dir};
  for (const char* k : {"--out", "--step", "--fringe-kPa"})
    if (args.has(k)) a.insert(a.end(), {k, args.option(k, "")});
  args.reject_unknown();
  return run_plot_script(a, false);
}

int cmd_report(const Args& args) {
  const std::string dir = args.positional(0, "DIR (a demlab run results folder)");
  std::vector<std::string> a{"report", dir};
  if (args.has("--out")) a.insert(a.end(), {"--out", args.option("--out", "")});
  args.reject_unknown();
  return run_plot_script(a, false);
}

}  // namespace demlab::cli
