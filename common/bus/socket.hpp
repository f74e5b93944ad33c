// ZeroMQ plumbing shared by the three services and the clients: socket options (high-water marks,
// size cap, heartbeats, linger), multipart send/receive of envelopes, endpoint checks.
// Socket patterns (zguide): control on ROUTER (solver) / DEALER (controller); data on PUB/SUB with
// small high-water marks, so a slow reader loses frames (counted by seq) and never slows the solver.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include <zmq.hpp>

#include "bus/protocol.hpp"

namespace demlab::bus {

struct SocketOptions {
  int sndhwm = 0;               // 0 = libzmq default (1000 messages)
  int rcvhwm = 0;
  int linger_ms = 500;
  int heartbeat_ivl_ms = 1000;  // ZMTP heartbeats on TCP connections
  int heartbeat_timeout_ms = 5000;
};

// Applies the options plus ZMQ_MAXMSGSIZE = kMaxMessageBytes.
void configure(zmq::socket_t& s, const SocketOptions& o = {});

// Throws InputError unless ep looks like tcp://host:port, ipc://path or inproc://name.
void check_endpoint(const std::string& ep, const std::string& what);

// The endpoint a socket actually bound (resolves tcp://127.0.0.1:* to the port chosen).
std::string last_endpoint(zmq::socket_t& s);

// Sends frames as one multipart message. With dontwait, returns false instead of blocking (PUB never
// blocks; it drops at the high-water mark).
bool send_frames(zmq::socket_t& s, const std::vector<std::string>& frames, bool dontwait = false);

// Receives every part of one message; false if nothing arrived (dontwait) or on EAGAIN/timeout.
bool recv_frames(zmq::socket_t& s, std::vector<zmq::message_t>& parts, bool dontwait = false);

// Waits up to timeout for input on any of the sockets; returns the readable mask per socket.
std::vector<bool> poll_in(const std::vector<zmq::socket_t*>& sockets, std::chrono::milliseconds timeout);

// Log lines on stderr: "<time> <program>: <level>: text".
void set_log_name(const std::string& name);
void log(const char* level, const std::string& text);
inline void log_info(const std::string& t) { log("info", t); }
inline void log_warn(const std::string& t) { log("warning", t); }
inline void log_error(const std::string& t) { log("error", t); }

// Milliseconds on the monotonic clock.
std::int64_t now_ms();

}  // namespace demlab::bus
