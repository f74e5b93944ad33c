// The dashboard in a real browser (Debian's headless chromium over chromedriver) against real runs of
// tests/data/tiny.toml held a little longer per load step (so a run lasts ~20 s): the page shows the
// steps as they arrive, a browser joining late gets the whole curve, the dashboard killed and started
// again mid-run is recovered from by the open page, the results do not depend on it, a non-loopback
// bind refuses requests without its token, and malformed requests get 4xx. Every wait is on a
// condition in the page's DOM or in a file, with a deadline; screenshots go to the build folder.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support/cli_run.hpp"
#include "support/webdriver.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using demlab::test::Browser;
using demlab::test::ChromeDriver;

const fs::path kArtefacts = fs::path(DEMLAB_BUILD_DIR) / "test-artefacts" / "dashboard";

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("demlab-dash-" + std::to_string(getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// tiny.toml with at least 8 chunks per hold: ~20 s to failure instead of ~9, room for a browser to
// join late and for a dashboard to be killed and restarted while the run goes on
fs::path slow_tiny(const fs::path& dir) {
  std::string t = demlab::test::read(std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny.toml");
  t = std::regex_replace(t, std::regex("min_chunks = 3"), "min_chunks = 8");
  const fs::path p = dir / "slow-tiny.toml";
  std::ofstream(p) << t;
  return p;
}

// A child process (demlab ...), killed at the end of the test if still running.
struct Child {
  pid_t pid = -1;
  Child() = default;
  Child(const std::vector<std::string>& args, const fs::path& log) {
    pid = fork();
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      setpgid(0, 0);   // its own group: killing it takes its children (the run's three processes)
      std::vector<char*> a;
      for (const auto& s : args) a.push_back(const_cast<char*>(s.c_str()));
      a.push_back(nullptr);
      execv(a[0], a.data());
      _exit(127);
    }
  }
  Child(Child&& o) noexcept : pid(o.pid) { o.pid = -1; }
  Child& operator=(Child&& o) noexcept {
    std::swap(pid, o.pid);
    return *this;
  }
  ~Child() {
    if (pid > 0) {
      kill(-pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
  void kill9() {
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    pid = -1;
  }
  // exit code, or -1 on timeout
  int wait(std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      int st = 0;
      if (waitpid(pid, &st, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(50ms);
    }
    return -1;
  }
};

// Waits for a file to hold text (the URL file, the run's endpoints line); "" on timeout.
std::string wait_text(const fs::path& f, const std::string& must_contain, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    const std::string t = demlab::test::read(f);
    if (!t.empty() && t.find(must_contain) != std::string::npos) return t;
    std::this_thread::sleep_for(50ms);
  }
  return "";
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

// load_settlement.csv: (step, settlement_mm) rows
std::vector<std::pair<int, double>> csv_rows(const fs::path& run) {
  std::vector<std::pair<int, double>> rows;
  std::istringstream in(demlab::test::read(run / "load_settlement.csv"));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string a, b, c;
    std::getline(ls, a, ',');
    std::getline(ls, b, ',');
    std::getline(ls, c, ',');
    rows.emplace_back(std::stoi(a), std::stod(c));
  }
  return rows;
}

// the closed points on the page: "index:settlement_mm" joined by spaces
const char* kClosedPoints =
    "[...document.querySelectorAll('#curve circle.point[data-closed=\"true\"]')].map(c => c.dataset.index + ':' + "
    "Number(c.dataset.settlement).toFixed(4)).join(' ')";
const char* kClosedCount = "Number(document.querySelector('#curve').dataset.closed)";

std::string csv_points(const fs::path& run) {
  std::string s;
  char b[64];
  for (const auto& [k, mm] : csv_rows(run)) {
    std::snprintf(b, sizeof b, "%s%d:%.4f", s.empty() ? "" : " ", k, mm);
    s += b;
  }
  return s;
}

// One HTTP exchange on a raw socket (for requests no client library would send); the status code.
int raw_status(int port, const std::string& request) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(s);
    return -1;
  }
  timeval tv{5, 0};
  setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  (void)!::write(s, request.data(), request.size());
  char buf[256] = {0};
  const ssize_t n = ::read(s, buf, sizeof buf - 1);
  ::close(s);
  int code = -1;
  if (n > 12) std::sscanf(buf, "HTTP/1.%*d %d", &code);
  return code;
}

int port_of(const std::string& url) {
  std::smatch m;
  return std::regex_search(url, m, std::regex(":([0-9]+)/")) ? std::stoi(m[1]) : -1;
}

TEST(DashboardBrowser, LiveRunLateJoinerVerdictAndScreenshot) {
  fs::create_directories(kArtefacts);
  const fs::path dir = fresh_dir("live"), out = dir / "run";
  ChromeDriver driver(dir / "chromedriver.log");
  Child run({DEMLAB_BINARY, "run", slow_tiny(dir).string(), "--out", out.string(), "--dashboard", "0", "--no-figures"}, dir / "run.log");
  const std::string url = first_line(wait_text(out / "logs" / "dashboard.url", "http://127.0.0.1:", 60s));
  ASSERT_FALSE(url.empty()) << demlab::test::read(dir / "run.log");
  EXPECT_NE(wait_text(dir / "run.log", "dashboard at " + url, 10s), "") << "demlab run prints the dashboard's URL";

  Browser a(driver, dir / "profile-a");
  a.open(url);
  // the steps appear as they arrive: one closed point, then more, while the run is going
  ASSERT_TRUE(a.wait_for(std::string(kClosedCount) + " >= 1", 60s)) << a.text("document.body.innerText");
  EXPECT_EQ(a.text("document.getElementById('banner').dataset.state"), "running");
  EXPECT_EQ(a.text("document.getElementById('st-solver').textContent"), "alive");
  const double first = a.number(kClosedCount);
  ASSERT_TRUE(a.wait_for(std::string(kClosedCount) + " >= " + std::to_string(first + 2), 60s));
  EXPECT_TRUE(a.wait_for("Number(document.getElementById('hold').dataset.chunks) >= 1", 10s)) << "the current hold's drop";
  EXPECT_TRUE(a.wait_for("Number(document.getElementById('network').dataset.chains) > 0", 30s)) << "force chains drawn";
  EXPECT_TRUE(a.wait_for("Number(document.getElementById('chainstats').dataset.reports) >= 2", 30s)) << "chain statistics";
  // the status line knows the loading program's length (the controller tells the solver), so it has an ETA
  EXPECT_TRUE(a.wait_for("document.getElementById('st-step').textContent.includes(' / ')", 10s))
      << a.text("document.getElementById('st-step').textContent");
  EXPECT_TRUE(a.wait_for("document.getElementById('st-eta').textContent.startsWith('\\u2264')", 10s))
      << a.text("document.getElementById('st-eta').textContent");

  // a second browser, joining late, gets the whole curve so far at once
  const double before_join = a.number(kClosedCount);
  Browser b(driver, dir / "profile-b");
  b.open(url);
  ASSERT_TRUE(b.wait_for(std::string(kClosedCount) + " >= " + std::to_string(before_join), 20s));
  EXPECT_EQ(b.text("document.querySelector('#curve circle.point[data-index=\"0\"]').dataset.closed"), "true")
      << "the late joiner has step 0 (history, not only what came after it joined)";
  b.screenshot(kArtefacts / "live-run.png");

  // the run's end: the verdict, the failure band, and the same curve as the controller's table
  ASSERT_EQ(run.wait(180s), 0) << demlab::test::read(dir / "run.log");
  const std::string table = csv_points(out);
  ASSERT_FALSE(table.empty());
  for (Browser* br : {&a, &b}) {
    ASSERT_TRUE(br->wait_for("document.getElementById('verdict').dataset.complete === 'true'", 20s)) << br->text("document.body.innerText");
    EXPECT_EQ(br->text("document.getElementById('verdict').dataset.failure"), "true") << "tiny fails";
    EXPECT_EQ(br->number("document.querySelectorAll('#failure-band').length"), 1);
    EXPECT_EQ(br->text(kClosedPoints), table) << "the page's curve is load_settlement.csv's";
  }
  a.screenshot(kArtefacts / "finished-run.png");
  // the dashboard stops with the run: the page says so
  EXPECT_TRUE(a.wait_for("['unreachable','finished','gone'].includes(document.getElementById('banner').dataset.state)", 20s));

  // latency from a load step's end (its snapshot reaching the dashboard) to the point drawn, for the record
  // (printed, never asserted: timings are not a test's business)
  const demlab::JsonValue lat = a.eval(
      "const d = Object.values(window.demlabDashboard.shown).map(s => s.shown_ms - s.closed_ms).sort((x, y) => x - y);"
      "return d.length + ' steps, median ' + d[Math.floor(d.length / 2)] + ' ms, max ' + d[d.length - 1] + ' ms';");
  std::printf("[ latency ] load step's end (its snapshot at the dashboard) -> point drawn: %s\n", lat.string.c_str());
}

TEST(DashboardBrowser, KilledAndRestartedMidRunThePageRecoversAndResultsAreUnchanged) {
  fs::create_directories(kArtefacts);
  const fs::path dir = fresh_dir("restart"), out = dir / "run", plain = dir / "plain";
  const fs::path scenario = slow_tiny(dir);
  // the same scenario without any dashboard: the reference results
  Child ref({DEMLAB_BINARY, "run", scenario.string(), "--out", plain.string(), "--no-figures", "--quiet"}, dir / "plain.log");
  ASSERT_EQ(ref.wait(180s), 0) << demlab::test::read(dir / "plain.log");

  ChromeDriver driver(dir / "chromedriver.log");
  Child run({DEMLAB_BINARY, "run", scenario.string(), "--out", out.string(), "--no-figures"}, dir / "run.log");
  const std::string line = wait_text(dir / "run.log", "demlab monitor ", 60s);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(line, m, std::regex("monitor (tcp://[0-9.:]+) --chains (tcp://[0-9.:]+)"))) << line;
  const std::string data = m[1], chains = m[2];
  const auto start = [&](const std::string& port, const std::string& name) {
    fs::remove(dir / "url");
    return Child({DEMLAB_BINARY, "dashboard", "--connect-data", data, "--connect-chains", chains, "--results", out.string(),
                  "--port", port, "--url-file", (dir / "url").string()}, dir / name);
  };
  Child dash = start("0", "dashboard-1.log");
  const std::string url = first_line(wait_text(dir / "url", "http://", 20s));
  ASSERT_FALSE(url.empty()) << demlab::test::read(dir / "dashboard-1.log");

  Browser a(driver, dir / "profile");
  a.open(url);
  ASSERT_TRUE(a.wait_for(std::string(kClosedCount) + " >= 2", 60s)) << a.text("document.body.innerText");
  dash.kill9();  // mid-run, no goodbye
  ASSERT_TRUE(a.wait_for("document.getElementById('banner').dataset.state === 'unreachable'", 20s)) << "the page notices";
  const double at_kill = a.number(kClosedCount);
  EXPECT_GE(at_kill, 2) << "the page keeps what it had";
  a.screenshot(kArtefacts / "dashboard-killed.png");
  ASSERT_EQ(run.wait(0s), -1) << "the run goes on without the dashboard";
  Child again = start(std::to_string(port_of(url)), "dashboard-2.log");
  ASSERT_FALSE(wait_text(dir / "url", "http://", 20s).empty()) << demlab::test::read(dir / "dashboard-2.log");
  // the same page, not reloaded, reconnects by itself and goes on drawing the run
  ASSERT_TRUE(a.wait_for("document.getElementById('banner').dataset.state === 'running'", 30s)) << a.text("document.body.innerText");
  ASSERT_TRUE(a.wait_for(std::string(kClosedCount) + " >= " + std::to_string(at_kill + 1), 60s));

  ASSERT_EQ(run.wait(180s), 0) << demlab::test::read(dir / "run.log");
  ASSERT_TRUE(a.wait_for("document.getElementById('verdict').dataset.complete === 'true'", 20s)) << a.text("document.body.innerText");
  EXPECT_EQ(a.text(kClosedPoints), csv_points(out)) << "after the restart the page has every step";
  // killing a subscriber changes nothing in the results: the same table as the run without one
  EXPECT_EQ(demlab::test::read(out / "load_settlement.csv"), demlab::test::read(plain / "load_settlement.csv"));
  a.screenshot(kArtefacts / "dashboard-restarted.png");
}

TEST(DashboardBrowser, NonLoopbackBindNeedsTheToken) {
  const fs::path dir = fresh_dir("token");
  // 127.0.0.2 is loopback too (this machine's network is closed), but not the default: the token rule applies
  Child dash({DEMLAB_BINARY, "dashboard", "--connect-data", "tcp://127.0.0.1:9", "--bind", "127.0.0.2", "--port", "0",
              "--token-file", (dir / "token").string(), "--url-file", (dir / "url").string()}, dir / "dashboard.log");
  const std::string url = first_line(wait_text(dir / "url", "#token=", 20s));
  ASSERT_FALSE(url.empty()) << demlab::test::read(dir / "dashboard.log");
  const std::string token = first_line(demlab::test::read(dir / "token"));
  ASSERT_EQ(token.size(), 32u);
  EXPECT_NE(url.find(token), std::string::npos);
  EXPECT_NE(demlab::test::read(dir / "dashboard.log").find(token), std::string::npos) << "printed at start";
  EXPECT_EQ(fs::status(dir / "token").permissions() & fs::perms::others_read, fs::perms::none);

  httplib::Client c("127.0.0.2", port_of(url));
  auto r = c.Get("/api/state");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  EXPECT_NE(r->body.find("token"), std::string::npos) << r->body;
  EXPECT_EQ(c.Get("/api/events")->status, 401);
  EXPECT_EQ(c.Get("/api/state?token=0123456789abcdef0123456789abcdef")->status, 403);
  EXPECT_EQ(c.Get(("/api/state?token=" + token).c_str())->status, 200);
  EXPECT_EQ(c.Get("/api/state", {{"Authorization", "Bearer " + token}})->status, 200);
  EXPECT_EQ(c.Get("/")->status, 200) << "the page itself holds no data: it is served, and asks for the token";

  // in the browser: without the token the page asks for it; given it, the page connects
  ChromeDriver driver(dir / "chromedriver.log");
  Browser b(driver, dir / "profile");
  b.open(url.substr(0, url.find('#')));
  ASSERT_TRUE(b.wait_for("!document.getElementById('token-form').hidden", 20s)) << b.text("document.body.innerText");
  b.eval("document.getElementById('token-input').value = '" + token + "'; document.querySelector('#token-form button').click(); return 0;");
  EXPECT_TRUE(b.wait_for("document.getElementById('banner').dataset.state === 'waiting'", 20s)) << b.text("document.body.innerText");
  EXPECT_TRUE(b.wait_for("document.getElementById('token-form').hidden", 5s));

  // a restart with the same --token-file keeps the token, so open pages recover
  dash.kill9();
  Child again({DEMLAB_BINARY, "dashboard", "--connect-data", "tcp://127.0.0.1:9", "--bind", "127.0.0.2", "--port",
               std::to_string(port_of(url)), "--token-file", (dir / "token").string()}, dir / "dashboard-2.log");
  EXPECT_NE(wait_text(dir / "dashboard-2.log", token, 20s), "");
}

TEST(DashboardHttp, MalformedRequestsGet4xxAndBadOptionsNameTheOption) {
  const fs::path dir = fresh_dir("malformed");
  Child dash({DEMLAB_BINARY, "dashboard", "--connect-data", "tcp://127.0.0.1:9", "--port", "0", "--url-file", (dir / "url").string()},
             dir / "dashboard.log");
  const std::string url = first_line(wait_text(dir / "url", "http://", 20s));
  ASSERT_FALSE(url.empty()) << demlab::test::read(dir / "dashboard.log");
  const int port = port_of(url);
  httplib::Client c("127.0.0.1", port);
  EXPECT_EQ(c.Get("/api/state")->status, 200) << "loopback: no token needed";
  EXPECT_EQ(c.Get("/")->status, 200);
  auto nf = c.Get("/no-such-page");
  EXPECT_EQ(nf->status, 404);
  EXPECT_NE(nf->body.find("/no-such-page"), std::string::npos) << nf->body;
  auto bp = c.Get("/api/state?tokn=x");
  EXPECT_EQ(bp->status, 400);
  EXPECT_NE(bp->body.find("tokn"), std::string::npos) << bp->body;
  EXPECT_EQ(c.Post("/api/state", "x", "text/plain")->status, 405);
  EXPECT_EQ(c.Delete("/")->status, 405);
  EXPECT_EQ(c.Get("/api/state", {{"Host", "evil.example:80"}})->status, 421) << "DNS rebinding";
  EXPECT_EQ(raw_status(port, "GARBAGE\r\n\r\n"), 400);
  EXPECT_EQ(raw_status(port, "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n") / 100, 4);
  EXPECT_EQ(raw_status(port, "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX: " + std::string(20000, 'b') + "\r\n\r\n") / 100, 4);
  EXPECT_EQ(raw_status(port, "POST /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 999999999\r\n\r\n") / 100, 4);
  EXPECT_EQ(raw_status(port, "GET /%zz%00 HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n") / 100, 4);
  // ... and it is still up
  EXPECT_EQ(c.Get("/api/state")->status, 200);

  // bad options: exit code 2 and a message naming the option
  const auto bad = [&](std::vector<std::string> args, const std::string& names) {
    const fs::path log = dir / "bad.log";
    args.insert(args.begin(), {DEMLAB_BINARY, "dashboard"});
    Child c(args, log);
    EXPECT_EQ(c.wait(20s), 2) << args.back();
    EXPECT_NE(demlab::test::read(log).find(names), std::string::npos) << args.back() << ": " << demlab::test::read(log);
  };
  const std::string ep = "tcp://127.0.0.1:9";
  bad({}, "--connect-data");
  bad({"--connect-data", "nowhere"}, "--connect-data");
  bad({"--connect-data", ep, "--connect-chains", "x"}, "--connect-chains");
  bad({"--connect-data", ep, "--port", "70000"}, "--port");
  bad({"--connect-data", ep, "--port", std::to_string(port)}, "--port");  // in use
  bad({"--connect-data", ep, "--colour", "red"}, "--colour");
  bad({"--connect-data", ep, "--bind", "127.0.0.2", "--token-file", (dir / "url").string()}, "--token-file");
  EXPECT_EQ(demlab::test::demlab("run " + std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny.toml --out " + (dir / "r").string() +
                                     " --dashboard 99999", dir / "bad.log"), 2);
  EXPECT_NE(demlab::test::read(dir / "bad.log").find("--dashboard"), std::string::npos) << demlab::test::read(dir / "bad.log");
}

}  // namespace
