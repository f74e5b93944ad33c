// analyzer: force chains of every snapshot (see analyzer_service.hpp).
//   analyzer --connect-data EP [--bind EP] [--endpoints-file F] [--alpha-deg A] [--no-stress-filter]
//            [--idle-exit-ms N]
#include <cstdio>
#include <cstdlib>

#include "service/analyzer_service.hpp"
#include "util/args.hpp"
#include "util/errors.hpp"

int main(int argc, char** argv) {
  try {
    const demlab::CommandSpec spec{"analyzer", "analyzer --connect-data EP [--bind EP] [--endpoints-file F] [--alpha-deg A] [--no-stress-filter] [--idle-exit-ms N]", "force chains of every snapshot: particle stresses, Peters chains, graph statistics, published and stored", {
        {"--connect-data", "EP", "the solver's data socket"},
        {"--bind", "EP", "the chain-report socket (PUB) to bind"},
        {"--endpoints-file", "F", "write the bound endpoint here"},
        {"--alpha-deg", "A", "the chain alignment tolerance [deg]"},
        {"--no-stress-filter", "", "keep every particle, not only the highly stressed"},
        {"--delay-ms", "N", "wait this long per snapshot (tests of a slow reader)"},
        {"--idle-exit-ms", "N", "exit when no snapshot arrives for this long [ms]"},
        {"--curve-keys", "KEYFILE", "this server's CURVE key pair"},
        {"--curve-allow", "ALLOWFILE", "the clients' public CURVE keys allowed to connect"},
        {"--curve-server-key", "KEY", "the solver's public CURVE key"},
}};
    const demlab::Args a(spec, argc - 1, argv + 1);
    if (a.help()) {
      std::printf("%s", a.help_text().c_str());
      return 0;
    }
    demlab::ana::AnalyzerOptions o;
    o.connect_data = a.option("--connect-data", "");
    o.bind = a.option("--bind", o.bind);
    o.endpoints_file = a.option("--endpoints-file", "");
    const std::string alpha = a.option("--alpha-deg", "45");
    char* end = nullptr;
    o.alpha_deg = std::strtod(alpha.c_str(), &end);
    if (!end || *end || !(o.alpha_deg > 0 && o.alpha_deg < 90))
      throw demlab::InputError("analyzer: --alpha-deg = '" + alpha + "'; allowed: (0, 90) degrees");
    o.stress_filter = !a.flag("--no-stress-filter");
    o.idle_exit_ms = static_cast<int>(a.integer("--idle-exit-ms", 0));
    o.delay_ms = static_cast<int>(a.integer("--delay-ms", 0));
    o.curve_keys = a.option("--curve-keys", "");
    o.curve_allow = a.option("--curve-allow", "");
    o.curve_server_key = a.option("--curve-server-key", "");
    a.reject_unknown();
    if (o.connect_data.empty()) throw demlab::InputError("analyzer: --connect-data EP (the dem-solver's data socket) is required");
    return demlab::ana::run_analyzer(o);
  } catch (const demlab::InputError& e) {
    std::fprintf(stderr, "analyzer: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "analyzer: error: %s\n", e.what());
    return 1;
  }
}
