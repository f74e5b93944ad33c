// Who may read the dashboard. On a loopback bind (127.0.0.1, ::1, localhost) only this host's users
// can connect and no token is asked. On any other address, even another loopback one such as
// 127.0.0.2, a token is required: generated at start (or read from --token-file, so a restarted
// dashboard keeps it and open pages recover), printed once, and checked on every /api/ request
// (header "Authorization: Bearer TOKEN" or query "?token=TOKEN", the only way an EventSource can send
// it). The page itself (HTML, JS, CSS) holds no data and is served to anyone, so it can ask for the
// token.
#pragma once

#include <string>

namespace demlab::dash {

// True for the addresses that need no token.
bool is_loopback_default(const std::string& bind_address);

// 32 hex characters from /dev/urandom (128 bits). Throws std::runtime_error if it cannot read it.
std::string generate_token();

// The token in `path` (first line, 16-128 characters of [A-Za-z0-9_-]); when the file does not exist,
// a new token written there with mode 0600. InputError naming the file when it holds something else.
std::string load_or_create_token(const std::string& path);

class AccessPolicy {
 public:
  AccessPolicy() = default;                           // no token: everything allowed
  explicit AccessPolicy(std::string token) : token_(std::move(token)) {}
  bool required() const { return !token_.empty(); }
  const std::string& token() const { return token_; }
  // 0 = allowed; 401 = no token given; 403 = a wrong token. Comparison in constant time.
  int check(const std::string& authorization_header, const std::string& query_token) const;

 private:
  std::string token_;
};

}  // namespace demlab::dash
