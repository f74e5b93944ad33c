// demlab: the command users type. Its commands and their options are declared in cli/commands.cpp;
// this file only picks the command, parses its line and calls it.
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <omp.h>

#include "bus/curve.hpp"
#include "cli/cli.hpp"
#include "cli/commands.hpp"
#include "core/physics.hpp"
#include "scenario/scenario.hpp"
#include "scenario/sweep.hpp"
#include "util/errors.hpp"
#include "util/version.hpp"

namespace demlab::cli {

int default_threads() { return omp_get_max_threads(); }

int cmd_check(const Args& a) {
  a.reject_unknown();
  if (a.positional_count() == 0) throw InputError("demlab check: give one or more scenario or sweep files");
  for (std::size_t k = 0; k < a.positional_count(); ++k) {
    const std::string f = a.positional(k, "FILE");
    std::ifstream in(f);
    std::stringstream ss;
    ss << in.rdbuf();
    if (ss.str().find("[sweep]") != std::string::npos) {
      const auto sw = scn::load_sweep(f, dem::physics_fingerprint());
      std::printf("%s: sweep '%s', %zu cases on %s\n", f.c_str(), sw.name.c_str(), sw.cases.size(), sw.base_path.c_str());
    } else {
      const auto sc = scn::load_scenario(f);
      const auto ladder = scn::load_ladder(sc);
      std::printf("%s: scenario '%s', %d grains (%s), %zu load steps %.4g-%.4g kPa\n", f.c_str(), sc.name.c_str(), sc.grains.count,
                  sc.grains.source.c_str(), ladder.size(), ladder.front(), ladder.back());
    }
  }
  return 0;
}

int cmd_keygen(const Args& a) {
  const std::string file = a.positional(0, "KEYFILE");
  a.reject_unknown();
  const bus::KeyPair k = bus::generate_keypair();
  bus::write_keypair(file, k);
  std::printf("%s: CURVE key pair written (mode 0600); public key %s\n", file.c_str(), k.public_key.c_str());
  return 0;
}

}  // namespace demlab::cli

namespace {

void usage() {
  std::printf("usage: demlab COMMAND [ARGS]   (demlab COMMAND --help: one command)\n");
  for (const demlab::CommandSpec& c : demlab::cli::command_specs())
    std::printf("  %s\n        %s\n", c.synopsis.c_str() + std::string("demlab ").size(), c.summary.c_str());
}

int main_version() {
  std::printf("demlab %s (commit %s)\n", DEMLAB_VERSION, demlab::git_commit());
  return 0;
}

// the command a line names: "gap selftest", "gap fields", "gap observations", "gap library build" and
// "gap library info" are commands of their own
std::string command_name(int argc, char** argv) {
  const std::string cmd = argv[1];
  if (cmd == "gap" && argc > 2) {
    const std::string sub = argv[2];
    if (sub == "selftest" || sub == "fields" || sub == "observations") return cmd + " " + sub;
    if (sub == "library" && argc > 3) return cmd + " " + sub + " " + argv[3];
  }
  return cmd;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace demlab::cli;
  if (argc < 2) {
    usage();
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "--version") return main_version();
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    usage();
    return 0;
  }
  const demlab::CommandSpec* spec = find_command(command_name(argc, argv));
  if (!spec) {
    std::fprintf(stderr, "demlab: unknown command '%s'\n", cmd.c_str());
    usage();
    return 2;
  }
  try {
    // --dashboard takes an optional port: a bare one means the default, 8765
    std::vector<std::string> line(argv + 2, argv + argc);
    if (cmd == "run")
      for (std::size_t k = 0; k < line.size(); ++k)
        if (line[k] == "--dashboard" && (k + 1 == line.size() || line[k + 1].empty() || !std::isdigit(static_cast<unsigned char>(line[k + 1][0]))))
          line[k] = "--dashboard=8765";
    std::vector<char*> av;
    for (auto& a : line) av.push_back(a.data());
    // "gap selftest ..." keeps "selftest" as the first positional, which cmd_gap dispatches on
    const Args args(*spec, static_cast<int>(av.size()), av.data());
    if (args.help()) {
      std::printf("%s", args.help_text().c_str());
      return 0;
    }
    if (cmd == "run") return cmd_run(args);
    if (cmd == "plot") return cmd_plot(args);
    if (cmd == "report") return cmd_report(args);
    if (cmd == "check") return cmd_check(args);
    if (cmd == "keygen") return cmd_keygen(args);
    if (cmd == "sweep") return cmd_sweep(args);
    if (cmd == "gap") return cmd_gap(args);
    if (cmd == "monitor") return cmd_monitor(args);
    if (cmd == "dashboard") return cmd_dashboard(args);
    if (cmd == "pack") return cmd_pack(args);
    if (cmd == "bench-cosim") return cmd_bench_cosim(args);
    if (cmd == "bench") return cmd_bench(args);
    args.reject_unknown();
    return main_version();   // "version", the one command left in the table
  } catch (const demlab::InputError& e) {
    std::fprintf(stderr, "demlab: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "demlab: error: %s\n", e.what());
    return 1;
  }
}
