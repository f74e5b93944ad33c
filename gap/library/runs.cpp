#include "library/runs.hpp"

#include <filesystem>

#include "util/errors.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;

driver::Settings run_settings(const Library& lib) {
  driver::Settings st;
  st.scenario_path = (lib.dir / "scenario.toml").string();
  st.base_text = lib.scenario_text;
  st.base_dir = fs::absolute(lib.dir).string();
  st.base = lib.base;
  st.common = {{"loading.max_kPa", toml_float(lib.manifest.cap_kPa)}};
  return st;
}

std::string run_text(const Library& lib, const driver::Settings& st, const std::string& candidate, double magnitude, int seed) {
  std::vector<std::pair<std::string, std::string>> ov;
  if (candidate != "none" && candidate != "baseline") {
    const auto it = std::find_if(lib.catalogue.begin(), lib.catalogue.end(), [&](const Candidate& c) { return c.name == candidate; });
    if (it == lib.catalogue.end()) throw InputError("'" + candidate + "' is not a candidate of the library " + lib.dir.string());
    ov = it->overrides(magnitude);
  }
  return driver::seeded(st, ov, seed, true);
}

}  // namespace demlab::gap::library
