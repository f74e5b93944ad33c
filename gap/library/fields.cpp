#include "library/fields.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/fields.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;

std::vector<double> field_loads(std::vector<double> fail, const std::vector<double>& ladder) {
  std::vector<double> out;
  if (fail.empty() || ladder.empty()) return out;
  std::sort(fail.begin(), fail.end());
  const std::size_t n = fail.size();
  const double median = n % 2 ? fail[n / 2] : 0.5 * (fail[n / 2 - 1] + fail[n / 2]);
  for (double f : kFieldFractions) {
    double step = ladder.front();
    for (double p : ladder)
      if (p <= f * median + 1e-9) step = p;
    if (out.empty() || step > out.back() + 1e-9) out.push_back(step);
  }
  return out;
}

namespace {

std::vector<double> centres_across(double half_mm) {
  std::vector<double> xs, out;
  for (double x = 0.5 * kFieldCellMm; x + 0.5 * kFieldCellMm <= half_mm + 1e-9; x += kFieldCellMm) xs.push_back(x);
  for (auto it = xs.rbegin(); it != xs.rend(); ++it) out.push_back(-*it);
  out.insert(out.end(), xs.begin(), xs.end());
  return out;
}

void strain_rows(const std::string& h5, double load, FieldTable& t) {
  const GrainDisplacements g = read_displacements(h5, load);
  double depth_max = 0;
  for (double z : g.ref_z) depth_max = std::max(depth_max, g.base0_m - z);
  FieldGrid grid;
  grid.file = h5;
  grid.load_kPa = load;
  grid.foundation_width_mm = g.foundation_width_m * 1e3;
  grid.x_mm = centres_across(0.5 * g.box_width_m * 1e3);
  for (double d = 0.5 * kFieldCellMm; d <= depth_max * 1e3; d += kFieldCellMm) grid.depth_mm.push_back(d);
  const Eigen::MatrixXd e = max_shear_strain(g, grid.x_mm, grid.depth_mm, kFieldCellMm);
  for (const Region& r : regions()) {
    int cells = 0;
    const double mean = region_mean(e, grid, r, nullptr, &cells);
    if (cells >= 3 && std::isfinite(mean)) t.push_back({load, "shear_strain", r.name, mean});
  }
}

}  // namespace

FieldTable run_fields(const fs::path& run_dir, const std::vector<double>& loads) {
  const std::string h5 = (run_dir / "results.h5").string();
  if (!fs::exists(h5)) throw InputError(h5 + ": no such file (the run's field rows are computed from its snapshots)");
  FieldTable t;
  bool chains = true;   // false once the run shows it has no chain reports: strain rows only
  for (double p : loads) {
    strain_rows(h5, p, t);
    for (const auto& name : chain_statistic_names()) {
      if (!chains) break;
      try {
        const double v = run_chain_statistic(h5, p, name);
        if (std::isfinite(v)) t.push_back({p, "chain_statistic", name, v});
      } catch (const InputError&) {
        chains = false;
      }
    }
  }
  return t;
}

void write_fields_csv(const fs::path& path, const FieldTable& t) {
  std::ostringstream csv;
  csv << "load_kPa,observable,name,value\n";
  for (const FieldValue& v : t) {
    char b[192];
    std::snprintf(b, sizeof b, "%.4f,%s,%s,%.10g\n", v.load_kPa, v.observable.c_str(), v.name.c_str(), v.value);
    csv << b;
  }
  write_atomic(path, csv.str());
}

FieldTable read_fields_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": cannot be read");
  std::string line;
  std::getline(in, line);
  if (line != "load_kPa,observable,name,value") throw InputError(path.string() + ": line 1 is not the header load_kPa,observable,name,value");
  FieldTable t;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string load, obs, name, value;
    std::getline(ss, load, ',');
    std::getline(ss, obs, ',');
    std::getline(ss, name, ',');
    std::getline(ss, value, ',');
    char *e1 = nullptr, *e2 = nullptr;
    FieldValue v;
    v.load_kPa = std::strtod(load.c_str(), &e1);
    v.value = std::strtod(value.c_str(), &e2);
    v.observable = obs;
    v.name = name;
    const bool known = (obs == "shear_strain" && find_region(name)) ||
                       (obs == "chain_statistic" && std::count(chain_statistic_names().begin(), chain_statistic_names().end(), name));
    if (load.empty() || *e1 || value.empty() || *e2 || !known || !std::isfinite(v.value))
      throw InputError(path.string() + ": line " + std::to_string(n) + " '" + line + "' is not load_kPa,observable,name,value of a known field row");
    t.push_back(v);
  }
  return t;
}

double field_value(const FieldTable& t, double load_kPa, const std::string& observable, const std::string& name) {
  for (const FieldValue& v : t)
    if (std::fabs(v.load_kPa - load_kPa) <= 1e-3 && v.observable == observable && v.name == name) return v.value;
  return std::nan("");
}

}  // namespace demlab::gap::library
