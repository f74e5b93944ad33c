// `demlab dashboard`: a live web page of a running co-simulation, served by a small process that is
// one more subscriber on the bus (docs/dashboard.md).
//
//   dem-solver PUB ──progress, heartbeat, event, snapshot──┐
//   analyzer   PUB ──chains, heartbeat─────────────────────┤ BusFeed (thread, SUB, small HWM)
//   results folder: summary.json, load_settlement.csv ─────┘   │ RunHistory (under LiveRun::mu)
//                                                              │ EventFanout: a bounded queue per browser
//   browsers <── GET /, /api/state, /api/events (SSE) ── httplib workers
//
// The solver never waits for the dashboard (PUB drops for a slow reader), so starting, stopping or
// killing it changes nothing in a run's results.
#pragma once

#include <atomic>
#include <filesystem>
#include <string>

namespace demlab::dash {

struct DashboardOptions {
  std::string connect_data;              // dem-solver data endpoint (required)
  std::string connect_chains;            // analyzer endpoint (optional)
  std::filesystem::path results_dir;     // the run's results folder, for the verdict (optional)
  std::string bind = "127.0.0.1";        // HTTP address; anything but 127.0.0.1/::1/localhost needs the token
  int port = 8765;                       // 0 = any free port
  std::string token_file;                // keep the token here across restarts (optional)
  std::string url_file;                  // write the page's URL here once listening (optional)
  std::string curve_keys, curve_server_key;  // CURVE client keys for the bus (optional)
  bool quiet = false;                    // no start-up lines on stdout
};

// Serves until *stop becomes true (or SIGINT/SIGTERM when stop is null). Returns 0. Throws InputError
// naming the option at fault (bad endpoint, port in use, bad token file).
int run_dashboard(const DashboardOptions& opt, std::atomic<bool>* stop = nullptr);

// The URL to open, with the token in the fragment (never sent to the server or kept in its logs).
std::string dashboard_url(const std::string& bind, int port, const std::string& token);

}  // namespace demlab::dash
