// demlab: the command users type. Subcommands:
//   demlab run SCENARIO.toml [--out DIR] [--resume] [--overwrite]   the co-simulation to failure
//   demlab pack SCENARIO.toml [--out DIR] [--threads T]   build and report the scenario's packing
//   demlab bench [--grains N] [--threads T] [--steps S] [--liggghts] [--json]   engine throughput
//   demlab version
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <omp.h>

#include "bus/curve.hpp"
#include "cli/cli.hpp"
#include "util/errors.hpp"

#ifndef DEMLAB_VERSION
#define DEMLAB_VERSION "0.0.0"
#endif
#ifndef DEMLAB_GIT_COMMIT
#define DEMLAB_GIT_COMMIT "unknown"
#endif

namespace demlab::cli {

int default_threads() { return omp_get_max_threads(); }

}  // namespace demlab::cli

namespace {
void usage() {
  std::printf(
      "usage: demlab COMMAND [ARGS]\n"
      "  run SCENARIO.toml [--out DIR] [--resume] [--overwrite] [--threads T] [--transport tcp|ipc] [--curve] [--quiet]\n"
      "        the co-simulation: dem-solver, analyzer and load-controller on this machine, loaded to failure\n"
      "  keygen KEYFILE\n"
      "        write a CURVE key pair (public + secret, Z85) for --curve-keys\n"
      "  monitor ENDPOINT [--chains EP] [--count N] [--timeout-s S]\n"
      "        live view of a running dem-solver's data socket (any number of monitors, late joiners welcome)\n"
      "  pack SCENARIO.toml [--out DIR] [--threads T]\n"
      "        build the scenario's packing (pour + settle, surcharge, foundation) and report it\n"
      "  bench [--grains N] [--threads T] [--steps S] [--repeat R] [--liggghts] [--json]\n"
      "        engine throughput on the settled paper bed (particle-steps/s, bytes per grain)\n"
      "  bench-cosim [--grains N] [--threads T] [--repeat R] [--json]\n"
      "        co-simulation costs: snapshot encode/decode, analyzer time per snapshot, solver overhead\n"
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
    if (cmd == "run") return cmd_run(Args("demlab " + cmd, argc - 2, argv + 2, {"--resume", "--overwrite", "--quiet", "--curve"}));
    if (cmd == "keygen") {
      Args a("demlab keygen", argc - 2, argv + 2);
      const std::string file = a.positional(0, "KEYFILE");
      a.reject_unknown();
      const demlab::bus::KeyPair k = demlab::bus::generate_keypair();
      demlab::bus::write_keypair(file, k);
      std::printf("%s: CURVE key pair written (mode 0600); public key %s\n", file.c_str(), k.public_key.c_str());
      return 0;
    }
    if (cmd == "monitor") return cmd_monitor(Args("demlab " + cmd, argc - 2, argv + 2));
    if (cmd == "pack") return cmd_pack(Args("demlab " + cmd, argc - 2, argv + 2));
    if (cmd == "bench-cosim") return cmd_bench_cosim(Args("demlab " + cmd, argc - 2, argv + 2, {"--json"}));
    if (cmd == "bench") return cmd_bench(Args("demlab " + cmd, argc - 2, argv + 2, {"--liggghts", "--json"}));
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
