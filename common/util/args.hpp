// Command-line arguments of one program or subcommand, parsed by CLI11 against the command's
// declaration (CommandSpec): positionals, --key value / --key=value options and flags. CLI11 rejects an
// option the command does not declare and an option given without its value, and prints the
// command's --help from the same declaration, so every command's help lists exactly what it accepts.
// Every option given must also be read: reject_unknown() names the rest, so an option that this use
// of the command ignores (e.g. a selftest option given to a plain diagnosis) is never silently dropped.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

namespace demlab {

struct OptionSpec {
  std::string names;   // "--out", or "-j,--jobs": the last long name is the key the command reads
  std::string value;   // the value's name in --help ("DIR"); empty for a flag, which takes no value
  std::string help;    // one line for --help
};

struct CommandSpec {
  std::string name;       // how messages name the program, e.g. "demlab run" or "dem-solver"
  std::string synopsis;   // the usage line after "usage: ", e.g. "demlab run SCENARIO.toml [--out DIR]"
  std::string summary;    // what the command does, one sentence
  std::vector<OptionSpec> options;
};

class Args {
 public:
  // Parses argv[0..argc) (the arguments after the command's name). Throws InputError naming the
  // command and the option at fault. With -h or --help anywhere, help() is true and nothing else is checked.
  Args(const CommandSpec& spec, int argc, char** argv);
  bool help() const { return !help_text_.empty(); }
  const std::string& help_text() const { return help_text_; }

  std::string positional(std::size_t i, const char* what) const;
  std::size_t positional_count() const { return pos_.size(); }
  std::string option(const std::string& key, const std::string& def) const;
  bool has(const std::string& key) const;
  long integer(const std::string& key, long def) const;
  bool flag(const std::string& key) const;
  void reject_unknown() const;

 private:
  void declared(const std::string& key) const;   // a read of an undeclared key is a bug: std::logic_error

  std::string command_;
  std::string help_text_;
  std::vector<std::string> pos_;
  std::map<std::string, std::string> given_;   // key -> value ("1" for a flag), options given only
  std::set<std::string> keys_;                 // every declared key
  mutable std::set<std::string> used_;
};

}  // namespace demlab
