// The figures and HTML reports are drawn by scripts/plot/demlab_plot.py with Debian's
// python3-matplotlib (scripts/install-deps.sh); this finds and runs it.
#pragma once

#include <string>
#include <vector>

namespace demlab::exec {

// The script: DEMLAB_PLOT_SCRIPT, the source tree's scripts/plot/, or beside the demlab binary.
// InputError when none exists.
std::string plot_script();
// Runs the script with these arguments under DEMLAB_PYTHON (default /usr/bin/python3); returns its exit status.
int run_plot_script(const std::vector<std::string>& args, bool quiet);

}  // namespace demlab::exec
