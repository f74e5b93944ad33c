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
    demlab::Args a("analyzer", argc - 1, argv + 1, {"--no-stress-filter"});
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
