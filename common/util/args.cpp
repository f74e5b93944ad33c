#include "util/args.hpp"

#include <cstdlib>

#include "util/errors.hpp"

namespace demlab {

Args::Args(const std::string& command, int argc, char** argv, const std::set<std::string>& flags) : command_(command) {
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) == 0) {
      const auto eq = a.find('=');
      if (eq != std::string::npos) {
        opts_[a.substr(0, eq)] = a.substr(eq + 1);
      } else if (flags.count(a)) {
        opts_[a] = "1";
      } else {
        // an option last on the line has no value: an error when it is read, "unknown" when it never is
        if (i + 1 >= argc) {
          no_value_.insert(a);
          opts_[a] = "";
        } else {
          opts_[a] = argv[++i];
        }
      }
    } else {
      pos_.push_back(a);
    }
  }
}

std::string Args::positional(std::size_t i, const char* what) const {
  if (i >= pos_.size()) throw InputError(command_ + ": missing argument " + what);
  return pos_[i];
}

void Args::need_value(const std::string& key) const {
  used_.insert(key);
  if (no_value_.count(key)) throw InputError(command_ + ": option " + key + " needs a value");
}

std::string Args::option(const std::string& key, const std::string& def) const {
  need_value(key);
  auto it = opts_.find(key);
  return it == opts_.end() ? def : it->second;
}

long Args::integer(const std::string& key, long def) const {
  need_value(key);
  auto it = opts_.find(key);
  if (it == opts_.end()) return def;
  char* end = nullptr;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (!end || *end || it->second.empty())
    throw InputError(command_ + ": " + key + " = '" + it->second + "' is not an integer");
  return v;
}

bool Args::flag(const std::string& key) const {
  used_.insert(key);
  return opts_.count(key) > 0;
}

void Args::reject_unknown() const {
  for (const auto& [k, v] : opts_)
    if (!used_.count(k)) throw InputError(command_ + ": unknown option " + k);
}

}  // namespace demlab
