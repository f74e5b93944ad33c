#include "library/store.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/physics.hpp"
#include "scenario/sweep.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;
using nlohmann::json;

std::string hash_hex(const std::string& text) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(scn::fnv1a64(text)));
  return hex;
}

namespace {

json parse_file(const fs::path& path) {
  const std::string text = read_file(path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(path.string() + ": not valid JSON (" + e.what() + ")");
  }
}

template <class T>
T required(const json& j, const char* key, const fs::path& where) {
  if (!j.is_object() || !j.contains(key)) throw InputError(where.string() + ": lacks the key '" + key + "'");
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw InputError(where.string() + ": the key '" + std::string(key) + "' has the wrong type (" + j.at(key).dump() + ")");
  }
}

// The run's hold courses in the observation format (read back by read_course_csv through read_run)
void write_course_csv(const fs::path& path, const Curve& c) {
  std::ostringstream csv;
  csv << "load_kPa,time_s,drop_mm\n";
  for (std::size_t k = 0; k < c.course.size() && k < c.load_kPa.size(); ++k) {
    const HoldCourse& h = c.course[k];
    for (std::size_t i = 0; i < h.time_s.size(); ++i) {
      char b[96];
      std::snprintf(b, sizeof b, "%.4f,%.6g,%.6f\n", c.load_kPa[k], h.time_s[i], h.drop_mm[i]);
      csv << b;
    }
  }
  write_atomic(path, csv.str());
}

}  // namespace

void write_manifest(const fs::path& lib, const Manifest& m) {
  json j;
  j["fingerprint"] = m.fingerprint;
  j["scenario"] = "scenario.toml";
  j["scenario_hash"] = m.scenario_hash;
  j["seeds"] = m.seeds;
  j["baseline_seeds"] = m.baseline_seeds;
  j["cap_kPa"] = m.cap_kPa;
  j["runs_planned"] = m.runs_planned;
  j["runs_done"] = m.runs_done;
  j["run_seconds"] = m.run_seconds;
  j["build_wall_seconds"] = m.build_wall_seconds;
  j["jobs"] = m.jobs;
  j["created"] = m.created;
  j["updated"] = m.updated;
  j["field_loads_kPa"] = m.field_loads_kPa;
  write_atomic(lib / "manifest.json", j.dump(2) + "\n");
}

Manifest read_manifest(const fs::path& lib) {
  const fs::path p = lib / "manifest.json";
  if (!fs::exists(p)) throw InputError(p.string() + ": no such file; is " + lib.string() + " a response library (demlab gap library build)?");
  const json j = parse_file(p);
  Manifest m;
  m.fingerprint = required<std::string>(j, "fingerprint", p);
  m.scenario_hash = required<std::string>(j, "scenario_hash", p);
  m.seeds = required<int>(j, "seeds", p);
  m.cap_kPa = required<double>(j, "cap_kPa", p);
  m.runs_planned = required<long>(j, "runs_planned", p);
  m.runs_done = required<long>(j, "runs_done", p);
  m.run_seconds = required<double>(j, "run_seconds", p);
  m.build_wall_seconds = required<double>(j, "build_wall_seconds", p);
  m.jobs = required<int>(j, "jobs", p);
  m.created = required<std::string>(j, "created", p);
  m.updated = required<std::string>(j, "updated", p);
  // a library built before the baseline had seeds of its own ran it on the candidates' seeds
  m.baseline_seeds = j.contains("baseline_seeds") ? required<int>(j, "baseline_seeds", p) : m.seeds;
  // a library built before field rows has none (an empty list)
  if (j.contains("field_loads_kPa")) m.field_loads_kPa = required<std::vector<double>>(j, "field_loads_kPa", p);
  if (m.seeds < 1) throw InputError(p.string() + ": seeds = " + std::to_string(m.seeds) + " (needs at least 1)");
  return m;
}

bool has_run(const fs::path& lib, const std::string& id) { return fs::exists(lib / "runs" / id / "point.json"); }

bool has_fields(const fs::path& lib, const std::string& id) { return fs::exists(lib / "runs" / id / "fields.csv"); }

void export_fields(const fs::path& lib, const std::string& id, const fs::path& run_dir, const std::vector<double>& field_loads) {
  write_fields_csv(lib / "runs" / id / "fields.csv", run_fields(run_dir, field_loads));
}

void export_run(const fs::path& lib, const std::string& id, const Point& p, const fs::path& run_dir, const std::vector<double>& field_loads) {
  const RunResult r = read_run(run_dir.string());   // checks the run is complete and readable first
  const fs::path d = lib / "runs" / id;
  fs::create_directories(d);
  write_atomic(d / "load_settlement.csv", read_file(run_dir / "load_settlement.csv"));
  write_atomic(d / "summary.json", read_file(run_dir / "summary.json"));
  if (std::any_of(r.curve.course.begin(), r.curve.course.end(), [](const HoldCourse& h) { return !h.time_s.empty(); }))
    write_course_csv(d / "hold_course.csv", r.curve);
  if (!field_loads.empty()) export_fields(lib, id, run_dir, field_loads);
  json j;
  j["candidate"] = p.candidate;
  j["direction"] = p.direction;
  j["magnitude"] = p.magnitude;
  j["seed"] = p.seed;
  j["wall_time_s"] = r.wall_time_s;
  write_atomic(d / "point.json", j.dump(2) + "\n");
}

Library read_library(const fs::path& lib, bool check_fingerprint) {
  Library L;
  L.dir = lib;
  L.manifest = read_manifest(lib);
  if (check_fingerprint && L.manifest.fingerprint != dem::physics_fingerprint())
    throw InputError(lib.string() + "/manifest.json: the library was built with physics '" + L.manifest.fingerprint + "', this engine computes '" +
                     dem::physics_fingerprint() + "'; its runs are not this engine's responses. Rebuild it: demlab gap library build --scenario " +
                     (lib / "scenario.toml").string() + " --out " + lib.string() + " (finished runs of the new physics are kept)");
  L.scenario_text = read_file(lib / "scenario.toml");
  if (hash_hex(L.scenario_text) != L.manifest.scenario_hash)
    throw InputError((lib / "scenario.toml").string() + ": its text does not match manifest.json's scenario_hash " + L.manifest.scenario_hash +
                     " (edited after the build?); rebuild the library from the scenario you mean");
  L.base = scn::parse_scenario(L.scenario_text, (lib / "scenario.toml").string());
  L.catalogue = catalogue(L.base);
  const fs::path runs = lib / "runs";
  if (!fs::exists(runs)) return L;
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(runs))
    if (e.is_directory() && fs::exists(e.path() / "point.json")) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  for (const fs::path& d : dirs) {
    const fs::path pj = d / "point.json";
    const json j = parse_file(pj);
    LibraryRun r;
    r.id = d.filename().string();
    r.point.candidate = required<std::string>(j, "candidate", pj);
    r.point.direction = required<int>(j, "direction", pj);
    r.point.magnitude = required<double>(j, "magnitude", pj);
    r.point.seed = required<int>(j, "seed", pj);
    if (r.point.direction < -1 || r.point.direction > 1) throw InputError(pj.string() + ": direction must be -1, 0 or 1");
    if (r.point.seed < 0) throw InputError(pj.string() + ": seed must be >= 0");
    r.result = read_run(d.string());
    r.has_fields = fs::exists(d / "fields.csv");
    if (r.has_fields) r.fields = read_fields_csv(d / "fields.csv");
    L.runs.push_back(std::move(r));
  }
  return L;
}

}  // namespace demlab::gap::library
