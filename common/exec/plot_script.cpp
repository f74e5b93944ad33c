#include "exec/plot_script.hpp"

#include <cstdlib>
#include <filesystem>

#include <sys/wait.h>

#include "util/errors.hpp"

#ifndef DEMLAB_SOURCE_DIR
#define DEMLAB_SOURCE_DIR "."
#endif

namespace demlab::exec {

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

}  // namespace demlab::exec
