// Command-line plumbing shared by the demlab subcommands.
#pragma once

#include <string>
#include <vector>

#include "exec/plot_script.hpp"
#include "util/args.hpp"

namespace demlab::cli {

using demlab::Args;

int default_threads();
int cmd_pack(const Args& args);
int cmd_bench(const Args& args);
int cmd_run(const Args& args);
int cmd_monitor(const Args& args);
int cmd_dashboard(const Args& args);
int cmd_bench_cosim(const Args& args);
int cmd_sweep(const Args& args);
int cmd_plot(const Args& args);
int cmd_report(const Args& args);
int cmd_gap(const Args& args);
int cmd_check(const Args& args);
int cmd_keygen(const Args& args);
using exec::run_plot_script;   // scripts/plot/demlab_plot.py (exec/plot_script.hpp)

}  // namespace demlab::cli
