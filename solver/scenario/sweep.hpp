// Sweeps: a base scenario and parameter lists; every parameter set resolves to a full scenario text,
// named by a hash of that text and the engine's physics fingerprint (core/physics.hpp), so a finished
// case is recognised on resume and a case run by other physics is not.
//
// Sweep file (TOML, every key documented in docs/sweep.md):
//   [sweep]
//   name = "friction-sweep"
//   base = "paper-reference.toml"       # relative to the sweep file
//   combine = "grid"                    # grid: every combination; zip: the i-th values together
//   settlement_at_kPa = [14.715, 50.031]# columns of the aggregate table
//   [[parameter]]
//   key = "interaction.pdms/pdms.friction"   # section.key, or interaction.A/B.key for a material pair
//   values = [0.59, 0.50, 0.40, 0.30]
//   label = "mu"                        # column name (default: the key)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace demlab::scn {

struct SweepParameter {
  std::string key;
  std::string label;
  std::vector<std::string> values;   // TOML literals, as written ("0.5", "\"cdt\"")
};

struct SweepCase {
  std::vector<std::pair<std::string, std::string>> assignment;  // (label, TOML literal)
  std::string scenario_text;         // the resolved scenario
  std::string id;                    // <sweep name>-<16 hex digits>
};

struct Sweep {
  std::string path, name, base_path, combine = "grid";
  std::vector<double> settlement_at_kPa;
  std::vector<SweepParameter> parameters;
  std::vector<SweepCase> cases;
};

// Reads a sweep file and resolves every case (each resolved scenario is validated like a scenario
// file: an error names the case, the parameter and the value). InputError on anything wrong.
Sweep load_sweep(const std::string& path, const std::string& physics);

// Sets key = literal in a scenario's TOML text and returns the new text (comments are not kept).
// Keys: "section.key" or "interaction.A/B.key" (the [[interaction]] entry of materials A and B).
// Relative file paths ([grains] dump) are made absolute against `base_dir`.
std::string apply_overrides(const std::string& text, const std::string& where,
                            const std::vector<std::pair<std::string, std::string>>& overrides, const std::string& base_dir);

std::uint64_t fnv1a64(const std::string& s);

}  // namespace demlab::scn
