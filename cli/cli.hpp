// Command-line plumbing shared by the demlab subcommands.
#pragma once

#include <string>
#include <vector>

#include "util/args.hpp"

namespace demlab::cli {

using demlab::Args;

int default_threads();
int cmd_pack(const Args& args);
int cmd_bench(const Args& args);
int cmd_run(const Args& args);
int cmd_monitor(const Args& args);
int cmd_bench_cosim(const Args& args);
int cmd_sweep(const Args& args);
int cmd_plot(const Args& args);
int cmd_report(const Args& args);
int cmd_gap(const Args& args);
int cmd_check(const Args& args);
int cmd_keygen(const Args& args);
// Runs scripts/plot/demlab_plot.py with the given arguments; returns its exit status.
int run_plot_script(const std::vector<std::string>& args, bool quiet);
// Path of a demlab program (dem-solver, load-controller, analyzer): DEMLAB_BIN_DIR, next to demlab,
// the build tree, then PATH. InputError if not found.
std::string find_program(const std::string& name);

}  // namespace demlab::cli
