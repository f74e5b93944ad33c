#include "dashboard/event_fanout.hpp"

namespace demlab::dash {

std::uint64_t EventFanout::publish(const std::string& json) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++seq_;
    for (auto& [id, c] : clients_) {
      if (c.queue.size() >= queue_cap_) {
        // too far behind: drop its backlog, and let it fetch the whole state again
        c.queue.clear();
        c.queue.push_back({seq_, "{\"type\":\"resync\"}"});
        ++overflows_;
        continue;
      }
      c.queue.push_back({seq_, json});
    }
  }
  cv_.notify_all();
  return seq_;
}

std::uint64_t EventFanout::last_seq() const {
  std::lock_guard<std::mutex> lock(mu_);
  return seq_;
}

long EventFanout::subscribe() {
  std::lock_guard<std::mutex> lock(mu_);
  if (closed_ || clients_.size() >= max_clients_) return -1;
  const long id = next_id_++;
  clients_[id];
  return id;
}

void EventFanout::unsubscribe(long id) {
  std::lock_guard<std::mutex> lock(mu_);
  clients_.erase(id);
}

bool EventFanout::next(long id, std::vector<StreamMessage>& out, std::chrono::milliseconds timeout) {
  out.clear();
  std::unique_lock<std::mutex> lock(mu_);
  const auto has = [&] {
    const auto it = clients_.find(id);
    return closed_ || it == clients_.end() || !it->second.queue.empty();
  };
  cv_.wait_for(lock, timeout, has);
  const auto it = clients_.find(id);
  if (closed_ || it == clients_.end()) return false;
  out.assign(it->second.queue.begin(), it->second.queue.end());
  it->second.queue.clear();
  return true;
}

void EventFanout::close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
  }
  cv_.notify_all();
}

std::size_t EventFanout::clients() const {
  std::lock_guard<std::mutex> lock(mu_);
  return clients_.size();
}

std::uint64_t EventFanout::overflows() const {
  std::lock_guard<std::mutex> lock(mu_);
  return overflows_;
}

}  // namespace demlab::dash
