#include "library/validate.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "library/diagnose.hpp"
#include "library/observe.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;

Observations as_observation(const RunResult& run, const std::string& name) {
  Observations o;
  o.path = name;
  o.source = "observations";
  o.curve = run.curve;
  o.curve.first_chunk_mm.clear();
  o.curve.first_chunk_s = 0;
  o.failure = run.failure;
  return o;
}

namespace {

ValidationCase judge(const Library& lib, const LibraryRun& r, const Holdout& h, const Selection& sel) {
  ValidationCase c;
  c.id = r.id;
  c.truth = r.point.is_baseline() ? "none" : r.point.candidate;
  c.magnitude = r.point.magnitude;
  c.seed = r.point.seed;
  for (const auto& k : lib.catalogue)
    if (k.name == r.point.candidate) {
      c.baseline = k.baseline;
      c.at_range_end = r.point.magnitude == k.lo || r.point.magnitude == k.hi;
    }
  const Observations obs = as_observation(r.result, r.id);
  const Diagnosis d = diagnose(lib, obs, h, {}, sel);
  c.verdict = d.result.verdict;
  c.rivals = d.result.rivals;
  const auto fit = std::find_if(d.result.cands.begin(), d.result.cands.end(), [&](const auto& x) { return x.name == (c.verdict == "ambiguous" || c.verdict == "unexplained" || c.verdict == "none" ? c.truth : c.verdict); });
  if (fit != d.result.cands.end()) c.estimate = fit->best, c.lo = fit->lo, c.hi = fit->hi;
  if (c.verdict != "none" && c.verdict != "unexplained" && c.verdict != "ambiguous" && fit != d.result.cands.end()) c.confidence = fit->posterior;
  if (c.verdict == "none") c.confidence = d.result.posterior_none;
  if (!r.point.is_baseline()) {
    for (std::size_t k = 0; k < d.candidates.size(); ++k)
      if (d.candidates[k].name == r.point.candidate)
        c.detectable = inference::detectable(emulator_for(lib, d.features, obs.curve.load_kPa.front(), sel), k, r.point.magnitude, d.observed,
                                             lib.base.loading.coarse_step_kPa);
  }
  return c;
}

bool named_right(const ValidationCase& c) { return c.verdict == c.truth; }
bool named(const ValidationCase& c) { return c.verdict != "none" && c.verdict != "unexplained" && c.verdict != "ambiguous"; }

}  // namespace

Validation validate(const Library& lib, const Holdout& h) {
  const auto t0 = std::chrono::steady_clock::now();
  Validation v;
  // leaving a seed out must leave at least two for the packing noise and for each candidate's
  // response; the baseline may have more seeds than the candidates
  std::set<int> seeds, cand_seeds;
  for (const auto& r : lib.runs) (r.point.is_baseline() ? seeds : cand_seeds).insert(r.point.seed);
  const std::set<int>& fewest = cand_seeds.empty() ? seeds : cand_seeds;
  if (fewest.size() < 3)
    throw InputError(lib.dir.string() + ": has " + (cand_seeds.empty() ? "runs" : "candidate runs") + " on " + std::to_string(fewest.size()) +
                     " packing seed(s); leaving one out needs at least 3 (build more: demlab gap library build --seeds K)");
  for (const auto& r : lib.runs) {
    v.seed_out.push_back(judge(lib, r, h, Selection{{r.point.seed}, ""}));
    if (!r.point.is_baseline()) v.candidate_out.push_back(judge(lib, r, h, Selection{{r.point.seed}, r.point.candidate}));
  }
  v.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return v;
}

void write_validation_json(const fs::path& out, const Library& lib, const Validation& v) {
  JsonWriter j;
  j.pretty(true);
  j.begin_object();
  j.field("schema", std::string("demlab.gap-validation/1"));
  j.field("library", fs::absolute(lib.dir).string());
  j.field("physics", lib.manifest.fingerprint);
  j.field("runs", static_cast<long>(lib.runs.size()));
  j.field("wall_time_s", v.seconds);
  const auto cases = [&](const char* key, const std::vector<ValidationCase>& cs) {
    j.key(key).begin_array();
    for (const auto& c : cs) {
      j.begin_object().field("run", c.id).field("truth", c.truth).field("magnitude", c.magnitude).field("seed", c.seed).field("detectable", c.detectable);
      j.field("at_range_end", c.at_range_end);
      j.field("verdict", c.verdict).field("estimate", c.estimate).key("interval").begin_array().value(c.lo).value(c.hi).end_array();
      j.field("confidence", c.confidence);
      j.key("rivals").begin_array();
      for (const auto& x : c.rivals) j.value(x);
      j.end_array().end_object();
    }
    j.end_array();
  };
  // the summary of leave-one-seed-out
  long det = 0, det_right = 0, base = 0, base_none = 0, covered = 0, cover_n = 0, ends = 0, ends_unexplained = 0, below = 0, below_none = 0;
  std::vector<double> err;
  std::map<std::string, std::map<std::string, int>> confusion;
  for (const auto& c : v.seed_out) {
    ++confusion[c.truth][c.verdict];
    if (c.truth == "none") {
      ++base;
      base_none += c.verdict == "none";
      continue;
    }
    if (c.at_range_end) {
      ++ends;
      ends_unexplained += c.verdict == "unexplained";
      continue;
    }
    if (!c.detectable) {
      ++below;
      below_none += c.verdict == "none";
      continue;
    }
    ++det;
    if (named_right(c)) {
      ++det_right;
      err.push_back(std::fabs(c.estimate - c.magnitude) / std::fabs(c.magnitude - c.baseline));
      ++cover_n;
      covered += c.lo <= c.magnitude && c.magnitude <= c.hi;
    }
  }
  std::sort(err.begin(), err.end());
  long wrong_named = 0;
  double wrong_conf = 0;
  for (const auto& c : v.candidate_out)
    if (named(c)) ++wrong_named, wrong_conf = std::max(wrong_conf, c.confidence);
  j.key("summary").begin_object();
  j.field("seed_out_detectable", det).field("seed_out_detectable_right", det_right);
  j.field("seed_out_baseline", base).field("seed_out_baseline_none", base_none);
  j.field("seed_out_below_detection", below).field("seed_out_below_detection_none", below_none);
  j.field("seed_out_at_range_end", ends).field("seed_out_at_range_end_unexplained", ends_unexplained);
  j.field("seed_out_interval_coverage", cover_n ? static_cast<double>(covered) / static_cast<double>(cover_n) : std::nan(""));
  j.field("seed_out_median_relative_magnitude_error", err.empty() ? std::nan("") : err[err.size() / 2]);
  j.field("candidate_out_cases", static_cast<long>(v.candidate_out.size())).field("candidate_out_wrong_names", wrong_named);
  j.field("candidate_out_highest_wrong_confidence", wrong_conf);
  j.end_object();
  j.key("confusion").begin_object();
  for (const auto& [truth, row] : confusion) {
    j.key(truth).begin_object();
    for (const auto& [verdict, n] : row) j.field(verdict, n);
    j.end_object();
  }
  j.end_object();
  cases("seed_out", v.seed_out);
  cases("candidate_out", v.candidate_out);
  j.end_object();
  write_atomic(out, j.str() + "\n");
  std::printf("leave one seed out: %ld of %ld detectable cases named right, %ld of %ld baseline runs `none`, 90%% intervals cover %ld of %ld, median magnitude error %.0f %%\n",
              det_right, det, base_none, base, covered, cover_n, err.empty() ? std::nan("") : 100 * err[err.size() / 2]);
  std::printf("  below the detection limit: %ld, of them `none` %ld; at a range end: %ld, of them `unexplained` %ld\n", below, below_none, ends, ends_unexplained);
  std::printf("leave one candidate out: %ld of %zu cases named a wrong candidate (highest confidence %.2f)\n", wrong_named, v.candidate_out.size(), wrong_conf);
}

int run_validation(const fs::path& lib_dir, const fs::path& out) {
  const Library lib = read_library(lib_dir);
  const Validation v = validate(lib, Holdout{});
  const fs::path file = out.empty() ? lib_dir / "validation.json" : out;
  write_validation_json(file, lib, v);
  std::printf("%zu + %zu diagnoses in %.1f s; wrote %s\n", v.seed_out.size(), v.candidate_out.size(), v.seconds, file.string().c_str());
  return 0;
}

}  // namespace demlab::gap::library
