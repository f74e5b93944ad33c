#include "dashboard/results_folder.hpp"

#include <algorithm>
#include <sstream>
#include <string>

#include "util/files.hpp"
#include "util/json_read.hpp"

namespace demlab::dash {

Verdict read_verdict(const std::filesystem::path& dir) {
  Verdict v;
  const std::string text = read_file_or_empty(dir / "summary.json");
  if (text.empty()) return v;
  try {
    const JsonValue j = parse_json(text, (dir / "summary.json").string());
    v.known = true;
    v.complete = j.bool_or("complete", false);
    v.failure = j.bool_or("failure.detected", false);
    v.load_before_kpa = j.number_or("failure.load_before_kPa", 0.0);
    v.load_after_kpa = j.number_or("failure.load_after_kPa", 0.0);
    v.settlement_mm = j.number_or("failure.settlement_mm", 0.0);
    v.reason = j.string_or("failure.reason", "");
    v.error = j.string_or("error", "");
  } catch (const std::exception&) {
    return Verdict{};
  }
  return v;
}

std::vector<StepPoint> read_load_steps(const std::filesystem::path& dir) {
  std::vector<StepPoint> out;
  std::istringstream in(read_file_or_empty(dir / "load_settlement.csv"));
  std::string line;
  if (!std::getline(in, line)) return out;
  // columns by name, so a column added to the table does not break the dashboard
  std::vector<std::string> cols;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  const auto col = [&](const std::string& name) {
    for (std::size_t k = 0; k < cols.size(); ++k)
      if (cols[k] == name) return static_cast<int>(k);
    return -1;
  };
  const int ci = col("step"), cl = col("load_kPa"), cs = col("settlement_from_placement_mm");
  if (ci < 0 || cl < 0 || cs < 0) return out;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) f.push_back(c);
    if (static_cast<int>(f.size()) <= std::max({ci, cl, cs})) continue;
    try {
      StepPoint p;
      p.index = std::stoi(f[ci]);
      p.load_kpa = std::stod(f[cl]);
      p.settlement_m = 1e-3 * std::stod(f[cs]);
      p.closed = true;
      out.push_back(p);
    } catch (const std::exception&) {
      continue;  // a half-written row: the next read gets it
    }
  }
  return out;
}

}  // namespace demlab::dash
