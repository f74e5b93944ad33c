// What the load-controller writes into the results folder and the bus does not carry: the verdict
// (summary.json, rewritten atomically after every load step and at the end) and the load-settlement
// table (load_settlement.csv). Read when the dashboard is given --results DIR (demlab run --dashboard
// does this), so the page shows the failure interval and the verdict, and a restarted dashboard gets
// the completed steps back at once.
#pragma once

#include <filesystem>
#include <vector>

#include "dashboard/run_history.hpp"

namespace demlab::dash {

// summary.json's verdict; known = false when the file is missing or half-written (never throws: the
// controller owns the file and may be rewriting it).
Verdict read_verdict(const std::filesystem::path& results_dir);

// load_settlement.csv's rows as closed steps (settlement from the foundation's placement); empty when
// the file is missing or unreadable.
std::vector<StepPoint> read_load_steps(const std::filesystem::path& results_dir);

}  // namespace demlab::dash
