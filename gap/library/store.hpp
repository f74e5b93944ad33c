// A response library on disk (docs/gap-library.md):
//   LIB/manifest.json     what it was built from and on (the base scenario's hash, the engine's physics
//                         fingerprint, seeds, load cap), what it covers and what it cost
//   LIB/scenario.toml     the base scenario's text
//   LIB/runs/<id>/        one folder per finished run, <id> the hash of the engine's physics fingerprint
//                         and the run's scenario text: point.json (candidate, direction, magnitude,
//                         seed, wall time), load_settlement.csv and summary.json as the run wrote them,
//                         hold_course.csv (its hold courses, the observation format)
// The case folders the runs are made in (checkpoints, results.h5) live in a cache outside the library
// (LIB/cache by default, not committed): the library keeps only the rows a diagnosis reads.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/gap.hpp"
#include "library/fields.hpp"
#include "library/plan.hpp"
#include "scenario/scenario.hpp"

namespace demlab::gap::library {

struct Manifest {
  std::string fingerprint;        // the engine's physics fingerprint the runs were made with
  std::string scenario_hash;      // fnv1a64 of scenario.toml's text, hex
  int seeds = 0;                  // packing seeds planned for the candidates
  int baseline_seeds = 0;         // and for the baseline (at least seeds)
  double cap_kPa = 0;             // the candidates' load cap (0: not set yet, the baseline is not done)
  long runs_planned = 0, runs_done = 0;
  double run_seconds = 0;         // the finished runs' own wall times, summed
  double build_wall_seconds = 0;  // the build invocations' wall times, summed
  int jobs = 0;                   // runs at once in the last invocation
  std::string created, updated;   // UTC
  std::vector<double> field_loads_kPa;   // the loads of the runs' field rows (fields.hpp; empty: none yet)
};

struct LibraryRun {
  std::string id;
  Point point;
  RunResult result;
  bool has_fields = false;   // LIB/runs/<id>/fields.csv was there
  FieldTable fields;
};

struct Library {
  std::filesystem::path dir;
  Manifest manifest;
  std::string scenario_text;
  scn::Scenario base;
  std::vector<Candidate> catalogue;   // of the base scenario
  std::vector<LibraryRun> runs;       // every finished run, in plan order
};

// The hex content hash of a text (fnv1a64), as run ids and scenario hashes are written.
std::string hash_hex(const std::string& text);

void write_manifest(const std::filesystem::path& lib, const Manifest& m);
// InputError naming the file and key when it is missing or malformed.
Manifest read_manifest(const std::filesystem::path& lib);

// Copies a finished run's rows from its results folder `run_dir` into LIB/runs/<id>/ (point.json
// last, atomically: a folder with point.json is complete), with its field rows at `field_loads`.
void export_run(const std::filesystem::path& lib, const std::string& id, const Point& p, const std::filesystem::path& run_dir,
                const std::vector<double>& field_loads);
// Writes LIB/runs/<id>/fields.csv from the run's results folder.
void export_fields(const std::filesystem::path& lib, const std::string& id, const std::filesystem::path& run_dir, const std::vector<double>& field_loads);
bool has_fields(const std::filesystem::path& lib, const std::string& id);
bool has_run(const std::filesystem::path& lib, const std::string& id);

// Reads a library. With `check_fingerprint`, an InputError when it was built with other physics than
// this engine's, saying how to rebuild it (its runs would not be this engine's responses).
Library read_library(const std::filesystem::path& lib, bool check_fingerprint = true);

}  // namespace demlab::gap::library
