#include "library/build.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include <nlohmann/json.hpp>

#include "core/physics.hpp"
#include "driver/diagnosis.hpp"
#include "library/fields.hpp"
#include "library/plan.hpp"
#include "library/store.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json_read.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;

namespace {

// The manifest a build starts from: the library's own when it is of this scenario and physics, a new
// one otherwise. A library of other physics keeps none of its runs: they are not this engine's.
Manifest starting_manifest(const BuildOptions& o, const std::string& text) {
  Manifest m;
  const std::string hash = hash_hex(text);
  if (fs::exists(o.out / "manifest.json")) {
    m = read_manifest(o.out);
    if (m.scenario_hash != hash)
      throw InputError("demlab gap library build: " + o.out.string() + " was built from another scenario (hash " + m.scenario_hash + ", " +
                       o.scenario_path + " has " + hash + "); give the scenario it was built from (" + (o.out / "scenario.toml").string() +
                       ") or a new --out");
    if (m.fingerprint != dem::physics_fingerprint()) {
      std::fprintf(stderr, "demlab gap library build: %s was built with physics '%s', this engine computes '%s': its runs are removed and made again\n",
                   o.out.string().c_str(), m.fingerprint.c_str(), dem::physics_fingerprint().c_str());
      fs::remove_all(o.out / "runs");
      m = Manifest{};
    }
  }
  if (m.created.empty()) m.created = utc_now();
  m.fingerprint = dem::physics_fingerprint();
  m.scenario_hash = hash;
  return m;
}

struct Build {
  const BuildOptions& o;
  Manifest m;
  driver::Settings st;
  driver::RunCache cache;
  std::map<std::string, Point> point_of;   // run id -> what it is
  std::map<std::string, double> seconds;   // exported runs' wall times
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double wall_before = 0;

  Build(const BuildOptions& opt, Manifest man, driver::Settings s)
      : o(opt), m(std::move(man)), st(std::move(s)), cache(o.cache.empty() ? o.out / "cache" : o.cache, o.exec) {
    wall_before = m.build_wall_seconds;
  }

  std::string add(const Point& p, const Candidate* c) {
    const bool capped = !p.is_baseline();
    const std::string id = cache.add(driver::seeded(st, c ? c->overrides(p.magnitude) : std::vector<std::pair<std::string, std::string>>{}, p.seed, capped),
                                     st.scenario_path);
    point_of[id] = p;
    if (has_run(o.out, id) && !seconds.count(id)) {
      const JsonValue j = read_json_file((o.out / "runs" / id / "point.json").string());
      seconds[id] = j.number_or("wall_time_s", 0);
    }
    return id;
  }

  void save() {
    m.runs_done = static_cast<long>(seconds.size());
    m.run_seconds = 0;
    for (const auto& [id, s] : seconds) m.run_seconds += s;
    m.build_wall_seconds = wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    m.jobs = o.exec.jobs;
    m.updated = utc_now();
    write_manifest(o.out, m);
  }

  // as each run ends (or is found done): into the library
  std::vector<std::string> exported(const std::string& id) {
    if (!has_run(o.out, id)) {
      export_run(o.out, id, point_of.at(id), cache.dir(id) / "run", m.field_loads_kPa);
      seconds[id] = cache.result(id).wall_time_s;
      save();
    }
    return {};
  }

  // the runs not in the library yet (a library committed without its cache, or moved, keeps its runs)
  void run(const std::vector<std::string>& ids, const std::string& phase) {
    std::vector<std::string> todo;
    for (const auto& id : ids)
      if (!has_run(o.out, id)) todo.push_back(id);
    if (todo.size() < ids.size())
      std::fprintf(stderr, "demlab gap library build: %zu of the %zu runs of %s are in the library already\n", ids.size() - todo.size(), ids.size(), phase.c_str());
    cache.run_chains(todo, phase, [this](const std::string& id) { return exported(id); });
  }

  // field rows for the runs exported without them (the baseline's, made before the field loads were
  // known, or a library built before field rows), from their case folders; the runs whose case folder
  // is gone are named
  void backfill_fields(const std::vector<std::string>& ids) {
    if (m.field_loads_kPa.empty()) return;
    std::vector<std::string> lost;
    for (const auto& id : ids) {
      if (!has_run(o.out, id) || has_fields(o.out, id)) continue;
      const fs::path run = cache.dir(id) / "run";
      if (fs::exists(run / "results.h5"))
        export_fields(o.out, id, run, m.field_loads_kPa);
      else
        lost.push_back(id);
    }
    if (!lost.empty())
      std::fprintf(stderr,
                   "demlab gap library build: %zu run(s) have no field rows and no case folder in the cache to compute them from (first: %s); an observation "
                   "with fields.h5 cannot be diagnosed against %s until they are made again (remove their folders under runs/ and build again)\n",
                   lost.size(), lost.front().c_str(), o.out.string().c_str());
  }
};

}  // namespace

int build_library(const BuildOptions& o) {
  if (o.seeds < 2 || o.seeds > 64) throw InputError("demlab gap library build: --seeds " + std::to_string(o.seeds) + "; allowed 2-64 (the noise needs a spread)");
  const int base_seeds = o.baseline_seeds > 0 ? o.baseline_seeds : 3 * o.seeds;
  if (base_seeds < o.seeds || base_seeds > 256)
    throw InputError("demlab gap library build: --baseline-seeds " + std::to_string(base_seeds) + "; allowed " + std::to_string(o.seeds) +
                     "-256 (at least the candidates' --seeds, which pair with it)");
  const std::string text = read_file(o.scenario_path);
  driver::Settings st;
  st.scenario_path = o.scenario_path;
  st.base_text = text;
  st.base_dir = fs::absolute(o.scenario_path).parent_path().string();
  st.base = scn::parse_scenario(text, o.scenario_path);
  std::vector<Candidate> cat = catalogue(st.base);
  if (!o.candidates.empty()) {
    std::vector<Candidate> keep;
    for (const auto& name : o.candidates) {
      const auto it = std::find_if(cat.begin(), cat.end(), [&](const Candidate& c) { return c.name == name; });
      if (it == cat.end()) throw InputError("demlab gap library build: --candidates: '" + name + "' is not a candidate this scenario allows");
      keep.push_back(*it);
    }
    cat = keep;
  }
  fs::create_directories(o.out);
  Manifest m = starting_manifest(o, text);
  write_atomic(o.out / "scenario.toml", text);
  m.seeds = std::max(m.seeds, o.seeds);
  m.baseline_seeds = std::max({m.baseline_seeds, base_seeds, m.seeds});
  const std::vector<Point> points = plan(cat, m.seeds, m.baseline_seeds);
  m.runs_planned = static_cast<long>(points.size());
  Build b(o, m, st);
  b.save();

  // the baseline, uncapped: its failure loads spread between packings, and set the cap
  std::vector<std::string> base_ids;
  for (const Point& p : points)
    if (p.is_baseline()) base_ids.push_back(b.add(p, nullptr));
  b.run(base_ids, "library: baseline x" + std::to_string(m.baseline_seeds));
  // the cap and the field loads from the baseline on the candidates' seeds, so that more baseline
  // seeds leave the candidates' runs as they are
  if (!(b.m.cap_kPa > 0) || b.m.field_loads_kPa.empty()) {
    std::vector<double> fail;
    for (std::size_t k = 0; k < base_ids.size(); ++k)
      if (points[k].seed < b.m.seeds) {   // the plan starts with the baseline, seed by seed
        const RunResult r = read_run((o.out / "runs" / base_ids[k]).string());
        fail.push_back(r.failure.detected ? r.failure.max_kPa : r.last_load_kPa);
      }
    if (!(b.m.cap_kPa > 0)) b.m.cap_kPa = load_cap(fail, scn::load_ladder(st.base));
    if (b.m.field_loads_kPa.empty()) b.m.field_loads_kPa = field_loads(fail, scn::load_ladder(st.base));
    b.save();
  }
  b.backfill_fields(base_ids);
  b.st.common = {{"loading.max_kPa", toml_float(b.m.cap_kPa)}};

  std::vector<std::string> ids;
  for (const Point& p : points) {
    if (p.is_baseline()) continue;
    const auto c = std::find_if(cat.begin(), cat.end(), [&](const Candidate& x) { return x.name == p.candidate; });
    ids.push_back(b.add(p, &*c));
  }
  b.backfill_fields(ids);
  b.run(ids, "library: candidates");
  b.save();
  std::printf("demlab gap library build: %s complete: %ld runs, %.0f run-s, %.0f s wall over its invocations\n", o.out.string().c_str(), b.m.runs_done,
              b.m.run_seconds, b.m.build_wall_seconds);
  return 0;
}

}  // namespace demlab::gap::library
