// `demlab pack`: build a scenario's packing (pour or import, settle, surcharge, foundation), report the
// bed and write the pack folder (docs/results.md: scenario.toml, settled.dump, prepared.dump,
// prepared.ckpt, packing.json).
#pragma once

#include <filesystem>
#include <string>

#include "scenario/scenario.hpp"

namespace demlab::scn {

struct PackOptions {
  std::string path;             // the scenario file, as given (recorded in packing.json)
  scn::Scenario sc;             // the scenario loaded from it
  std::filesystem::path out;    // the pack folder
  int threads = 0;              // OpenMP threads (0: the machine's)
};

// Packs, reports and writes the folder. Returns 0 when the bed settled, 3 when it was not quiet within
// [settle] max_chunks.
int run_pack(const PackOptions& o);

}  // namespace demlab::scn
