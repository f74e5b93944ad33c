// Command-line plumbing shared by the demlab subcommands.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

namespace demlab::cli {

// Parsed arguments of one subcommand: positionals and --key value / --flag options.
// Every option must be read; reject_unknown() turns the rest into an InputError naming them.
class Args {
 public:
  Args(const std::string& command, int argc, char** argv, const std::set<std::string>& flags = {});
  std::string positional(std::size_t i, const char* what) const;
  std::size_t positional_count() const { return pos_.size(); }
  std::string option(const std::string& key, const std::string& def) const;
  long integer(const std::string& key, long def) const;
  bool flag(const std::string& key) const;
  void reject_unknown() const;

 private:
  std::string command_;
  std::vector<std::string> pos_;
  std::map<std::string, std::string> opts_;
  mutable std::set<std::string> used_;
};

int default_threads();
int cmd_pack(const Args& args);
int cmd_bench(const Args& args);

}  // namespace demlab::cli
