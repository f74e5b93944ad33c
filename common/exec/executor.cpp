#include "exec/executor.hpp"

#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json_read.hpp"

namespace demlab::exec {

namespace fs = std::filesystem;

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_stop(int sig) { g_stop = sig; }
// in a case's process (the leader of its own group): pass a stop on to the run, once
void forward_to_group(int) {
  struct sigaction ign {};
  ign.sa_handler = SIG_IGN;
  sigaction(SIGTERM, &ign, nullptr);
  kill(0, SIGTERM);
}
}  // namespace

int run_case_dir(const fs::path& dir, int threads, const std::string& self, bool figures) {
  // One process at a time per case folder: two invocations on one cache (or a run left behind by a
  // killed one) would otherwise write the same folder at once. The lock is inherited by the run's
  // processes, so it holds until the last of them ends, and the kernel drops it when they do.
  const fs::path lock = dir / "lock";
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  struct Closer {
    int fd;
    ~Closer() { if (fd >= 0) ::close(fd); }   // held until DONE is written, so a waiter sees it
  } closer{fd};
  if (fd < 0) {
    std::fprintf(stderr, "demlab: cannot open %s: %s\n", lock.string().c_str(), std::strerror(errno));
    return 1;
  }
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    std::fprintf(stderr, "demlab: %s is being run by another process; waiting for it to end\n", dir.string().c_str());
    if (flock(fd, LOCK_EX) != 0) {
      std::fprintf(stderr, "demlab: cannot lock %s: %s\n", lock.string().c_str(), std::strerror(errno));
      return 1;
    }
  }
  if (fs::exists(dir / "DONE")) return 0;   // finished by the process we waited for
  const fs::path run = dir / "run";
  std::vector<std::string> argv{self, "run", (dir / "scenario.toml").string(), "--out", run.string(), "--quiet"};
  argv.push_back(fs::exists(run / "run_state.json") ? "--resume" : "--overwrite");
  if (threads > 0) argv.insert(argv.end(), {"--threads", std::to_string(threads)});
  if (!figures) argv.push_back("--no-figures");
  std::string cmd;
  for (const auto& a : argv) cmd += "'" + a + "' ";
  cmd += ">> '" + (dir / "run.log").string() + "' 2>&1";
  const int st = std::system(cmd.c_str());
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  if (code != 0 || !fs::exists(run / "summary.json")) return code;
  try {
    if (read_json_file((run / "summary.json").string()).bool_or("complete", false)) write_atomic(dir / "DONE", utc_now() + "\n");
  } catch (const InputError& e) {  // a corrupt summary: the case is not done, and says why
    std::fprintf(stderr, "demlab: %s: %s; the case is not marked done\n", dir.string().c_str(), e.what());
    return 1;
  }
  return code;
}

CaseStatus case_status(const fs::path& dir) {
  CaseStatus s;
  if (fs::exists(dir / "DONE")) s.status = "done";
  const std::string a = read_file_or_empty(dir / "attempts");
  s.attempts = a.empty() ? 0 : std::atoi(a.c_str());
  return s;
}

void execute_cases(const fs::path& out, const std::vector<std::string>& todo, std::map<std::string, CaseStatus>& state,
                   const ExecConfig& cfg, const std::function<void()>& on_change) {
  execute_cases(out, todo, state, cfg, on_change, nullptr);
}

void execute_cases(const fs::path& out, const std::vector<std::string>& todo, std::map<std::string, CaseStatus>& state,
                   const ExecConfig& cfg, const std::function<void()>& on_change, const MoreCases& more) {
  if (cfg.executor == "slurm" && more) {
    // one job array per link of the chains: the next array holds what the ended cases asked for
    std::vector<std::string> batch = todo;
    while (!batch.empty()) {
      execute_cases(out, batch, state, cfg, on_change, nullptr);
      std::vector<std::string> next;
      std::set<std::string> seen;
      for (const auto& id : batch)
        for (const auto& n : more(id))
          if (seen.insert(n).second) next.push_back(n);
      batch = next;
    }
    return;
  }
  if (cfg.executor == "slurm") {
    // a job array over the cases still to run; each task runs one case folder
    fs::create_directories(out / "slurm");
    std::ostringstream list;
    for (const auto& id : todo) list << fs::absolute(out / "cases" / id).string() << "\n";
    write_atomic(out / "slurm" / "cases.txt", list.str());
    std::ostringstream sh;
    sh << "#!/bin/bash\n#SBATCH --job-name=" << cfg.job_name << "\n#SBATCH --array=0-" << (todo.empty() ? 0 : todo.size() - 1) << "%" << cfg.jobs
       << "\n#SBATCH --cpus-per-task=" << cfg.threads << "\n#SBATCH --output=" << fs::absolute(out / "slurm").string() << "/task_%a.log\n";
    if (!cfg.partition.empty()) sh << "#SBATCH --partition=" << cfg.partition << "\n";
    sh << "dir=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " << fs::absolute(out / "slurm" / "cases.txt").string() << ")\n"
       << "exec " << cfg.self << " sweep --run-case \"$dir\" --threads " << cfg.threads << (cfg.figures ? "" : " --no-figures") << "\n";
    write_atomic(out / "slurm" / "array.sh", sh.str());
    if (todo.empty()) return;
    const std::string cmd = "sbatch --parsable --wait " + (out / "slurm" / "array.sh").string() + " > " + (out / "slurm" / "sbatch.out").string() + " 2>&1";
    std::printf("demlab: submitting %s\n", (out / "slurm" / "array.sh").string().c_str());
    std::fflush(stdout);
    for (const auto& id : todo) {
      state[id].status = "running";
      state[id].started = utc_now();
    }
    on_change();
    const int st = std::system(cmd.c_str());
    for (const auto& id : todo) {
      CaseStatus& s = state[id];
      s.attempts += 1;
      write_atomic(out / "cases" / id / "attempts", std::to_string(s.attempts) + "\n");
      s.status = fs::exists(out / "cases" / id / "DONE") ? "done" : "failed";
      s.ended = utc_now();
    }
    on_change();
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0)
      std::fprintf(stderr, "demlab: sbatch ended with status %d; see %s\n", WIFEXITED(st) ? WEXITSTATUS(st) : -1,
                   (out / "slurm" / "sbatch.out").string().c_str());
  } else {
    // SIGINT / SIGTERM: pass it on to every running case (each in its own process group, so that
    // `demlab run` inside stops its processes and keeps a resumable folder), wait for them, then end
    // by the same signal. Without this, killing the parent alone left the runs going.
    struct sigaction sa {}, old_int {}, old_term {};
    sa.sa_handler = on_stop;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;   // no SA_RESTART: wait() returns EINTR
    g_stop = 0;
    // a signal the caller ignores stays ignored (a shell starts background jobs with SIGINT ignored)
    sigaction(SIGINT, nullptr, &old_int);
    sigaction(SIGTERM, nullptr, &old_term);
    if (old_int.sa_handler != SIG_IGN) sigaction(SIGINT, &sa, nullptr);
    if (old_term.sa_handler != SIG_IGN) sigaction(SIGTERM, &sa, nullptr);
    std::map<pid_t, std::string> running;
    bool announced = false;   // the stop has been said
    const auto stop_word = [] { return g_stop == SIGINT ? "interrupted" : "terminated"; };
    constexpr const char* kResume = "their folders resume: run the same command again";
    std::map<std::string, int> tries;  // attempts in this invocation (the cap); `attempts` counts all of them
    std::size_t next = 0;
    std::vector<std::string> queue = todo;
    std::set<std::string> in_flight(todo.begin(), todo.end());   // queued or running
    // a case has ended for good: what it asks for next joins the queue
    const auto ended = [&](const std::string& id) {
      in_flight.erase(id);
      if (!more || g_stop) return;
      for (const auto& n : more(id))
        if (in_flight.insert(n).second) {
          queue.push_back(n);
          state[n].status = "pending";
        }
    };
    while (next < queue.size() || !running.empty()) {
      while (!g_stop && running.size() < static_cast<std::size_t>(cfg.jobs) && next < queue.size()) {
        const std::string id = queue[next++];
        CaseStatus& s = state[id];
        if (tries[id] > cfg.retries) {
          s.status = "failed";
          ended(id);
          continue;
        }
        tries[id] += 1;
        s.attempts += 1;
        write_atomic(out / "cases" / id / "attempts", std::to_string(s.attempts) + "\n");
        s.status = "running";
        s.started = utc_now();
        const pid_t parent = getpid();
        const pid_t pid = fork();
        if (pid == 0) {
          // its own process group, so a stop reaches the run and nothing else; SIGTERM (from the
          // parent, or from the kernel when the parent dies, even by SIGKILL) goes on to the group
          setpgid(0, 0);
          struct sigaction fw {};
          fw.sa_handler = forward_to_group;
          sigemptyset(&fw.sa_mask);
          sigaction(SIGTERM, &fw, nullptr);
          signal(SIGINT, SIG_IGN);
          prctl(PR_SET_PDEATHSIG, SIGTERM);
          if (getppid() != parent) forward_to_group(SIGTERM);   // the parent died before prctl
          _exit(run_case_dir(out / "cases" / id, cfg.threads, cfg.self, cfg.figures));
        }
        setpgid(pid, pid);
        running[pid] = id;
        if (cfg.verbose) std::printf("demlab %s: started %s (attempt %d)\n", cfg.job_name.c_str(), id.c_str(), s.attempts);
        std::fflush(stdout);
        on_change();
      }
      if (g_stop && next < queue.size()) next = queue.size();   // start nothing more
      // Wait for a case to end, polling (20 Hz) so that a stop that came while this loop was busy
      // (forking, reading a finished run's results in `more`) is passed on at once; a blocking wait()
      // saw it only when a case ended by itself, minutes later.
      int st = 0;
      pid_t pid = 0;
      for (;;) {
        if (g_stop && !announced) {
          announced = true;
          std::fprintf(stderr, "\ndemlab %s: %s; stopping %zu running case(s) (%s)\n", cfg.job_name.c_str(), stop_word(), running.size(),
                       kResume);
          for (const auto& [p, id] : running) kill(p, SIGTERM);   // the case's process passes it on to its group
        }
        pid = waitpid(-1, &st, WNOHANG);   // never blocks, so never EINTR
        if (pid != 0) break;
        const struct timespec tick {0, 50'000'000};
        nanosleep(&tick, nullptr);   // a signal cuts it short
      }
      if (pid < 0) break;   // no child left
      const auto it = running.find(pid);
      if (it == running.end()) continue;
      const std::string id = it->second;
      running.erase(it);
      CaseStatus& s = state[id];
      s.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      s.ended = utc_now();
      if (fs::exists(out / "cases" / id / "DONE")) {
        s.status = "done";
      } else if (tries[id] <= cfg.retries) {
        s.status = "pending";
        queue.push_back(id);  // retry
      } else {
        s.status = "failed";
      }
      if (g_stop && s.status == "pending") s.status = "failed";   // no retry after a stop
      if (cfg.verbose) std::printf("demlab %s: %s %s (exit %d)\n", cfg.job_name.c_str(), id.c_str(), s.status.c_str(), s.exit_code);
      std::fflush(stdout);
      if (s.status != "pending") ended(id);
      on_change();
    }
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    if (g_stop) {
      const int sig = g_stop;
      // the stop came when no case was running, or reached the running cases too (a kill of the whole
      // tree, pkill -f) and they ended before the loop above saw it
      if (!announced) std::fprintf(stderr, "\ndemlab %s: %s; stopped (%s)\n", cfg.job_name.c_str(), stop_word(), kResume);
      std::fflush(stdout);
      raise(sig);   // the default action: end as the signal asked (130 / 143 to a shell)
    }
  }
}

}  // namespace demlab::exec
