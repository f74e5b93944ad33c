#include "bus/socket.hpp"

#include <cerrno>
#include <cstdio>
#include <ctime>
#include <mutex>

#include "util/errors.hpp"

namespace demlab::bus {

void configure(zmq::socket_t& s, const SocketOptions& o) {
  if (o.sndhwm > 0) s.set(zmq::sockopt::sndhwm, o.sndhwm);
  if (o.rcvhwm > 0) s.set(zmq::sockopt::rcvhwm, o.rcvhwm);
  s.set(zmq::sockopt::linger, o.linger_ms);
  s.set(zmq::sockopt::maxmsgsize, kMaxMessageBytes);
  s.set(zmq::sockopt::heartbeat_ivl, o.heartbeat_ivl_ms);
  s.set(zmq::sockopt::heartbeat_timeout, o.heartbeat_timeout_ms);
}

void check_endpoint(const std::string& ep, const std::string& what) {
  const bool ok = (ep.rfind("tcp://", 0) == 0 && ep.find(':', 6) != std::string::npos) ||
                  (ep.rfind("ipc://", 0) == 0 && ep.size() > 6) || (ep.rfind("inproc://", 0) == 0 && ep.size() > 9);
  if (!ok) throw InputError(what + " = '" + ep + "' is not an endpoint; use tcp://HOST:PORT, ipc://PATH or inproc://NAME");
  if (ep.rfind("ipc://", 0) == 0 && ep.size() - 6 > 107)
    throw InputError(what + " = '" + ep + "': an ipc path may have at most 107 characters");
}

std::string last_endpoint(zmq::socket_t& s) { return s.get(zmq::sockopt::last_endpoint); }

bool send_frames(zmq::socket_t& s, const std::vector<std::string>& frames, bool dontwait) {
  for (std::size_t k = 0; k < frames.size(); ++k) {
    zmq::send_flags f = k + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none;
    if (dontwait) f = f | zmq::send_flags::dontwait;
    const auto r = s.send(zmq::buffer(frames[k]), f);
    if (!r) return false;  // only the first part can fail with EAGAIN: a message is atomic
  }
  return true;
}

bool recv_frames(zmq::socket_t& s, std::vector<zmq::message_t>& parts, bool dontwait) {
  parts.clear();
  for (;;) {
    zmq::message_t m;
    const auto r = s.recv(m, dontwait && parts.empty() ? zmq::recv_flags::dontwait : zmq::recv_flags::none);
    if (!r) return false;
    const bool more = m.more();
    parts.push_back(std::move(m));
    if (!more) return true;
  }
}

std::vector<bool> poll_in(const std::vector<zmq::socket_t*>& sockets, std::chrono::milliseconds timeout) {
  std::vector<zmq::pollitem_t> items;
  for (auto* s : sockets) items.push_back({s->handle(), 0, ZMQ_POLLIN, 0});
  std::vector<bool> out;
  try {
    zmq::poll(items.data(), items.size(), timeout);
  } catch (const zmq::error_t& e) {
    // a signal (the user's Ctrl-C, a scheduler's SIGTERM) arrived during the wait: report no input, so
    // the caller's loop comes round to the flag its handler set instead of unwinding past its cleanup
    if (e.num() != EINTR) throw;
    return std::vector<bool>(sockets.size(), false);
  }
  for (const auto& it : items) out.push_back((it.revents & ZMQ_POLLIN) != 0);
  return out;
}

namespace {
std::string g_name = "demlab";
std::mutex g_log_mutex;
}  // namespace

void set_log_name(const std::string& name) { g_name = name; }

void log(const char* level, const std::string& text) {
  std::lock_guard<std::mutex> lock(g_log_mutex);
  const std::time_t t = std::time(nullptr);
  char ts[32];
  std::strftime(ts, sizeof ts, "%H:%M:%S", std::localtime(&t));
  std::fprintf(stderr, "%s %s: %s: %s\n", ts, g_name.c_str(), level, text.c_str());
  std::fflush(stderr);
}

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace demlab::bus
