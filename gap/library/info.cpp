#include <cstdio>
#include <map>

#include "core/physics.hpp"
#include "library/build.hpp"
#include "library/plan.hpp"
#include "library/store.hpp"

namespace demlab::gap::library {

int print_library_info(const std::filesystem::path& lib) {
  const Library L = read_library(lib, false);
  const Manifest& m = L.manifest;
  const bool current = m.fingerprint == dem::physics_fingerprint();
  std::printf("library %s\n", lib.string().c_str());
  std::printf("  scenario    %s (hash %s), %s\n", (lib / "scenario.toml").string().c_str(), m.scenario_hash.c_str(), L.base.name.c_str());
  std::printf("  physics     %s%s\n", m.fingerprint.c_str(), current ? " (this engine's)" : (" -- NOT this engine's (" + dem::physics_fingerprint() + "): rebuild it").c_str());
  std::printf("  seeds       %d planned\n", m.seeds);
  if (m.cap_kPa > 0) std::printf("  load cap    %.3f kPa (the candidates' runs stop there)\n", m.cap_kPa);
  std::printf("  runs        %ld of %ld done, %.0f run-s, %.0f s wall (last at -j %d)\n", m.runs_done, m.runs_planned, m.run_seconds, m.build_wall_seconds, m.jobs);
  // seeds done per (candidate, magnitude)
  std::map<std::pair<std::string, double>, int> done;
  for (const auto& r : L.runs) ++done[{r.point.candidate, r.point.magnitude}];
  std::printf("  %-20s %-8s %s\n", "candidate", "unit", "magnitudes (seeds done)");
  std::printf("  %-20s %-8s 0 (%d)\n", "baseline", "", done[{"baseline", 0.0}]);
  for (const Candidate& c : L.catalogue) {
    std::string line;
    for (int d : directions(c))
      for (double x : magnitudes(c, d)) {
        char b[64];
        std::snprintf(b, sizeof b, "%s%.4g (%d)", line.empty() ? "" : ", ", x, done[{c.name, x}]);
        line += b;
      }
    std::printf("  %-20s %-8s baseline %.4g; %s\n", c.name.c_str(), c.unit.c_str(), c.baseline, line.c_str());
  }
  return 0;
}

}  // namespace demlab::gap::library
