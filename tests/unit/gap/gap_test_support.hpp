// Shared by the gap diagnosis's unit tests: scratch folders, files, a synthetic observation.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "core/gap.hpp"
#include "support/input_errors.hpp"

namespace demlab::gap {

namespace fs = std::filesystem;

inline fs::path temp_dir(const std::string& name) { return test::fresh_dir("gap", name); }
using test::error_of;

inline void write(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

// n settlement rows at loads 5, 10, ... kPa, 0.1 mm apart, and a failure between fail_min and fail_min + 5
inline Observations synthetic(int n, double fail_min) {
  Observations o;
  for (int k = 0; k < n; ++k) {
    o.curve.load_kPa.push_back(5.0 + 5.0 * k);
    o.curve.settlement_mm.push_back(0.1 * k);
  }
  o.failure = {true, true, fail_min, fail_min + 5};
  return o;
}

}  // namespace demlab::gap
