#include "dashboard/dashboard.hpp"

#include <csignal>
#include <cstdio>
#include <thread>

#include <httplib.h>

#include "dashboard/access.hpp"
#include "dashboard/bus_feed.hpp"
#include "dashboard/http_server.hpp"
#include "dashboard/live_run.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"

namespace demlab::dash {

namespace {

std::atomic<bool> g_signalled{false};
void on_signal(int) { g_signalled = true; }

}  // namespace

std::string dashboard_url(const std::string& bind, int port, const std::string& token) {
  std::string host = bind == "0.0.0.0" || bind == "::" ? "HOST" : bind;
  if (host.find(':') != std::string::npos) host = "[" + host + "]";
  return "http://" + host + ":" + std::to_string(port) + "/" + (token.empty() ? "" : "#token=" + token);
}

int run_dashboard(const DashboardOptions& opt, std::atomic<bool>* stop) {
  if (opt.port < 0 || opt.port > 65535)
    throw InputError("demlab dashboard --port " + std::to_string(opt.port) + ": allowed 0 (any free port) to 65535");
  if (opt.bind.empty()) throw InputError("demlab dashboard --bind: give an address, e.g. 127.0.0.1");
  const bool loopback = is_loopback_default(opt.bind);
  std::string token;
  if (!loopback) token = opt.token_file.empty() ? generate_token() : load_or_create_token(opt.token_file);
  const AccessPolicy access(token);

  LiveRun run;
  FeedOptions fo;
  fo.data = opt.connect_data;
  fo.chains = opt.connect_chains;
  fo.results_dir = opt.results_dir;
  fo.curve_keys = opt.curve_keys;
  fo.curve_server_key = opt.curve_server_key;
  httplib::Server server;
  HttpOptions ho;
  ho.loopback = loopback;
  install_routes(server, run, access, ho);
  int port = opt.port;
  if (port == 0) {
    port = server.bind_to_any_port(opt.bind);
    if (port <= 0) throw InputError("demlab dashboard --bind " + opt.bind + ": cannot listen on this address");
  } else if (!server.bind_to_port(opt.bind, port)) {
    throw InputError("demlab dashboard --port " + std::to_string(port) + " --bind " + opt.bind +
                     ": cannot listen (port in use or address not on this host); choose another --port, or 0 for any free one");
  }
  BusFeed feed(fo, run);  // after the bind: a bad port fails before any subscription
  const std::string url = dashboard_url(opt.bind, port, token);
  if (!opt.url_file.empty()) write_atomic(opt.url_file, url + "\n");
  if (!opt.quiet) {
    std::printf("demlab dashboard: serving %s%s\n", url.c_str(), loopback ? "" : "  (this bind needs the token: it is in the URL; keep it secret)");
    if (loopback) std::printf("demlab dashboard: from another machine: ssh -N -L %d:127.0.0.1:%d THIS_HOST, then open http://localhost:%d/\n", port, port, port);
    std::fflush(stdout);
  }
  std::thread listener([&server] { server.listen_after_bind(); });
  if (!stop) {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::signal(SIGPIPE, SIG_IGN);
  }
  while (!(stop ? stop->load() : g_signalled.load())) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  run.fanout.close();   // ends every open stream, so the workers can be joined
  server.stop();
  listener.join();
  return 0;
}

}  // namespace demlab::dash
