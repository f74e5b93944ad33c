#include "library/diagnose.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "core/physics.hpp"
#include "library/confirm.hpp"
#include "library/observe.hpp"
#include "library/report.hpp"
#include "util/files.hpp"
#include "util/json.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;

emulator::Emulator emulator_for(const Library& lib, const std::vector<Feature>& features, double first_load_kPa, const Selection& sel) {
  std::vector<Candidate> cat;
  for (const auto& c : lib.catalogue)
    if (c.name != sel.candidate_out) cat.push_back(c);
  return emulator::Emulator(cat, samples_for(lib, features, first_load_kPa, sel.seeds_out));
}

Diagnosis diagnose(const Library& lib, const Observations& obs, const Holdout& h, const inference::Levels& lv, const Selection& sel) {
  const auto t0 = std::chrono::steady_clock::now();
  check_protocol(lib, obs);
  Diagnosis d;
  d.features = make_features(obs, h);
  const double p0 = obs.curve.load_kPa.front();
  const emulator::Emulator emu = emulator_for(lib, d.features, p0, sel);
  d.observed = observed_rows(lib, d.features, obs);
  d.result = inference::diagnose(emu, d.observed, lv);
  d.candidates = emu.candidates();
  d.baseline = emu.baseline();
  Eigen::Index row = d.observed.failure_row;
  d.response_row = "failure load [kPa]";
  if (row < 0)
    for (std::size_t k = 0; k < d.features.size(); ++k)
      if (d.features[k].observable == "settlement") row = static_cast<Eigen::Index>(k), d.response_row = "settlement at " + std::to_string(d.features[k].load_kPa).substr(0, 6) + " kPa [mm]";
  for (std::size_t c = 0; c < d.candidates.size(); ++c) {
    const auto it = std::find_if(d.result.cands.begin(), d.result.cands.end(), [&](const auto& x) { return x.name == d.candidates[c].name; });
    d.at_best.push_back(emu.at(c, it->best));
    const auto [a, b] = emu.span(c);
    std::vector<double> x, y;
    for (int i = 0; i <= 60 && row >= 0; ++i) {
      x.push_back(a + (b - a) * i / 60.0);
      y.push_back(emu.at(c, x.back()).mean[row]);
    }
    d.response_x.push_back(x);
    d.response_y.push_back(y);
    d.nodes.push_back(emu.nodes(c));
  }
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return d;
}

namespace {

const inference::CandidateFit* fit_of(const Diagnosis& d, const std::string& name) {
  for (const auto& c : d.result.cands)
    if (c.name == name) return &c;
  return nullptr;
}

const Candidate* cand_of(const Diagnosis& d, const std::string& name) {
  for (const auto& c : d.candidates)
    if (c.name == name) return &c;
  return nullptr;
}

void write_predictions_csv(const fs::path& out, const Diagnosis& d) {
  std::ostringstream csv;
  csv << "row,observable,load_kPa,stage,held_out,observed,sigma,baseline";
  for (const auto& c : d.candidates) csv << "," << c.name;
  csv << "\n";
  for (std::size_t k = 0; k < d.features.size(); ++k) {
    const Feature& f = d.features[k];
    const Eigen::Index i = static_cast<Eigen::Index>(k);
    const double sigma = std::sqrt(d.baseline.packing(i, i) + d.baseline.emulator(i, i) + d.observed.rest_var[i]);
    char b[256];
    std::snprintf(b, sizeof b, "%zu,%s,%.4f,%s,%d,%.6g,%.6g,%.6g", k, f.observable.c_str(), f.load_kPa, f.stage.c_str(), f.held_out ? 1 : 0, f.observed, sigma,
                  d.baseline.mean[i]);
    csv << b;
    for (const auto& p : d.at_best) {
      std::snprintf(b, sizeof b, ",%.6g", p.mean[i]);
      csv << b;
    }
    csv << "\n";
  }
  write_atomic(out / "predictions.csv", csv.str());
}

}  // namespace

void write_library_gap_json(const fs::path& out, const Library& lib, const Observations& obs, const std::string& holdout_spec, const Diagnosis& d,
                            const Confirmation* cf) {
  const inference::Result& r = d.result;
  JsonWriter j;
  j.pretty(true);
  j.begin_object();
  j.field("schema", std::string("demlab.gap/2"));
  j.field("method", std::string("library"));
  j.field("created_utc", utc_now());
  j.field("observed", fs::absolute(obs.path).string());
  j.key("observed_warnings").begin_array();
  for (const auto& w : obs.warnings) j.value(w);
  j.end_array();
  j.key("library").begin_object();
  j.field("path", fs::absolute(lib.dir).string());
  j.field("physics", lib.manifest.fingerprint);
  j.field("scenario_hash", lib.manifest.scenario_hash);
  j.field("runs", static_cast<long>(lib.runs.size()));
  j.field("cap_kPa", lib.manifest.cap_kPa);
  j.end_object();
  j.field("holdout", holdout_spec);
  j.field("wall_time_s", d.seconds);
  j.field("dem_runs", cf ? static_cast<long>(cf->run_ids.size()) : 0L);
  j.key("levels").begin_object();
  const inference::Levels lv;
  j.field("evidence_ratio", lv.evidence_ratio).field("fit_alpha", lv.fit_alpha).field("edge_fraction", lv.edge_fraction).field("interval", lv.interval);
  j.end_object();
  j.key("where").begin_object();
  j.field("fit_chi2", r.chi2_fit_none).field("fit_rows", r.n_fit);
  j.field("chi2", r.chi2_all_none).field("rows", r.n_all).field("p_value", r.p_all_none);
  j.field("heldout_chi2", r.chi2_heldout_none).field("heldout_rows", r.n_heldout);
  j.field("within_noise", r.p_all_none >= lv.fit_alpha);
  j.key("rows").begin_array();
  for (std::size_t k = 0; k < d.features.size(); ++k) {
    const Feature& f = d.features[k];
    const Eigen::Index i = static_cast<Eigen::Index>(k);
    const double sigma = std::sqrt(d.baseline.packing(i, i) + d.baseline.emulator(i, i) + d.observed.rest_var[i]);
    j.begin_object().field("observable", f.observable).field("load_kPa", f.load_kPa).field("stage", f.stage).field("held_out", f.held_out);
    j.field("observed", f.observed).field("sigma", sigma).field("baseline", d.baseline.mean[i]).field("z", (f.observed - d.baseline.mean[i]) / sigma);
    j.end_object();
  }
  j.end_array();
  j.end_object();
  j.key("ranking").begin_array();
  for (const auto& c : r.cands) {
    const Candidate* k = cand_of(d, c.name);
    j.begin_object().field("effect", c.name).field("kind", k->kind).field("key", k->key).field("unit", k->unit).field("baseline", k->baseline);
    j.field("log_evidence_vs_none", c.log_evidence - r.log_evidence_none).field("posterior", c.posterior);
    j.key("parameters").begin_object().field("magnitude", c.best).end_object();
    j.key("interval").begin_array().value(c.lo).value(c.hi).end_array();
    j.field("fit_chi2", c.chi2_fit).field("chi2", c.chi2_all).field("dof", c.dof_all).field("p_value", c.p_all).field("heldout_chi2", c.chi2_heldout);
    j.field("heldout_error", excess_rms_z(c.chi2_heldout, r.n_heldout)).field("at_range_end", c.at_edge);
    j.key("profile").begin_object();
    j.key("magnitude").begin_array();
    for (double x : c.grid) j.value(x);
    j.end_array();
    j.key("log_likelihood").begin_array();
    for (double x : c.loglik) j.value(x);
    j.end_array();
    j.end_object();
    j.end_object();
  }
  j.end_array();
  j.key("diagnosis").begin_object();
  const bool named = r.verdict != "none" && r.verdict != "unexplained" && r.verdict != "ambiguous";
  j.field("effect", r.verdict);
  j.field("kind", named ? cand_of(d, r.verdict)->kind : r.verdict);
  j.key("parameters").begin_object();
  if (named) {
    const auto* c = fit_of(d, r.verdict);
    j.field("magnitude", c->best).field("unit", cand_of(d, r.verdict)->unit).field("baseline", cand_of(d, r.verdict)->baseline);
    j.key("interval").begin_array().value(c->lo).value(c->hi).end_array();
  }
  j.end_object();
  j.field("confidence", named ? fit_of(d, r.verdict)->posterior : r.verdict == "none" ? r.posterior_none : 0.0);
  j.field("posterior_none", r.posterior_none);
  j.key("indistinguishable_from").begin_array();
  for (std::size_t k = 1; k < r.rivals.size(); ++k) j.value(r.rivals[k]);
  j.end_array();
  if (!r.separating_observable.empty()) j.field("separating_observable", r.separating_observable);
  if (!r.cands.empty()) j.field("best_candidate", r.cands.front().name);
  j.field("reason", r.reason);
  j.end_object();
  j.key("gap_before").begin_object().field("heldout_chi2", r.chi2_heldout_none).field("rows", r.n_heldout).field("excess_rms_z", r.gap_before).end_object();
  j.key("gap_after").begin_object().field("heldout_chi2", r.chi2_heldout_after).field("excess_rms_z", r.gap_after);
  j.field("shrink", excess_shrink(r.chi2_heldout_none, r.chi2_heldout_after, r.n_heldout)).end_object();
  if (cf) {
    j.key("confirm").begin_object().field("effect", cf->candidate).field("magnitude", cf->magnitude);
    j.key("seeds").begin_array();
    for (int s : cf->seeds) j.value(s);
    j.end_array();
    j.key("runs").begin_array();
    for (const auto& id : cf->run_ids) j.value(id);
    j.end_array();
    j.field("run_seconds", cf->run_seconds);
    j.key("gap_after").begin_object().field("heldout_chi2", cf->heldout_chi2).field("excess_rms_z", cf->gap_after).field("shrink", cf->shrink).end_object();
    j.key("emulator_check").begin_object().field("chi2", cf->emulator_chi2).field("rows", cf->rows).field("p_value", cf->emulator_p).end_object();
    j.end_object();
  }
  j.end_object();
  write_atomic(out / "gap.json", j.str() + "\n");
}

int run_library_diagnosis(const DiagnosisOptions& o) {
  const Library lib = read_library(o.library);
  const Observations obs = read_observations(o.observed);
  for (const auto& w : obs.warnings) std::fprintf(stderr, "demlab gap: warning: %s\n", w.c_str());
  const Holdout h = parse_holdout(o.holdout_spec == kDefaultHoldoutSpec ? "" : o.holdout_spec);
  const Diagnosis d = diagnose(lib, obs, h);
  fs::create_directories(o.out);
  std::optional<Confirmation> cf;
  if (o.confirm != 0) cf = confirm(lib, d, o.confirm, o.cache.empty() ? o.out / "cache" : o.cache, o.exec);
  write_library_gap_json(o.out, lib, obs, o.holdout_spec, d, cf ? &*cf : nullptr);
  write_predictions_csv(o.out, d);
  write_library_report(o.out, lib, obs, d);
  const std::string& observed = o.observed;
  const fs::path& lib_dir = o.library;
  const fs::path& out = o.out;
  const inference::Result& r = d.result;
  std::printf("demlab gap: %s against the library %s (%zu runs, %s), %zu rows (%ld fitted, %ld held out), %.2f s, no DEM run\n", observed.c_str(),
              lib_dir.string().c_str(), lib.runs.size(), lib.manifest.fingerprint.c_str(), d.features.size(), r.n_fit, r.n_heldout, d.seconds);
  std::printf("  baseline: chi2 %.1f on %ld rows (p %.2g); fitted rows %.1f on %ld, held-out %.1f on %ld\n", r.chi2_all_none, r.n_all, r.p_all_none,
              r.chi2_fit_none, r.n_fit, r.chi2_heldout_none, r.n_heldout);
  std::printf("  %-20s %12s %9s %12s %24s %9s\n", "candidate", "log10 B", "posterior", "magnitude", "90% interval", "p (rows)");
  std::printf("  %-20s %12s %9.3f\n", "none", "0", r.posterior_none);
  for (const auto& c : r.cands)
    std::printf("  %-20s %12.2f %9.3f %12.4g %11.4g - %-11.4g %9.2g%s\n", c.name.c_str(), (c.log_evidence - r.log_evidence_none) / std::log(10.0), c.posterior, c.best,
                c.lo, c.hi, c.p_all, c.at_edge ? "  (range end)" : "");
  std::printf("verdict: %s\n  %s\n", r.verdict.c_str(), r.reason.c_str());
  if (cf)
    std::printf("confirm: %s at %.4g on %zu library seed(s), %.0f run-s: held-out excess rms z %.2f -> %.2f simulated (%.2f emulated); "
                "simulation vs emulator chi2 %.1f on %ld rows (p %.2g)\n",
                cf->candidate.c_str(), cf->magnitude, cf->seeds.size(), cf->run_seconds, r.gap_before, cf->gap_after,
                excess_rms_z(fit_of(d, cf->candidate)->chi2_heldout, r.n_heldout), cf->emulator_chi2, cf->rows, cf->emulator_p);
  std::printf("wrote %s/gap.json, predictions.csv, report.html\n", out.string().c_str());
  return 0;
}

}  // namespace demlab::gap::library
