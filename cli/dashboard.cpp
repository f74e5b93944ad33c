// `demlab dashboard --connect-data EP [--connect-chains EP] [--results DIR] [--port 8765] [--bind 127.0.0.1]
//  [--token-file FILE] [--url-file FILE] [--curve-keys F --curve-server-key K]`: the live web page of a
// running co-simulation (dashboard/dashboard.hpp, docs/dashboard.md). Argument parsing only.
#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli/cli.hpp"
#include "dashboard/dashboard.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"

namespace demlab::cli {

namespace fs = std::filesystem;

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

// ---- `demlab run SCENARIO --dashboard [PORT]`: the dashboard as a fourth process beside the run

// run.cpp's process helpers
pid_t spawn(const std::vector<std::string>& argv, const fs::path& log);
int wait_child(pid_t pid, int timeout_ms);

int start_dashboard(const std::string& out_dir, const std::string& data, const std::string& chains, int port,
                      const std::vector<std::string>& curve_args) {
  const fs::path out = out_dir;
  const fs::path url_file = out / "logs" / "dashboard.url";
  fs::remove(url_file);
  std::error_code ec;
  const std::string self = fs::read_symlink("/proc/self/exe", ec).string();
  std::vector<std::string> argv{self, "dashboard", "--connect-data", data, "--connect-chains", chains, "--results",
                                fs::absolute(out).string(), "--port", std::to_string(port), "--url-file", url_file.string()};
  argv.insert(argv.end(), curve_args.begin(), curve_args.end());
  const pid_t pid = spawn(argv, out / "logs" / "dashboard.log");
  // the URL once it listens; a dashboard that cannot start (port in use) is a warning, never a lost run
  for (int k = 0; k < 200; ++k) {
    const std::string url = read_file_or_empty(url_file);
    if (!url.empty()) {
      std::printf("demlab run: dashboard at %s", url.c_str());
      std::fflush(stdout);
      return pid;
    }
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      std::fprintf(stderr, "demlab run: warning: the dashboard exited at start (see %s); the run goes on without it\n",
                   (out / "logs" / "dashboard.log").string().c_str());
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::fprintf(stderr, "demlab run: warning: the dashboard did not start (see %s); the run goes on without it\n",
               (out / "logs" / "dashboard.log").string().c_str());
  kill(pid, SIGKILL);
  wait_child(pid, 1000);
  return -1;
}

void stop_dashboard(int pid, int linger_ms) {
  if (pid <= 0) return;
  // let open pages read the verdict (the dashboard re-reads summary.json every second)
  std::this_thread::sleep_for(std::chrono::milliseconds(linger_ms));
  kill(pid, SIGTERM);
  wait_child(pid, 3000);
}

}  // namespace demlab::cli
