#include <cmath>
#include <cstdio>
#include <map>

#include "core/physics.hpp"
#include "library/build.hpp"
#include "library/plan.hpp"
#include "library/diagnose.hpp"
#include "library/observe.hpp"
#include "library/store.hpp"
#include "library/validate.hpp"

namespace demlab::gap::library {

namespace {

// Each candidate direction's detection limit (inference::detectable) on the rows of the baseline's
// first packing read as an observation: the smallest change from the baseline value that is
// detectable, by bisection between the baseline and the span's end (detectability grows with the
// change wherever the response is monotone).
void print_detection_limits(const Library& L) {
  const LibraryRun* base = nullptr;
  for (const auto& r : L.runs)
    if (r.point.is_baseline() && (!base || r.point.seed < base->point.seed)) base = &r;
  if (!base || L.manifest.cap_kPa <= 0) return;
  const Observations obs = as_observation(base->result, base->id);
  const std::vector<Feature> f = make_features(obs, Holdout{});
  const emulator::Emulator emu = emulator_for(L, f, obs.curve.load_kPa.front());
  if (emu.candidates().empty()) return;
  const inference::Observed o = observed_rows(L, f, obs);
  std::printf("  detection limits on the rows of the baseline's seed %d (9 in 10 told from the baseline at evidence ratio 10):\n", base->point.seed);
  for (std::size_t c = 0; c < emu.candidates().size(); ++c) {
    const Candidate& k = emu.candidates()[c];
    const auto [a, b] = emu.span(c);
    std::string line;
    for (const double end : {b, a}) {
      if (std::fabs(end - k.baseline) <= 1e-12 * std::max(1.0, std::fabs(end))) continue;
      const auto det = [&](double x) { return inference::detectable(emu, c, x, o, L.base.loading.coarse_step_kPa); };
      char buf[96];
      if (!det(end)) {
        std::snprintf(buf, sizeof buf, "%snot detectable up to %.4g", line.empty() ? "" : "; ", end);
      } else {
        double near = k.baseline, far = end;
        for (int it = 0; it < 10; ++it) {
          const double mid = 0.5 * (near + far);
          (det(mid) ? far : near) = mid;
        }
        std::snprintf(buf, sizeof buf, "%s%.4g", line.empty() ? "" : "; ", far);
      }
      line += buf;
    }
    std::printf("    %-20s %s\n", k.name.c_str(), line.c_str());
  }
}

}  // namespace

int print_library_info(const std::filesystem::path& lib) {
  const Library L = read_library(lib, false);
  const Manifest& m = L.manifest;
  const bool current = m.fingerprint == dem::physics_fingerprint();
  std::printf("library %s\n", lib.string().c_str());
  std::printf("  scenario    %s (hash %s), %s\n", (lib / "scenario.toml").string().c_str(), m.scenario_hash.c_str(), L.base.name.c_str());
  std::printf("  physics     %s%s\n", m.fingerprint.c_str(), current ? " (this engine's)" : (" -- NOT this engine's (" + dem::physics_fingerprint() + "): rebuild it").c_str());
  std::printf("  seeds       %d planned for the candidates, %d for the baseline\n", m.seeds, m.baseline_seeds);
  if (m.cap_kPa > 0) std::printf("  load cap    %.3f kPa (the candidates' runs stop there)\n", m.cap_kPa);
  if (!m.field_loads_kPa.empty()) {
    std::string loads;
    for (double p : m.field_loads_kPa) loads += (loads.empty() ? "" : ", ") + toml_float(p);
    const long with = std::count_if(L.runs.begin(), L.runs.end(), [](const LibraryRun& r) { return r.has_fields; });
    std::printf("  field rows  at %s kPa (shear strain per region, chain statistics); %ld of %zu runs have them\n", loads.c_str(), with, L.runs.size());
  }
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
  print_detection_limits(L);
  return 0;
}

}  // namespace demlab::gap::library
