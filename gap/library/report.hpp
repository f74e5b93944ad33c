// report.html of a library diagnosis: one self-contained page (inline SVG, no script, no network)
// with the verdict and its reason, every candidate's posterior, the likelihood profile of each over
// its magnitude with the fitted value and interval, and the observed rows against the baseline and
// the best candidate's prediction.
#pragma once

#include <filesystem>
#include <string>

#include "library/diagnose.hpp"

namespace demlab::gap::library {

std::string library_report_html(const Library& lib, const Observations& obs, const Diagnosis& d);
void write_library_report(const std::filesystem::path& out, const Library& lib, const Observations& obs, const Diagnosis& d);

}  // namespace demlab::gap::library
