// CURVE encryption and client authentication for TCP endpoints that leave the host (libzmq 4.3 with
// libsodium, as in Debian 12). A server socket gets its key pair; a ZAP handler in the same context
// (inproc://zeromq.zap.01) accepts only clients whose public key is on the allow-list (the zguide's
// "Ironhouse" pattern; without a handler any client knowing the server key would get in). Off unless
// asked for: loopback runs use plain TCP or ipc.
//
// Key files: two lines, "public <Z85>" and "secret <Z85>" (40 characters each). Allow-lists: one
// client public key (Z85) per line; a line starting with '#' is a comment ('#' is also a Z85
// character, so not inside a line).
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>

namespace demlab::bus {

struct KeyPair {
  std::string public_key;  // Z85, 40 characters
  std::string secret_key;
};

KeyPair generate_keypair();
// Throws InputError naming the file and line on anything malformed.
KeyPair read_keypair(const std::string& path);
void write_keypair(const std::string& path, const KeyPair& k);  // mode 0600
std::vector<std::string> read_allow_list(const std::string& path);

void make_curve_server(zmq::socket_t& s, const KeyPair& server);
void make_curve_client(zmq::socket_t& s, const KeyPair& client, const std::string& server_public);

// Answers ZAP requests for every CURVE socket of `ctx` from a thread of its own. Construct before
// binding the sockets; destroy before the context.
class ZapHandler {
 public:
  ZapHandler(zmq::context_t& ctx, std::vector<std::string> allowed);
  ~ZapHandler();
  long refused() const { return refused_; }
  long accepted() const { return accepted_; }

 private:
  void serve();
  zmq::socket_t sock_;
  std::vector<std::string> allowed_;
  std::atomic<bool> stop_{false};
  std::atomic<long> refused_{0}, accepted_{0};
  std::thread thread_;
};

// Reads the CURVE command-line options shared by the programs; empty strings = off.
struct CurveOptions {
  std::string keys_file;     // this process's key pair (servers and clients)
  std::string allow_file;    // servers: client keys allowed in
  std::string server_key;    // clients: the server's public key (Z85) or a key file holding it
  bool enabled() const { return !keys_file.empty(); }
};
// For a client: the server public key from a literal Z85 key or a key file.
std::string resolve_server_key(const std::string& key_or_file);

}  // namespace demlab::bus
