// `demlab run`: the three processes (dem-solver, analyzer, load-controller) started on this machine,
// a progress line fed by the solver's data socket, and one results folder (docs/results.md). The
// scenario is validated before any process starts.
#pragma once

#include <filesystem>
#include <string>

#include "scenario/scenario.hpp"

namespace demlab::exec {

struct RunOptions {
  std::string path;                 // the scenario file, as given
  scn::Scenario sc;                 // the scenario loaded from it (every error surfaced before any process starts)
  std::filesystem::path out;        // the results folder
  bool resume = false;              // continue the folder's run from its last checkpoint
  bool overwrite = false;           // replace an existing results folder
  bool quiet = false;               // print nothing but errors
  int threads = 0;                  // the solver's OpenMP threads (0: its default)
  std::string transport = "tcp";    // tcp (loopback) | ipc
  long snapshot_every = 0;          // a snapshot every K load steps (0: the scenario's)
  bool curve = false;               // CURVE-encrypted sockets with fresh keys
  bool no_figures = false;          // skip figures and report.html
  long dashboard_port = -1;         // start `demlab dashboard` on this port beside the run (0: any free one; -1: none)
};

// Path of a demlab program (dem-solver, load-controller, analyzer): DEMLAB_BIN_DIR, next to the running
// binary, the build tree, then PATH. InputError if not found.
std::string find_program(const std::string& name);

// Runs the co-simulation to its end. Exit status: the load-controller's (0 = run complete, 4 = solver
// lost, 2 = bad input, 1 = other error).
int run_cosim(const RunOptions& o);

}  // namespace demlab::exec
