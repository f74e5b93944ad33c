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
int cmd_dashboard(const Args& args);
// `demlab run --dashboard PORT`: starts `demlab dashboard` beside the run (its log and URL in OUT/logs),
// prints the URL; -1 (and a warning) when it could not start. stop_dashboard waits linger_ms first, so
// open pages get the verdict.
int start_dashboard(const std::string& out, const std::string& data, const std::string& chains, int port,
                    const std::vector<std::string>& curve_args);
void stop_dashboard(int pid, int linger_ms);
int cmd_bench_cosim(const Args& args);
int cmd_sweep(const Args& args);
int cmd_plot(const Args& args);
int cmd_report(const Args& args);
int cmd_gap(const Args& args);
// Runs scripts/plot/demlab_plot.py with the given arguments; returns its exit status.
int run_plot_script(const std::vector<std::string>& args, bool quiet);
// Path of a demlab program (dem-solver, load-controller, analyzer): DEMLAB_BIN_DIR, next to demlab,
// the build tree, then PATH. InputError if not found.
std::string find_program(const std::string& name);

}  // namespace demlab::cli
