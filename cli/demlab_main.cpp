// demlab: the command users type. Subcommands:
//   demlab run SCENARIO.toml [--out DIR] [--resume] [--overwrite]   the co-simulation to failure
//   demlab pack SCENARIO.toml [--out DIR] [--threads T]   build and report the scenario's packing
//   demlab bench [--grains N] [--threads T] [--steps S] [--liggghts] [--json]   engine throughput
//   demlab version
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
#include "core/physics.hpp"
#include "scenario/scenario.hpp"
#include "scenario/sweep.hpp"
#include "util/errors.hpp"
#include "util/version.hpp"

namespace demlab::cli {

int default_threads() { return omp_get_max_threads(); }

}  // namespace demlab::cli

namespace {
// one entry per command: its synopsis and what it does (`demlab CMD --help` prints its own)
struct CommandHelp {
  const char* name;       // what the user types after `demlab`
  const char* synopsis;
  const char* summary;
};
constexpr CommandHelp kCommands[] = {
    {"run", "run SCENARIO.toml [--out DIR] [--resume] [--overwrite] [--threads T] [--transport tcp|ipc] [--curve] [--no-figures] [--quiet] [--dashboard [PORT]]",
     "the co-simulation: dem-solver, analyzer and load-controller on this machine, loaded to failure"},
    {"sweep", "sweep SWEEP.toml [-j N] [--out DIR] [--executor local|slurm] [--retries R] [--threads T] [--dry-run]",
     "one demlab run per parameter set; resumable; manifest.json and aggregate.csv"},
    {"gap",
     "gap --observed OBS --scenario BASE.toml [--effects LIST] [--holdout SPEC] [--seeds K] [--leaders L] [--confirm C] "
     "[--mean-steps M] [--leader-steps K] [--evaluate NAME=VALUE,...] [--max-kPa P|auto|none] [-j N] [--threads T] [--executor local|slurm] [--partition P] [--retries R] --out DIR",
     "sim-to-real gap diagnosis: where the gap lies, which candidate effect explains it, how far it shrinks (docs/gap.md)"},
    {"gap selftest",
     "gap selftest --scenario BASE.toml [--trials N] [--seed S] [--only I,J] [--noise-mm E] [--fields F1,F2] [--field-noise S] [--hold-course E] [--max-kPa P|none] [--no-truth] [--cache DIR] "
     "[the diagnosis options of `gap`] [-j N] --out DIR",
     "blind check of the diagnosis on pseudo-observations with a hidden effect; selftest.json"},
    {"gap fields", "gap fields RUN_DIR --loads P1,P2,... [--cell-mm C] [--sigma S] [--fringe-kPa F|auto] [--pixel-mm P] --out FILE.h5",
     "field observations (fields.h5: the DIC-like maximum shear strain, the chain statistics and, with --fringe-kPa, a synthetic "
     "photoelastic image at the given loads) from a demlab results folder"},
    {"gap observations", "gap observations OBS [--holdout SPEC]",
     "the rows an observation folder gives `demlab gap` (settlements, holds, fields, images, chain statistics), checked, without running anything"},
    {"plot", "plot settlement|chains|photoelastic|strain|all|sweep DIR [--step K] [--fringe-kPa F] [--out FILE]",
     "figures (PNG) from a results or sweep folder"},
    {"report", "report DIR [--out FILE]", "a self-contained HTML report: scenario, figures, tables, the paper's findings beside demlab's"},
    {"check", "check FILE...", "validate scenario and sweep files without running anything"},
    {"keygen", "keygen KEYFILE", "write a CURVE key pair (public + secret, Z85) for --curve-keys"},
    {"monitor", "monitor ENDPOINT [--chains EP] [--count N] [--timeout-s S]",
     "live view of a running dem-solver's data socket (any number of monitors, late joiners welcome)"},
    {"dashboard", "dashboard --connect-data EP [--connect-chains EP] [--results DIR] [--port 8765] [--bind 127.0.0.1] [--token-file F] [--url-file F]",
     "live web page of a run: curve, hold, force chains, status (docs/dashboard.md); a token is required off 127.0.0.1"},
    {"pack", "pack SCENARIO.toml [--out DIR] [--threads T]", "build the scenario's packing (pour + settle, surcharge, foundation) and report it"},
    {"bench", "bench [--grains N] [--threads T] [--steps S] [--repeat R] [--liggghts] [--json]",
     "engine throughput on the settled paper bed (particle-steps/s, bytes per grain)"},
    {"bench-cosim", "bench-cosim [--grains N] [--threads T] [--repeat R] [--json]",
     "co-simulation costs: snapshot encode/decode, analyzer time per snapshot, solver overhead"},
    {"version", "version", "the version and the commit it was built from"},
};

void usage() {
  std::printf("usage: demlab COMMAND [ARGS]   (demlab COMMAND --help: one command)\n");
  for (const CommandHelp& c : kCommands) std::printf("  %s\n        %s\n", c.synopsis, c.summary);
}

// `demlab CMD --help` (or -h) anywhere after the command prints that command's synopsis and runs nothing;
// false for an unknown command, which is reported as such
bool command_help(int argc, char** argv) {
  bool asked = false;
  for (int k = 2; k < argc; ++k) asked = asked || std::string(argv[k]) == "--help" || std::string(argv[k]) == "-h";
  if (!asked) return false;
  std::string name = argv[1];
  if (name == "gap" && argc > 2 && (std::string(argv[2]) == "selftest" || std::string(argv[2]) == "fields" ||
                                      std::string(argv[2]) == "observations")) name = "gap " + std::string(argv[2]);
  for (const CommandHelp& c : kCommands) {
    if (name != c.name) continue;
    std::printf("usage: demlab %s\n  %s\n", c.synopsis, c.summary);
    return true;
  }
  return false;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace demlab::cli;
  if (argc < 2) {
    usage();
    return 2;
  }
  const std::string cmd = argv[1];
  if (command_help(argc, argv)) return 0;
  try {
    if (cmd == "run") {
      // --dashboard takes an optional port: a bare one means the default, 8765
      std::vector<std::string> keep(argv + 2, argv + argc);
      for (std::size_t k = 0; k < keep.size(); ++k)
        if (keep[k] == "--dashboard" && (k + 1 == keep.size() || keep[k + 1].empty() || !std::isdigit(static_cast<unsigned char>(keep[k + 1][0]))))
          keep[k] = "--dashboard=8765";
      std::vector<char*> av;
      for (auto& a : keep) av.push_back(a.data());
      return cmd_run(Args("demlab " + cmd, static_cast<int>(av.size()), av.data(), {"--resume", "--overwrite", "--quiet", "--curve", "--no-figures"}));
    }
    if (cmd == "plot") return cmd_plot(Args("demlab " + cmd, argc - 2, argv + 2));
    if (cmd == "report") return cmd_report(Args("demlab " + cmd, argc - 2, argv + 2));
    if (cmd == "check") {
      // validates scenario and sweep files without running anything
      Args a("demlab check", argc - 2, argv + 2);
      a.reject_unknown();
      if (a.positional_count() == 0) throw demlab::InputError("demlab check: give one or more scenario or sweep files");
      for (std::size_t k = 0; k < a.positional_count(); ++k) {
        const std::string f = a.positional(k, "FILE");
        std::ifstream in(f);
        std::stringstream ss;
        ss << in.rdbuf();
        if (ss.str().find("[sweep]") != std::string::npos) {
          const auto sw = demlab::scn::load_sweep(f, demlab::dem::physics_fingerprint());
          std::printf("%s: sweep '%s', %zu cases on %s\n", f.c_str(), sw.name.c_str(), sw.cases.size(), sw.base_path.c_str());
        } else {
          const auto sc = demlab::scn::load_scenario(f);
          const auto ladder = demlab::scn::load_ladder(sc);
          std::printf("%s: scenario '%s', %d grains (%s), %zu load steps %.4g-%.4g kPa\n", f.c_str(), sc.name.c_str(), sc.grains.count,
                      sc.grains.source.c_str(), ladder.size(), ladder.front(), ladder.back());
        }
      }
      return 0;
    }
    if (cmd == "keygen") {
      Args a("demlab keygen", argc - 2, argv + 2);
      const std::string file = a.positional(0, "KEYFILE");
      a.reject_unknown();
      const demlab::bus::KeyPair k = demlab::bus::generate_keypair();
      demlab::bus::write_keypair(file, k);
      std::printf("%s: CURVE key pair written (mode 0600); public key %s\n", file.c_str(), k.public_key.c_str());
      return 0;
    }
    if (cmd == "sweep") {
      // -j N is the usual spelling for the concurrency limit
      std::vector<char*> av(argv + 2, argv + argc);
      static char jobs[] = "--jobs";
      for (auto& a : av)
        if (std::string(a) == "-j") a = jobs;
      return cmd_sweep(Args("demlab " + cmd, static_cast<int>(av.size()), av.data(), {"--dry-run", "--no-figures"}));
    }
    if (cmd == "gap") {
      std::vector<char*> av(argv + 2, argv + argc);
      static char jobs[] = "--jobs";
      for (auto& a : av)
        if (std::string(a) == "-j") a = jobs;
      return cmd_gap(Args("demlab " + cmd, static_cast<int>(av.size()), av.data(), {"--no-truth"}));
    }
    if (cmd == "monitor") return cmd_monitor(Args("demlab " + cmd, argc - 2, argv + 2));
    if (cmd == "dashboard") return cmd_dashboard(Args("demlab " + cmd, argc - 2, argv + 2));
    if (cmd == "pack") return cmd_pack(Args("demlab " + cmd, argc - 2, argv + 2));
    if (cmd == "bench-cosim") return cmd_bench_cosim(Args("demlab " + cmd, argc - 2, argv + 2, {"--json"}));
    if (cmd == "bench") return cmd_bench(Args("demlab " + cmd, argc - 2, argv + 2, {"--liggghts", "--json"}));
    if (cmd == "version" || cmd == "--version") {
      std::printf("demlab %s (commit %s)\n", DEMLAB_VERSION, demlab::git_commit());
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
