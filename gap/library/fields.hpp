// Field rows of a response library (docs/gap-library.md, "Field rows"): each run's region means of
// the maximum shear strain (on the library's own cell grid) and its force-chain statistics, at the
// library's field loads, kept as LIB/runs/<id>/fields.csv so a diagnosis reads them without the run's
// results.h5 (25 MB a run, not committed). An observation's strain rows are region means over its own
// cells; the library's over its grid: the two agree to the cells' edge effects at a region's border.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace demlab::gap::library {

// The cells of the library's strain grid [mm], as `demlab gap fields`' default
inline constexpr double kFieldCellMm = 5.0;
// The field loads, as fractions of the baseline's median failure load
inline constexpr double kFieldFractions[] = {1.0 / 3.0, 2.0 / 3.0};

struct FieldValue {
  double load_kPa = 0;
  std::string observable;   // "shear_strain" (name: a region of fields.hpp regions()) | "chain_statistic" (name: chain_statistic_names())
  std::string name;
  double value = 0;
};
using FieldTable = std::vector<FieldValue>;

// The ladder's highest step at or below each fraction of the baseline runs' median failure load
// (a run that did not fail counts at its last load), one load each, ascending, without repeats.
std::vector<double> field_loads(std::vector<double> baseline_failure_kPa, const std::vector<double>& ladder);

// A results folder's field rows at `loads` (a run that failed before a load gives its last snapshot's,
// as the diagnosis compares a run with an observation). The chain statistics only when the run has
// chain reports. InputError naming results.h5 when it has no snapshots.
FieldTable run_fields(const std::filesystem::path& run_dir, const std::vector<double>& loads);

void write_fields_csv(const std::filesystem::path& path, const FieldTable& t);
// InputError naming the file and line when a line is malformed.
FieldTable read_fields_csv(const std::filesystem::path& path);
// The value at a load (within 1e-3 kPa) or NaN.
double field_value(const FieldTable& t, double load_kPa, const std::string& observable, const std::string& name);

}  // namespace demlab::gap::library
