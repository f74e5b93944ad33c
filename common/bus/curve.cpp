#include "bus/curve.hpp"

#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "bus/socket.hpp"
#include "util/errors.hpp"

namespace demlab::bus {

namespace {

bool z85_key(const std::string& k) {
  if (k.size() != 40) return false;
  std::uint8_t raw[32];
  return zmq_z85_decode(raw, k.c_str()) != nullptr;
}

std::string z85_of(const std::uint8_t* raw) {
  char out[41];
  zmq_z85_encode(out, raw, 32);
  return std::string(out, 40);
}

}  // namespace

KeyPair generate_keypair() {
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0) throw std::runtime_error("zmq_curve_keypair failed: this libzmq has no CURVE support");
  return {std::string(pub, 40), std::string(sec, 40)};
}

KeyPair read_keypair(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot read the CURVE key file");
  KeyPair k;
  std::string line;
  for (int n = 1; std::getline(f, line); ++n) {
    std::stringstream ss(line);
    std::string what, key;
    ss >> what >> key;
    if (what.empty() || what[0] == '#') continue;
    if ((what != "public" && what != "secret") || !z85_key(key))
      throw InputError(path + ":" + std::to_string(n) + ": expected 'public <40-character Z85 key>' or 'secret <key>'");
    (what == "public" ? k.public_key : k.secret_key) = key;
  }
  if (k.public_key.empty() || k.secret_key.empty()) throw InputError(path + ": needs both a 'public' and a 'secret' line");
  return k;
}

void write_keypair(const std::string& path, const KeyPair& k) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << "public " << k.public_key << "\nsecret " << k.secret_key << "\n";
    if (!f) throw InputError(path + ": cannot write");
  }
  chmod(tmp.c_str(), 0600);
  std::filesystem::rename(tmp, path);
}

std::vector<std::string> read_allow_list(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot read the CURVE allow-list");
  std::vector<std::string> out;
  std::string line;
  for (int n = 1; std::getline(f, line); ++n) {
    // '#' starts a comment only at the start of a line: it is also a Z85 character
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::stringstream ss(line);
    std::string key;
    if (!(ss >> key)) continue;
    if (key == "public") ss >> key;  // a key file's public line is accepted too
    if (!z85_key(key)) throw InputError(path + ":" + std::to_string(n) + ": '" + key + "' is not a 40-character Z85 public key");
    out.push_back(key);
  }
  return out;
}

void make_curve_server(zmq::socket_t& s, const KeyPair& server) {
  s.set(zmq::sockopt::curve_server, 1);
  s.set(zmq::sockopt::curve_secretkey, server.secret_key);
  s.set(zmq::sockopt::zap_domain, "demlab");
}

void make_curve_client(zmq::socket_t& s, const KeyPair& client, const std::string& server_public) {
  s.set(zmq::sockopt::curve_serverkey, server_public);
  s.set(zmq::sockopt::curve_publickey, client.public_key);
  s.set(zmq::sockopt::curve_secretkey, client.secret_key);
}

std::string resolve_server_key(const std::string& key_or_file) {
  if (z85_key(key_or_file)) return key_or_file;
  std::ifstream f(key_or_file);
  if (!f) throw InputError("--curve-server-key '" + key_or_file + "' is neither a Z85 key nor a readable key file");
  std::string what, key;
  while (f >> what >> key)
    if (what == "public" && z85_key(key)) return key;
  throw InputError(key_or_file + ": no 'public <key>' line");
}

ZapHandler::ZapHandler(zmq::context_t& ctx, std::vector<std::string> allowed)
    : sock_(ctx, zmq::socket_type::rep), allowed_(std::move(allowed)) {
  sock_.set(zmq::sockopt::linger, 0);
  sock_.bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { serve(); });
}

ZapHandler::~ZapHandler() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void ZapHandler::serve() {
  while (!stop_) {
    zmq::pollitem_t it{sock_.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&it, 1, std::chrono::milliseconds(100));
    if (!(it.revents & ZMQ_POLLIN)) continue;
    std::vector<zmq::message_t> req;
    if (!recv_frames(sock_, req, true)) continue;
    // RFC 27: version, request id, domain, address, identity, mechanism, credentials...
    std::string version = req.size() > 0 ? req[0].to_string() : "", id = req.size() > 1 ? req[1].to_string() : "";
    const std::string mechanism = req.size() > 5 ? req[5].to_string() : "";
    std::string code = "400", text = "not allowed", user;
    if (mechanism == "CURVE" && req.size() > 6 && req[6].size() == 32) {
      const std::string key = z85_of(static_cast<const std::uint8_t*>(req[6].data()));
      for (const auto& a : allowed_)
        if (a == key) {
          code = "200";
          text = "OK";
          user = key;
        }
      if (code != "200") log_warn("CURVE: refused a client with public key " + key + " from " + (req.size() > 3 ? req[3].to_string() : "?") + " (not on the allow-list)");
    } else {
      log_warn("CURVE: refused a client using mechanism '" + mechanism + "'");
    }
    (code == "200" ? accepted_ : refused_)++;
    send_frames(sock_, {"1.0", id, code, text, user, ""});
  }
}

}  // namespace demlab::bus
