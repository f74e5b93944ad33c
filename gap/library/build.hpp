// `demlab gap library build` and `demlab gap library info` (docs/gap-library.md): the response
// library's runs made through the diagnosis's run cache and the sweep executors (a local pool or
// Slurm job arrays), each exported into the library as it ends, so a build killed at any point
// resumes where it stopped, and a library part-built is readable.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "exec/executor.hpp"

namespace demlab::gap::library {

struct BuildOptions {
  std::string scenario_path;
  std::filesystem::path out;           // the library
  std::filesystem::path cache;         // the case folders (empty: out/cache)
  int seeds = 8;                       // the candidates' packing seeds
  int baseline_seeds = 0;              // the baseline's (0: 3 x seeds)
  std::vector<std::string> candidates; // names to include (empty: the whole catalogue)
  exec::ExecConfig exec;
};

// Builds (or resumes) the library; its exit status. InputError for a scenario that is not the one
// the library was started from.
int build_library(const BuildOptions& o);

// Prints what a library covers: its scenario, physics, seeds, load cap, every candidate's
// magnitudes with how many seeds each has, and its cost.
int print_library_info(const std::filesystem::path& lib);

}  // namespace demlab::gap::library
