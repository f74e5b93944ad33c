// A headless Chromium driven over WebDriver (Debian's chromium + chromium-driver), for the dashboard's
// browser tests: chromedriver listens on a free loopback port, each Browser is one WebDriver client (its own
// Chromium, its own fresh profile). Conditions are waited for by polling a JavaScript expression, never
// by sleeping a fixed time. The flags are the ones this machine needs (no sandbox as root, no GPU, and
// no background networking: the network is closed).
#pragma once

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "util/json.hpp"
#include "util/json_read.hpp"

namespace demlab::test {

// A TCP port on 127.0.0.1 that was free a moment ago.
inline int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t n = sizeof a;
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(s);
  return ntohs(a.sin_port);
}

inline std::string base64_decode(const std::string& in) {
  std::string out;
  int val = 0, bits = -8;
  for (unsigned char c : in) {
    int d;
    if (c >= 'A' && c <= 'Z') d = c - 'A';
    else if (c >= 'a' && c <= 'z') d = c - 'a' + 26;
    else if (c >= '0' && c <= '9') d = c - '0' + 52;
    else if (c == '+') d = 62;
    else if (c == '/') d = 63;
    else continue;
    val = (val << 6) | d;
    bits += 6;
    if (bits >= 0) {
      out.push_back(static_cast<char>((val >> bits) & 0xff));
      bits -= 8;
    }
  }
  return out;
}

class ChromeDriver {
 public:
  explicit ChromeDriver(const std::filesystem::path& log) : port_(free_port()) {
    pid_ = fork();
    if (pid_ == 0) {
      FILE* f = std::fopen(log.c_str(), "w");
      if (f) {
        dup2(fileno(f), 1);
        dup2(fileno(f), 2);
      }
      const std::string p = "--port=" + std::to_string(port_);
      execl("/usr/bin/chromedriver", "chromedriver", p.c_str(), "--allowed-ips=", static_cast<char*>(nullptr));
      _exit(127);
    }
    httplib::Client c("127.0.0.1", port_);
    for (int k = 0; k < 200; ++k) {
      if (auto r = c.Get("/status"); r && r->status == 200) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    throw std::runtime_error("chromedriver did not start (is chromium-driver installed? scripts/install-deps.sh)");
  }
  ~ChromeDriver() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  ChromeDriver(const ChromeDriver&) = delete;
  ChromeDriver& operator=(const ChromeDriver&) = delete;
  int port() const { return port_; }

 private:
  int port_;
  pid_t pid_ = -1;
};

class Browser {
 public:
  Browser(ChromeDriver& d, const std::filesystem::path& profile, int width = 1400, int height = 1100)
      : http_("127.0.0.1", d.port()) {
    http_.set_read_timeout(120, 0);
    std::filesystem::remove_all(profile);
    std::filesystem::create_directories(profile);
    JsonWriter w;
    w.begin_object().key("capabilities").begin_object().key("alwaysMatch").begin_object().key("goog:chromeOptions").begin_object();
    w.field("binary", "/usr/bin/chromium").key("args").begin_array();
    for (const char* a : {"--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                          "--disable-background-networking", "--disable-component-update", "--disable-sync",
                          "--disable-dev-shm-usage"})
      w.value(a);
    w.value("--user-data-dir=" + profile.string());
    w.value("--window-size=" + std::to_string(width) + "," + std::to_string(height));
    w.end_array().end_object().end_object().end_object().end_object();
    const JsonValue r = call("POST", "/session", w.str());
    session_ = r.string_or("sessionId", "");
    if (session_.empty()) throw std::runtime_error("WebDriver: no session: " + last_);
  }
  ~Browser() {
    if (!session_.empty()) http_.Delete(("/session/" + session_).c_str());
  }
  Browser(const Browser&) = delete;
  Browser& operator=(const Browser&) = delete;

  void open(const std::string& url) {
    JsonWriter w;
    w.begin_object().field("url", url).end_object();
    call("POST", "/session/" + session_ + "/url", w.str());
  }
  // Runs `body` (a function body: "return ...;") in the page; its value, as the WebDriver JSON tree.
  JsonValue eval(const std::string& body) {
    JsonWriter w;
    w.begin_object().field("script", body).key("args").begin_array().end_array().end_object();
    return call("POST", "/session/" + session_ + "/execute/sync", w.str());
  }
  double number(const std::string& expr) {
    const JsonValue v = eval("return Number(" + expr + ");");
    return v.is_number() ? v.number : -1e300;
  }
  std::string text(const std::string& expr) { return eval("return String(" + expr + ");").string; }
  // Polls `condition` (a JavaScript expression) every 100 ms until true or `timeout`.
  bool wait_for(const std::string& condition, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      const JsonValue v = eval("try { return !!(" + condition + "); } catch (e) { return false; }");
      if (v.kind == JsonValue::Kind::kBool && v.boolean) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }
  void screenshot(const std::filesystem::path& png) {
    const JsonValue v = call("GET", "/session/" + session_ + "/screenshot", "");
    std::ofstream(png, std::ios::binary) << base64_decode(v.string);
  }

 private:
  JsonValue call(const std::string& method, const std::string& path, const std::string& body) {
    httplib::Result r = method == "GET" ? http_.Get(path.c_str()) : http_.Post(path.c_str(), body, "application/json");
    if (!r) throw std::runtime_error("WebDriver: no answer to " + method + " " + path);
    last_ = r->body;
    const JsonValue j = parse_json(r->body, "WebDriver " + path);
    const JsonValue* v = j.find("value");
    if (r->status != 200) throw std::runtime_error("WebDriver " + path + ": HTTP " + std::to_string(r->status) + ": " + r->body.substr(0, 400));
    return v ? *v : JsonValue{};
  }
  httplib::Client http_;
  std::string session_, last_;
};

}  // namespace demlab::test
