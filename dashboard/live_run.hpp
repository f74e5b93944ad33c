// The state shared by the bus feed (one writer) and the HTTP handlers (many readers): the run's
// history, the stream fan-out, and the one mutex that keeps a state snapshot and the stream position
// it is valid at consistent (a browser loads the state at seq N, then applies stream messages > N).
#pragma once

#include <chrono>
#include <mutex>
#include <string>

#include "dashboard/event_fanout.hpp"
#include "dashboard/run_history.hpp"

namespace demlab::dash {

// Wall clock [ms since the epoch]: the page compares it with its own Date.now() (same host or not,
// only differences within one clock are used).
inline std::int64_t wall_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct LiveRun {
  std::mutex mu;           // guards history; held while publishing so seqs follow history order
  RunHistory history;
  EventFanout fanout;

  // Streams an update produced under `mu` (the caller holds the lock); "" is nothing to send.
  void send_locked(const std::string& update) {
    if (!update.empty()) fanout.publish(update);
  }
  std::string state_json() {
    std::lock_guard<std::mutex> lock(mu);
    return history.state_json(wall_ms(), fanout.last_seq());
  }
};

}  // namespace demlab::dash
