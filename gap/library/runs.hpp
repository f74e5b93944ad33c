// The DEM runs a library's users make beyond it (the selftest's hidden causes, a diagnosis's
// confirmation runs): the library's own scenario and load cap, through the run cache, so a run of the
// same candidate, magnitude and seed as a library run is that run.
#pragma once

#include <string>
#include <vector>

#include "driver/diagnosis.hpp"
#include "library/store.hpp"

namespace demlab::gap::library {

// The run settings of `lib`: its scenario text and its candidates' load cap.
driver::Settings run_settings(const Library& lib);

// The scenario text of `candidate` ("none" or "baseline": no change) at `magnitude` on packing
// seed index `seed`, capped at the library's load cap.
std::string run_text(const Library& lib, const driver::Settings& st, const std::string& candidate, double magnitude, int seed);

}  // namespace demlab::gap::library
