// The dashboard's subscriber on the bus: a thread of its own with a SUB socket on the dem-solver's
// data socket (topics progress, heartbeat, event, snapshot) and, optionally, one on the analyzer's
// (chains, heartbeat). Like every subscriber it cannot slow the solver: PUB drops at the high-water
// mark when this reader lags (the small receive high-water mark below bounds its own memory; a lost
// frame is only a missing update, and the next progress brings the state back). Once a second it
// streams a status line (liveness ages) and, with a results folder, re-reads the verdict.
#pragma once

#include <atomic>
#include <filesystem>
#include <string>
#include <thread>

#include "dashboard/live_run.hpp"

namespace demlab::dash {

struct FeedOptions {
  std::string data;                    // dem-solver PUB endpoint, e.g. tcp://127.0.0.1:5556
  std::string chains;                  // analyzer PUB endpoint; empty = no force chains
  std::filesystem::path results_dir;   // load-controller's results folder; empty = none
  int rcvhwm = 16;                     // receive high-water mark per socket [messages]
  std::string curve_keys;              // CURVE client key pair file; empty = plain TCP
  std::string curve_server_key;        // the servers' public key (Z85 or key file)
};

class BusFeed {
 public:
  // Connects (ZeroMQ connects lazily: a solver that is not up yet is fine). Throws InputError on a
  // malformed endpoint or key.
  BusFeed(FeedOptions opt, LiveRun& run);
  ~BusFeed();   // stops the thread
  BusFeed(const BusFeed&) = delete;
  BusFeed& operator=(const BusFeed&) = delete;
  // Messages decoded and rejected so far (malformed or of another schema).
  long received() const { return received_; }
  long rejected() const { return rejected_; }

 private:
  void loop();
  void handle(const std::string& topic, const void* data, std::size_t size, bool from_analyzer);
  void seed_from_results();
  void tick();

  FeedOptions opt_;
  LiveRun& run_;
  std::atomic<bool> stop_{false};
  std::atomic<long> received_{0}, rejected_{0};
  std::thread thread_;
};

}  // namespace demlab::dash
