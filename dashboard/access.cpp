#include "dashboard/access.hpp"

#include <cctype>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

#include "util/errors.hpp"

namespace demlab::dash {

namespace {

bool token_chars_ok(const std::string& t) {
  if (t.size() < 16 || t.size() > 128) return false;
  for (char c : t)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) return false;
  return true;
}

// constant time in the length of `given`: a wrong guess learns nothing from the time taken
bool same(const std::string& given, const std::string& token) {
  unsigned diff = given.size() == token.size() ? 0u : 1u;
  for (std::size_t k = 0; k < given.size(); ++k) diff |= static_cast<unsigned char>(given[k]) ^ static_cast<unsigned char>(token[k % token.size()]);
  return diff == 0;
}

}  // namespace

bool is_loopback_default(const std::string& a) { return a == "127.0.0.1" || a == "::1" || a == "localhost"; }

std::string generate_token() {
  std::ifstream r("/dev/urandom", std::ios::binary);
  unsigned char b[16];
  if (!r.read(reinterpret_cast<char*>(b), sizeof b)) throw std::runtime_error("cannot read /dev/urandom for the dashboard token");
  std::string t;
  char h[3];
  for (unsigned char c : b) {
    std::snprintf(h, sizeof h, "%02x", c);
    t += h;
  }
  return t;
}

std::string load_or_create_token(const std::string& path) {
  std::ifstream in(path);
  if (in) {
    std::string t;
    std::getline(in, t);
    if (!token_chars_ok(t))
      throw InputError("demlab dashboard --token-file " + path + ": the first line is not a token (16-128 characters of A-Z a-z 0-9 - _); delete the file to get a new one");
    return t;
  }
  const std::string t = generate_token();
  // created 0600 from the start: the token is never readable by others, not even for a moment
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  const std::string line = t + "\n";
  if (fd < 0 || ::write(fd, line.data(), line.size()) != static_cast<ssize_t>(line.size()))
    throw InputError("demlab dashboard --token-file " + path + ": cannot create the file (does its folder exist?)");
  ::close(fd);
  return t;
}

int AccessPolicy::check(const std::string& authorization, const std::string& query_token) const {
  if (!required()) return 0;
  std::string given = query_token;
  const std::string bearer = "Bearer ";
  if (given.empty() && authorization.compare(0, bearer.size(), bearer) == 0) given = authorization.substr(bearer.size());
  if (given.empty()) return 401;
  return same(given, token_) ? 0 : 403;
}

}  // namespace demlab::dash
