// Fan-out of the stream to the browsers: each connected browser has its own bounded queue, so a slow
// or stalled browser never holds up the bus feed (and so never the solver) or another browser. A queue
// that overflows is cleared and its browser is told to reload the state ("resync"), which costs it one
// /api/state fetch instead of growing memory without bound.
//
//   publish(json)  from the bus feed's thread: stamps the next seq and appends to every queue
//   subscribe()    from an HTTP handler: a client id; next() then blocks up to a timeout for its messages
//   unsubscribe()  when the browser goes away (or at shutdown: close() wakes every waiting handler)
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <vector>
#include <chrono>

namespace demlab::dash {

struct StreamMessage {
  std::uint64_t seq = 0;   // position in the stream, from 1 (SSE "id:")
  std::string json;        // one update (RunHistory's), or {"type":"resync"} after an overflow
};

class EventFanout {
 public:
  explicit EventFanout(std::size_t queue_cap = 256, std::size_t max_clients = 32)
      : queue_cap_(queue_cap), max_clients_(max_clients) {}

  // Appends json to every client's queue; returns its seq. Never blocks on a client.
  std::uint64_t publish(const std::string& json);
  // The seq of the last message published (a state snapshot is valid at it).
  std::uint64_t last_seq() const;
  // A new client id, or -1 when max_clients are connected (the handler answers 503).
  long subscribe();
  void unsubscribe(long id);
  // Waits up to `timeout` for messages of client `id`; moves them into `out`. False once closed.
  bool next(long id, std::vector<StreamMessage>& out, std::chrono::milliseconds timeout);
  // Wakes every waiting client and makes next() return false (shutdown).
  void close();
  std::size_t clients() const;
  std::uint64_t overflows() const;

 private:
  struct Client {
    std::deque<StreamMessage> queue;
  };
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<long, Client> clients_;
  std::size_t queue_cap_, max_clients_;
  long next_id_ = 1;
  std::uint64_t seq_ = 0, overflows_ = 0;
  bool closed_ = false;
};

}  // namespace demlab::dash
