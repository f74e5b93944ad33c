// demlab: the command users type. Subcommands:
//   demlab pack SCENARIO.toml [--out DIR] [--threads T]   build and report the scenario's packing
//   demlab bench [--grains N] [--threads T] [--steps S] [--liggghts] [--json]   engine throughput
//   demlab version
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <omp.h>

#include "cli/cli.hpp"
#include "util/errors.hpp"

#ifndef DEMLAB_VERSION
#define DEMLAB_VERSION "0.0.0"
#endif
#ifndef DEMLAB_GIT_COMMIT
#define DEMLAB_GIT_COMMIT "unknown"
#endif

namespace demlab::cli {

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
        if (i + 1 >= argc) throw InputError("demlab " + command_ + ": option " + a + " needs a value");
        opts_[a] = argv[++i];
      }
    } else {
      pos_.push_back(a);
    }
  }
}

std::string Args::positional(std::size_t i, const char* what) const {
  if (i >= pos_.size()) throw InputError("demlab " + command_ + ": missing argument " + what);
  return pos_[i];
}

std::string Args::option(const std::string& key, const std::string& def) const {
  used_.insert(key);
  auto it = opts_.find(key);
  return it == opts_.end() ? def : it->second;
}

long Args::integer(const std::string& key, long def) const {
  used_.insert(key);
  auto it = opts_.find(key);
  if (it == opts_.end()) return def;
  char* end = nullptr;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (!end || *end || it->second.empty())
    throw InputError("demlab " + command_ + ": " + key + " = '" + it->second + "' is not an integer");
  return v;
}

bool Args::flag(const std::string& key) const {
  used_.insert(key);
  return opts_.count(key) > 0;
}

void Args::reject_unknown() const {
  for (const auto& [k, v] : opts_)
    if (!used_.count(k)) throw InputError("demlab " + command_ + ": unknown option " + k);
}

int default_threads() { return omp_get_max_threads(); }

}  // namespace demlab::cli

namespace {
void usage() {
  std::printf(
      "usage: demlab COMMAND [ARGS]\n"
      "  pack SCENARIO.toml [--out DIR] [--threads T]\n"
      "        build the scenario's packing (pour + settle, surcharge, foundation) and report it\n"
      "  bench [--grains N] [--threads T] [--steps S] [--repeat R] [--liggghts] [--json]\n"
      "        engine throughput on the settled paper bed (particle-steps/s, bytes per grain)\n"
      "  version\n");
}
}  // namespace

int main(int argc, char** argv) {
  using namespace demlab::cli;
  if (argc < 2) {
    usage();
    return 2;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "pack") return cmd_pack(Args(cmd, argc - 2, argv + 2));
    if (cmd == "bench") return cmd_bench(Args(cmd, argc - 2, argv + 2, {"--liggghts", "--json"}));
    if (cmd == "version" || cmd == "--version") {
      std::printf("demlab %s (commit %s)\n", DEMLAB_VERSION, DEMLAB_GIT_COMMIT);
      return 0;
    }
    if (cmd == "help" || cmd == "--help" || cmd == "-h") {
      usage();
      return 0;
    }
    std::fprintf(stderr, "demlab: unknown command '%s'\n", cmd.c_str());
    usage();
    return 2;
  } catch (const demlab::InputError& e) {
    std::fprintf(stderr, "demlab: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "demlab: error: %s\n", e.what());
    return 1;
  }
}
