// Command-line arguments of one program or subcommand: positionals and --key value / --key=value
// options, plus declared flags. Every option given must be read; reject_unknown() turns the rest into
// an InputError naming them, so a mistyped option is never silently ignored.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

namespace demlab {

class Args {
 public:
  // command: how messages name the program, e.g. "demlab run" or "dem-solver".
  Args(const std::string& command, int argc, char** argv, const std::set<std::string>& flags = {});
  std::string positional(std::size_t i, const char* what) const;
  std::size_t positional_count() const { return pos_.size(); }
  std::string option(const std::string& key, const std::string& def) const;
  bool has(const std::string& key) const { return opts_.count(key) > 0; }
  long integer(const std::string& key, long def) const;
  bool flag(const std::string& key) const;
  void reject_unknown() const;

 private:
  // marks key as read; throws when it was given last on the line with no value
  void need_value(const std::string& key) const;

  std::string command_;
  std::vector<std::string> pos_;
  std::map<std::string, std::string> opts_;
  std::set<std::string> no_value_;   // options given last on the line, with nothing after them
  mutable std::set<std::string> used_;
};

}  // namespace demlab
