// `demlab plot KIND DIR [...]` and `demlab report DIR [--out FILE]`: figures and the HTML report, drawn by
// scripts/plot/demlab_plot.py with Debian's python3-matplotlib (installed by scripts/install-deps.sh).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "cli/cli.hpp"
#include "util/errors.hpp"

#ifndef DEMLAB_SOURCE_DIR
#define DEMLAB_SOURCE_DIR "."
#endif

namespace demlab::cli {

namespace fs = std::filesystem;

std::string plot_script() {
  if (const char* e = std::getenv("DEMLAB_PLOT_SCRIPT")) return e;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec).parent_path();
  for (const fs::path& p : {fs::path(DEMLAB_SOURCE_DIR) / "scripts/plot/demlab_plot.py", exe / "demlab_plot.py",
                            exe / "../share/demlab/demlab_plot.py"})
    if (fs::exists(p)) return p.string();
  throw InputError("cannot find scripts/plot/demlab_plot.py (set DEMLAB_PLOT_SCRIPT)");
}

int run_plot_script(const std::vector<std::string>& args, bool quiet) {
  // Debian's interpreter, where python3-matplotlib lives (a pyenv python3 earlier on PATH would not have it)
  const char* py = std::getenv("DEMLAB_PYTHON") ? std::getenv("DEMLAB_PYTHON") : "/usr/bin/python3";
  std::string cmd = std::string("'") + py + "' '" + plot_script() + "'";
  for (const auto& a : args) cmd += " '" + a + "'";
  if (quiet) cmd += " > /dev/null";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : 1;
}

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
