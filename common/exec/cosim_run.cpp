#include "exec/cosim_run.hpp"
#include "exec/plot_script.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bus/curve.hpp"
#include "bus/protocol.hpp"
#include "bus/socket.hpp"
#include "scenario/scenario.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"

namespace demlab::exec {


namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

fs::path self_dir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : p.parent_path();
}

}  // namespace

std::string find_program(const std::string& name) {
  std::vector<fs::path> dirs;
  if (const char* d = std::getenv("DEMLAB_BIN_DIR")) dirs.emplace_back(d);
  const fs::path here = self_dir();
  dirs.push_back(here);
  // the build tree: build/cli/demlab next to build/solver, build/controller, build/analyzer
  for (const char* sub : {"../solver", "../controller", "../analyzer"}) dirs.push_back(here / sub);
  for (const auto& d : dirs)
    if (fs::exists(d / name)) return fs::canonical(d / name).string();
  if (const char* path = std::getenv("PATH")) {
    std::stringstream ss(path);
    for (std::string d; std::getline(ss, d, ':');)
      if (!d.empty() && fs::exists(fs::path(d) / name)) return (fs::path(d) / name).string();
  }
  throw InputError("cannot find the program '" + name + "' (looked next to demlab, in the build tree and on PATH; set DEMLAB_BIN_DIR)");
}

pid_t spawn(const std::vector<std::string>& argv, const fs::path& log) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    std::fprintf(stderr, "cannot start %s\n", a[0]);
    _exit(127);
  }
  return pid;
}

std::string wait_endpoint(const fs::path& file, const std::string& key, pid_t pid, const std::string& who, int timeout_ms) {
  const std::int64_t t_end = bus::now_ms() + timeout_ms;
  while (bus::now_ms() < t_end) {
    std::ifstream f(file);
    for (std::string k, v; f >> k >> v;)
      if (k == key) return v;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid)
      throw std::runtime_error(who + " exited before it was ready (exit " + std::to_string(WEXITSTATUS(status)) + "); see its log");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  throw std::runtime_error(who + " did not report its endpoints within " + std::to_string(timeout_ms / 1000) + " s");
}

std::map<pid_t, long> g_peak_rss_kb;  // ru_maxrss of the children reaped so far

pid_t reap(pid_t pid, int* status, int flags) {
  struct rusage ru {};
  const pid_t r = wait4(pid, status, flags, &ru);
  if (r == pid) g_peak_rss_kb[pid] = ru.ru_maxrss;
  return r;
}

int wait_child(pid_t pid, int timeout_ms) {
  const std::int64_t t_end = bus::now_ms() + timeout_ms;
  int status = 0;
  while (bus::now_ms() < t_end) {
    if (reap(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  reap(pid, &status, 0);
  return 137;
}

// `demlab run --dashboard PORT`: `demlab dashboard` as a fourth process beside the run (its log and URL
// in OUT/logs); prints the URL. -1 (and a warning) when it could not start: a dashboard is never worth
// a lost run. stop_dashboard waits linger_ms first, so open pages get the verdict.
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

int run_cosim(const RunOptions& o) {
  const std::string path = o.path;
  const scn::Scenario sc = o.sc;
  const fs::path out = o.out;
  const bool resume = o.resume;
  const bool overwrite = o.overwrite;
  const bool quiet = o.quiet;
  const int threads = o.threads;
  const std::string transport = o.transport;
  const long snapshot_every = o.snapshot_every;
  const bool curve = o.curve;
  const bool no_figures = o.no_figures;
  const long dashboard_port = o.dashboard_port;
  if (curve && transport != "tcp") throw InputError("demlab run: --curve needs --transport tcp");
  if (transport != "tcp" && transport != "ipc")
    throw InputError("demlab run: --transport '" + transport + "'; use tcp (loopback) or ipc");
  const std::vector<double> ladder = scn::load_ladder(sc);
  if (!sc.foundation.enabled) throw InputError(path + ": [foundation] is disabled; `demlab run` needs a foundation to load");

  if (resume) {
    if (!fs::exists(out / "run_state.json"))
      throw InputError("demlab run --resume: " + out.string() + " holds no resumable run (no run_state.json)");
  } else if (fs::exists(out / "results.h5") && !overwrite) {
    throw InputError("demlab run: " + out.string() + " already holds a run; use --resume to continue it, --overwrite to replace it, or --out DIR");
  }
  fs::create_directories(out / "logs");
  const fs::path eps = out / "logs";
  for (const char* f : {"solver.endpoints", "analyzer.endpoints"}) fs::remove(eps / f);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const std::string solver_bin = find_program("dem-solver"), ctl_bin = find_program("load-controller"),
                    ana_bin = find_program("analyzer");
  std::string bind_c = "tcp://127.0.0.1:*", bind_d = "tcp://127.0.0.1:*", bind_a = "tcp://127.0.0.1:*";
  if (transport == "ipc") {
    const std::string base = "ipc:///tmp/demlab-" + std::to_string(getpid());
    bind_c = base + "-control";
    bind_d = base + "-data";
    bind_a = base + "-chains";
  }
  // --curve: a server key pair (solver and analyzer), a client key pair (controller, monitors), and the
  // allow-list of the two public keys; every TCP connection is then encrypted and authenticated
  std::vector<std::string> srv_curve, ana_curve, cli_curve;
  if (curve) {
    const fs::path kd = out / "keys";
    fs::create_directories(kd);
    const bus::KeyPair server = bus::generate_keypair(), client = bus::generate_keypair();
    bus::write_keypair((kd / "server.key").string(), server);
    bus::write_keypair((kd / "client.key").string(), client);
    std::ofstream((kd / "allow.txt").string()) << "# client public keys allowed in\n" << client.public_key << "\n" << server.public_key << "\n";
    srv_curve = {"--curve-keys", (kd / "server.key").string(), "--curve-allow", (kd / "allow.txt").string()};
    ana_curve = srv_curve;
    ana_curve.insert(ana_curve.end(), {"--curve-server-key", server.public_key});
    cli_curve = {"--curve-keys", (kd / "client.key").string(), "--curve-server-key", server.public_key};
  }
  std::vector<std::string> sargs{solver_bin, "--bind-control", bind_c, "--bind-data", bind_d, "--endpoints-file",
                                 (eps / "solver.endpoints").string(), "--lost-checkpoint",
                                 fs::absolute(out / "checkpoints" / "lost.ckpt").string()};
  sargs.insert(sargs.end(), srv_curve.begin(), srv_curve.end());
  const pid_t solver = spawn(sargs, out / "logs" / "dem-solver.log");
  const std::string control = wait_endpoint(eps / "solver.endpoints", "control", solver, "dem-solver", 20000);
  const std::string data = wait_endpoint(eps / "solver.endpoints", "data", solver, "dem-solver", 20000);
  std::vector<std::string> aargs{ana_bin, "--connect-data", data, "--bind", bind_a, "--endpoints-file",
                                 (eps / "analyzer.endpoints").string(), "--idle-exit-ms", "600000"};
  aargs.insert(aargs.end(), ana_curve.begin(), ana_curve.end());
  const pid_t analyzer = spawn(aargs, out / "logs" / "analyzer.log");
  const std::string chains = wait_endpoint(eps / "analyzer.endpoints", "chains", analyzer, "analyzer", 20000);
  std::vector<std::string> cargs{ctl_bin, fs::absolute(path).string(), "--connect-control", control, "--connect-data", data,
                                 "--connect-chains", chains, "--out", fs::absolute(out).string()};
  if (resume) cargs.push_back("--resume");
  cargs.insert(cargs.end(), cli_curve.begin(), cli_curve.end());
  if (threads > 0) cargs.insert(cargs.end(), {"--threads", std::to_string(threads)});
  if (snapshot_every > 0) cargs.insert(cargs.end(), {"--snapshot-every", std::to_string(snapshot_every)});
  const pid_t controller = spawn(cargs, out / "logs" / "load-controller.log");
  std::printf("demlab run: %s, %d load steps up to %.4g kPa; results in %s (logs in %s/logs)\n"
              "demlab run: watch it live with `demlab monitor %s --chains %s%s`\n", sc.name.c_str(),
              static_cast<int>(ladder.size()), ladder.back(), out.string().c_str(), out.string().c_str(), data.c_str(), chains.c_str(),
              curve ? (" --curve-keys " + (out / "keys" / "client.key").string() + " --curve-server-key " + (out / "keys" / "server.key").string()).c_str() : "");
  std::fflush(stdout);
  const int dashboard = dashboard_port >= 0 ? start_dashboard(out.string(), data, chains, static_cast<int>(dashboard_port), cli_curve) : -1;

  // progress from the solver's data socket
  zmq::context_t ctx(1);
  zmq::socket_t sub(ctx, zmq::socket_type::sub);
  bus::configure(sub);
  if (curve) bus::make_curve_client(sub, bus::read_keypair((out / "keys" / "client.key").string()),
                                    bus::read_keypair((out / "keys" / "server.key").string()).public_key);
  sub.set(zmq::sockopt::subscribe, "progress");
  sub.connect(data);
  const bool tty = isatty(1);
  const std::int64_t t0 = bus::now_ms();
  int last_index = -2;
  int code = -1;
  while (code < 0) {
    if (g_interrupted) {
      std::fprintf(stderr, "\ndemlab run: interrupted; stopping the processes (the results folder keeps every completed step)\n");
      for (pid_t p : {controller, analyzer, solver}) kill(p, SIGTERM);
      for (pid_t p : {controller, analyzer, solver}) wait_child(p, 5000);
      stop_dashboard(dashboard, 0);
      return 130;
    }
    int status = 0;
    if (reap(controller, &status, WNOHANG) == controller) {
      code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    if (!bus::poll_in({&sub}, std::chrono::milliseconds(200))[0]) continue;
    std::vector<zmq::message_t> parts;
    while (bus::recv_frames(sub, parts, true)) {
      if (parts.size() != 2 || quiet) continue;
      bus::pb::Envelope e;
      if (!bus::decode(parts[1].data(), parts[1].size(), e).ok || !e.has_progress()) continue;
      const auto& p = e.progress();
      const double el = (bus::now_ms() - t0) / 1000.0;
      const int k = p.load_index();
      const int width = 24;
      const int filled = k < 0 ? 0 : static_cast<int>(width * (k + 1) / static_cast<double>(ladder.size()));
      char bar[64];
      for (int q = 0; q < width; ++q) bar[q] = q < filled ? '#' : '.';
      bar[width] = 0;
      const double per_step = k > 0 ? el / (k + 1) : 0;
      char line[256];
      if (k < 0)
        std::snprintf(line, sizeof line, "%-9s %s  KE %.2e J  %.2e steps/s  %.0f s", p.phase().c_str(), bar,
                      p.kinetic_energy_j(), p.steps_per_s(), el);
      else
        std::snprintf(line, sizeof line, "[%s] load %d/%d %7.3f kPa  s %6.3f mm  chunk %2u/%u  %.2e steps/s  %.0f s (ETA to %.0f kPa <= %.0f s)",
                      bar, k + 1, static_cast<int>(ladder.size()), p.load_kpa(), 1e3 * p.settlement_m(), p.chunk(),
                      p.max_chunks(), p.steps_per_s(), el, ladder.back(), per_step * (ladder.size() - k - 1));
      if (tty) {
        std::printf("\r%-150s", line);
        std::fflush(stdout);
      } else if (k != last_index) {
        std::printf("%s\n", line);
        std::fflush(stdout);
      }
      last_index = k;
    }
  }
  if (tty && !quiet) std::printf("\n");
  // the controller sent shutdown to the solver; the analyzer ends on SIGTERM once its reports are out
  const int solver_code = wait_child(solver, code == 0 ? 10000 : 2000);
  kill(analyzer, SIGTERM);
  wait_child(analyzer, 5000);
  stop_dashboard(dashboard, 2500);
  std::ifstream log(out / "logs" / "load-controller.log");
  std::string last_error;
  for (std::string l; std::getline(log, l);)
    if (l.find("error") != std::string::npos) last_error = l;
  std::ifstream summary(out / "summary.json");
  {
    // peak memory of each process (getrusage of the reaped children), for the record
    std::ofstream r(out / "logs" / "resources.json");
    r << "{\"peak_rss_MB\": {\"dem-solver\": " << g_peak_rss_kb[solver] / 1024.0 << ", \"load-controller\": "
      << g_peak_rss_kb[controller] / 1024.0 << ", \"analyzer\": " << g_peak_rss_kb[analyzer] / 1024.0 << "}}\n";
    if (!quiet)
      std::printf("demlab run: peak memory: dem-solver %.0f MB, load-controller %.0f MB, analyzer %.0f MB\n", g_peak_rss_kb[solver] / 1024.0,
                  g_peak_rss_kb[controller] / 1024.0, g_peak_rss_kb[analyzer] / 1024.0);
  }
  if (code == 0 && !no_figures) {
    // the standard figures and the report; a missing plotting stack is a warning, never a failed run
    const int pc = run_plot_script({"all", out.string()}, true) == 0 ? run_plot_script({"report", out.string()}, true) : 1;
    if (pc != 0)
      std::fprintf(stderr, "demlab run: warning: figures not drawn (needs /usr/bin/python3 with python3-matplotlib, python3-h5py; scripts/install-deps.sh)\n");
  }
  if (code == 0) {
    std::stringstream ss;
    ss << summary.rdbuf();
    const std::string s = ss.str();
    std::printf("demlab run: done in %.0f s; %s/summary.json:\n%s", (bus::now_ms() - t0) / 1000.0, out.string().c_str(), s.c_str());
  } else {
    std::fprintf(stderr, "demlab run: load-controller exited with %d (solver %d)%s%s\n", code, solver_code,
                 last_error.empty() ? "" : ": ", last_error.c_str());
    std::fprintf(stderr, "demlab run: the results folder keeps every completed step; `demlab run %s --out %s --resume` continues\n",
                 path.c_str(), out.string().c_str());
  }
  return code;
}

}  // namespace demlab::exec
