#include "util/args.hpp"

#include <cstdlib>
#include <memory>
#include <set>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include "util/errors.hpp"

namespace demlab {

namespace {

// the key an option is read by: its last long name ("-j,--jobs" -> "--jobs")
std::string key_of(const std::string& names) {
  std::string key;
  std::size_t a = 0;
  while (a <= names.size()) {
    std::size_t b = names.find(',', a);
    if (b == std::string::npos) b = names.size();
    const std::string n = names.substr(a, b - a);
    if (n.rfind("--", 0) == 0) key = n;
    a = b + 1;
  }
  return key;
}

// "usage: <synopsis>", the summary, then CLI11's list of the options
class SynopsisFormatter : public CLI::Formatter {
 public:
  explicit SynopsisFormatter(const CommandSpec& s) : spec_(s) {}
  std::string make_usage(const CLI::App*, std::string) const override {
    return "usage: " + spec_.synopsis + "\n  " + spec_.summary + "\n";
  }
  std::string make_description(const CLI::App*) const override { return ""; }
  std::string make_positionals(const CLI::App*) const override { return ""; }

 private:
  const CommandSpec& spec_;
};

}  // namespace

Args::Args(const CommandSpec& spec, int argc, char** argv) : command_(spec.name) {
  CLI::App app(spec.summary, spec.name);
  app.formatter(std::make_shared<SynopsisFormatter>(spec));
  app.set_help_flag("-h,--help", "print this help and run nothing");
  app.allow_extras(false);
  std::map<std::string, std::string> values;
  std::map<std::string, CLI::Option*> opts;
  std::set<std::string> flags;
  for (const OptionSpec& o : spec.options) {
    const std::string key = key_of(o.names);
    if (key.empty() || keys_.count(key)) throw std::logic_error(spec.name + ": bad option declaration '" + o.names + "'");
    keys_.insert(key);
    if (o.value.empty()) flags.insert(key);
    opts[key] = o.value.empty() ? app.add_flag(o.names, o.help) : app.add_option(o.names, values[key], o.help)->type_name(o.value);
  }
  app.add_option("args", pos_, "positional arguments");
  // CLI11 reads arguments from the back of a vector
  std::vector<std::string> av;
  for (int i = argc - 1; i >= 0; --i) av.emplace_back(argv[i]);
  try {
    app.parse(av);
  } catch (const CLI::CallForHelp&) {
    help_text_ = app.help();
    return;
  } catch (const CLI::ExtrasError& e) {
    // name the first extra that looks like an option; the rest of the line is then not interpreted
    for (const std::string& x : app.remaining())
      if (x.rfind("-", 0) == 0) throw InputError(spec.name + ": unknown option " + x.substr(0, x.find('=')) + " (" + spec.name + " --help lists the options)");
    throw InputError(spec.name + ": unexpected argument " + (app.remaining().empty() ? std::string("") : app.remaining().front()));
  } catch (const CLI::ArgumentMismatch& e) {
    for (const auto& [key, o] : opts)
      if (std::string(e.what()).find(key) != std::string::npos) throw InputError(spec.name + ": option " + key + " needs a value");
    throw InputError(spec.name + ": " + e.what());
  } catch (const CLI::ParseError& e) {
    throw InputError(spec.name + ": " + e.what());
  }
  for (const auto& [key, o] : opts)
    if (o->count() > 0) given_[key] = flags.count(key) ? "1" : values[key];
}

void Args::declared(const std::string& key) const {
  if (!keys_.count(key)) throw std::logic_error(command_ + " reads option " + key + ", which its CommandSpec does not declare");
  used_.insert(key);
}

std::string Args::positional(std::size_t i, const char* what) const {
  if (i >= pos_.size()) throw InputError(command_ + ": missing argument " + what);
  return pos_[i];
}

bool Args::has(const std::string& key) const {
  declared(key);
  return given_.count(key) > 0;
}

std::string Args::option(const std::string& key, const std::string& def) const {
  declared(key);
  auto it = given_.find(key);
  return it == given_.end() ? def : it->second;
}

long Args::integer(const std::string& key, long def) const {
  declared(key);
  auto it = given_.find(key);
  if (it == given_.end()) return def;
  char* end = nullptr;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (!end || *end || it->second.empty())
    throw InputError(command_ + ": " + key + " = '" + it->second + "' is not an integer");
  return v;
}

bool Args::flag(const std::string& key) const {
  declared(key);
  return given_.count(key) > 0;
}

void Args::reject_unknown() const {
  for (const auto& [k, v] : given_)
    if (!used_.count(k)) throw InputError(command_ + ": unknown option " + k);
}

}  // namespace demlab
