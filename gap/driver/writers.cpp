// What a diagnosis writes and prints: predictions.csv and noise.csv, gap.json (docs/gap.md, schema
// demlab.gap/1), the verdict's table, report.html; and the two field tools' summaries.
#include "driver/diagnosis.hpp"

namespace demlab::gap::driver {

// predictions.csv: one line per run, its values of the rows (the observations first, then the baseline's
// seeds, then the candidates' runs in name, magnitude and seed order); noise.csv: the rows' noise
// covariance (step 3), under the same row names
void write_predictions_csv(const fs::path& out, const Diagnosis& d) {
  std::string names;
  for (const auto& f : d.features) {
    char b[96];
    char at[32] = "";
    if (f.observable == "course_share") std::snprintf(at, sizeof at, ":%.4gms", 1e3 * f.window_s);   // one per time
    const std::string what = !f.region.empty()      ? f.observable + ":" + f.region
                             : !f.statistic.empty() ? f.observable + ":" + f.statistic
                                                    : f.observable + at;
    std::snprintf(b, sizeof b, "%s%s%s@%.4g", names.empty() ? "" : ",", what.c_str(), f.held_out ? "(held out)" : "", f.load_kPa);
    names += b;
  }
  std::ostringstream o;
  o << "run,candidate,magnitude,seed," << names << "\n";
  const auto line = [&](const std::string& id, const std::string& who, double eta, const std::string& seed, const VectorXd& y) {
    o << id << "," << who << "," << std::setprecision(10) << eta << "," << seed;
    for (Eigen::Index k = 0; k < y.size(); ++k) o << "," << std::setprecision(8) << y[k];
    o << "\n";
  };
  line("observed", "observed", 0, "", d.observed);
  std::vector<std::pair<std::string, const Diagnosis::RunTag*>> runs;
  for (const auto& [id, tag] : d.tags) runs.push_back({id, &tag});
  std::stable_sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) {
    const bool ab = a.second->candidate == "baseline", bb = b.second->candidate == "baseline";
    if (ab != bb) return ab;
    if (a.second->candidate != b.second->candidate) return a.second->candidate < b.second->candidate;
    if (a.second->magnitude != b.second->magnitude) return a.second->magnitude < b.second->magnitude;
    return a.second->seed < b.second->seed;
  });
  for (const auto& [id, tag] : runs) line(id, tag->candidate, tag->magnitude, std::to_string(tag->seed), tag->rows);
  write_atomic(out / "predictions.csv", o.str());
  std::ostringstream c;
  c << names << "\n";
  const Eigen::MatrixXd cov = d.noise.covariance();
  for (Eigen::Index i = 0; i < cov.rows(); ++i)
    for (Eigen::Index j = 0; j < cov.cols(); ++j) c << std::setprecision(8) << cov(i, j) << (j + 1 < cov.cols() ? "," : "\n");
  write_atomic(out / "noise.csv", c.str());
}

void write_gap_json(const fs::path& out, const Settings& st, const gap::Observations& obs, const Diagnosis& d) {
  JsonWriter j;
  j.begin_object();
  j.field("schema", std::string("demlab.gap/1"));
  j.field("software_version", std::string(DEMLAB_VERSION));
  j.field("commit", std::string(demlab::git_commit()));
  j.field("created_utc", utc_now());
  j.field("observed", fs::absolute(obs.path).string());
  j.field("observed_source", obs.source);
  j.key("observed_warnings").begin_array();
  for (const auto& w : obs.warnings) j.value(w);
  j.end_array();
  j.field("scenario", fs::absolute(st.scenario_path).string());
  j.field("seeds", st.seeds);
  j.field("holdout", st.holdout_spec);
  j.field("wall_time_s", d.wall_s);
  // the cost whether or not the runs came from the cache: the runs' own wall times
  j.field("runs", static_cast<int>(d.run_ids.size()));
  j.field("run_seconds", d.run_seconds);
  j.key("baseline_runs").begin_array();
  for (const auto& id : d.baseline_runs) j.value(id);
  j.end_array();
  j.field("baseline_run_seconds", d.baseline_run_seconds);
  j.field("cost_in_baseline_runs", d.baseline_run_seconds > 0 ? d.run_seconds / d.baseline_run_seconds : std::nan(""));
  // where
  j.key("where").begin_object();
  j.field("chi2", d.x2_all);
  j.field("n_rows", static_cast<int>(d.features.size()));
  j.field("p_value", d.p_all);
  j.field("omnibus_p_value", d.p_noise);
  j.field("within_noise", d.p_noise > 0.01);
  j.key("by_stage").begin_array();
  // the shares are of the rows' marginal z^2 (independent rows), which add up to 1 over the groups;
  // chi2 with the covariance does not split by rows
  const gap::Noise marginal(d.noise.sigma);
  const double x2_marginal = gap::chi2(d.observed - d.base_mean, marginal, std::vector<bool>(d.features.size(), true));
  // one group of rows (a stage and observable, or a region): its count, mean residual, rms z,
  // largest |z| and share of the marginal chi2
  const VectorXd resid = d.observed - d.base_mean;
  const auto group_fields = [&](const std::vector<bool>& m) {
    int cnt = 0;
    double mean = 0, maxz = 0;
    for (std::size_t k = 0; k < m.size(); ++k) {
      if (!m[k]) continue;
      const auto i = static_cast<Eigen::Index>(k);
      ++cnt;
      mean += resid[i];
      maxz = std::max(maxz, std::fabs(resid[i] / d.noise.sigma[i]));
    }
    j.field("rows", cnt);
    j.field("mean_residual", mean / cnt);
    j.field("rms_z", gap::rms_z(resid, d.noise, m));
    j.field("max_abs_z", maxz);
    j.field("chi2_share", x2_marginal > 0 ? gap::chi2(resid, marginal, m) / x2_marginal : 0.0);
  };
  const auto mask = [&](const std::function<bool(const gap::Feature&)>& in) {
    std::vector<bool> m(d.features.size());
    for (std::size_t k = 0; k < m.size(); ++k) m[k] = in(d.features[k]);
    return m;
  };
  for (const std::string stage : {"elastic", "approach", "failure"}) {
    for (const std::string obsname : {"settlement", "hold_time", "early_share", "course_share", "course_spread", "failure_load", "shear_strain",
                                       "g2_share", "chain_statistic"}) {
      const std::vector<bool> m = mask([&](const gap::Feature& f) { return f.stage == stage && f.observable == obsname; });
      if (std::none_of(m.begin(), m.end(), [](bool x) { return x; })) continue;
      j.begin_object();
      j.field("stage", stage);
      j.field("observable", obsname);
      j.field("unit", std::string(obsname == "settlement" ? "mm" : obsname == "hold_time" ? "s" : obsname == "early_share" || obsname == "course_share" || obsname == "course_spread" ? "1" : obsname == "shear_strain" ? "%" : obsname == "g2_share" ? "1" : obsname == "chain_statistic" ? "-" : "kPa"));
      group_fields(m);
      j.end_object();
    }
  }
  j.end_array();
  // by region of the box: the field observations' rows (core/fields.hpp, core/photoelastic.hpp), over
  // all their loads, one entry per region and observable
  j.key("regions").begin_array();
  for (const std::string obsname : {"shear_strain", "g2_share"})
    for (const gap::Region& reg : gap::regions()) {
      const std::vector<bool> m = mask([&](const gap::Feature& f) { return f.observable == obsname && f.region == reg.name; });
      const std::vector<bool> out = mask([&](const gap::Feature& f) { return f.observable == obsname && f.region == reg.name && f.held_out; });
      if (std::none_of(m.begin(), m.end(), [](bool x) { return x; })) continue;
      j.begin_object();
      j.field("region", std::string(reg.name));
      j.key("x_over_B").begin_array().value(reg.x_from).value(reg.x_to).end_array();
      j.key("depth_over_B").begin_array().value(reg.depth_from).value(reg.depth_to).end_array();
      j.field("observable", obsname);
      j.field("unit", std::string(obsname == "shear_strain" ? "%" : "1"));
      j.field("held_out_rows", static_cast<int>(std::count(out.begin(), out.end(), true)));
      group_fields(m);
      j.end_object();
    }
  j.end_array();
  if (obs.fields.empty() && obs.images.empty()) {
    j.field("regions_note", std::string("no field observations (fields.h5: strain grids or photoelastic images) were given; residuals are by stage and observable only"));
  } else {
    const auto at_loads = [](const auto& list) {
      std::string s;
      for (const auto& f : list) {
        char b[32];
        std::snprintf(b, sizeof b, " %.4g", f->load_kPa);
        s += b;
      }
      return s;
    };
    std::string note = "regions from";
    if (!obs.fields.empty()) note += " the maximum shear strain of " + std::to_string(obs.fields.size()) + " field observation(s) at" + at_loads(obs.fields) + " kPa";
    if (!obs.images.empty())
      note += std::string(obs.fields.empty() ? "" : " and") + " the G² shares of " + std::to_string(obs.images.size()) + " photoelastic image(s) at" +
              at_loads(obs.images) + " kPa";
    j.field("regions_note", note + " (" + (obs.fields.empty() ? obs.images.front()->file : obs.fields.front()->file) + ")");
  }
  j.key("rows").begin_array();
  for (std::size_t k = 0; k < d.features.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    const auto& f = d.features[k];
    j.begin_object();
    j.field("observable", f.observable);
    j.field("load_kPa", f.load_kPa);
    if (!f.step_loads_kPa.empty()) j.field("load_from_kPa", f.load_from_kPa);   // a row over a group of steps
    if (f.observable == "course_share") j.field("time_s", f.window_s);
    if (f.observable == "course_spread") j.field("grid_s", f.window_s);
    if (f.observable == "shear_strain") j.field("region", f.region).field("field", f.field->name);
    if (f.observable == "g2_share") j.field("region", f.region).field("image", f.image->name);
    if (f.observable == "chain_statistic") j.field("statistic", f.statistic);
    j.field("stage", f.stage);
    j.field("held_out", f.held_out);
    j.field("observed", d.observed[i]);
    j.field("sigma", d.noise.sigma[i]);
    j.field("baseline", d.base_mean[i]);
    j.field("z", (d.observed[i] - d.base_mean[i]) / d.noise.sigma[i]);
    if (d.best >= 0) j.field("best", d.cands[d.best].prediction[i]);
    j.end_object();
  }
  j.end_array();
  j.end_object();
  // ranking: the verdict's order (its best candidate; confirmed, then the other refits; admissible
  // first, each by held-out chi2), then the rest by what leads the refits (gap::lead_order)
  std::vector<int> rank(d.cands.size());
  for (std::size_t c = 0; c < rank.size(); ++c) rank[c] = static_cast<int>(c);
  std::sort(rank.begin(), rank.end(), [&](int a, int b) {
    if ((a == d.best) != (b == d.best)) return a == d.best;
    const auto &x = d.cands[a], &y = d.cands[b];
    if (x.refit != y.refit) return x.refit;
    if (x.confirmed != y.confirmed) return x.confirmed;
    if (x.refit && x.admissible != y.admissible) return x.admissible;
    if (x.refit) return x.chi2_test < y.chi2_test;
    return x.lead_rank < y.lead_rank;
  });
  j.key("ranking").begin_array();
  for (int c : rank) {
    const auto& x = d.cands[c];
    j.begin_object();
    j.field("effect", x.cand.name);
    j.field("kind", x.cand.kind);
    j.field("key", x.cand.key);
    j.field("unit", x.cand.unit);
    j.field("baseline", x.cand.baseline);
    j.key("score").begin_object();
    j.field("lm", x.score.lm);
    j.field("p_value", x.score.p_value);
    j.field("lm_without_hold_time", x.score_static.lm);
    j.field("projected", x.score.projected);
    j.field("gain_within_range", x.gain);
    j.field("screen_chi2_drop", x.screen_drop);
    j.field("one_step_magnitude", x.cand.baseline + x.score.step);
    j.field("explained_share", x.score.explained);
    j.field("signature_cosine", x.score.cosine);
    j.end_object();
    j.field("refit", x.refit);
    j.field("confirmed", x.confirmed);
    j.field("admissible", x.admissible);
    if (x.refit) {
      j.key("parameters").begin_object().field("magnitude", x.fitted).end_object();
      j.key("interval").begin_array().value(x.profile.lo).value(x.profile.hi).end_array();
      j.field("explained_share", x.explained_test);
      j.field("heldout_error", x.gap_after);
      j.field("heldout_chi2", x.chi2_test);
      j.field("fit_chi2", x.chi2_train);
      j.field("delta_aic", x.delta_aic);
      j.key("evaluated").begin_array();
      for (const auto& e : x.evaluated) j.value(e.first);
      j.end_array();
      j.key("evaluated_all_seeds").begin_array();
      for (double e : x.all_seeds) j.value(e);
      j.end_array();
      if (x.confirmed && std::isfinite(x.confirmed_at)) j.field("confirmed_at", x.confirmed_at);
      j.key("seed_mean_steps").begin_array();
      for (const auto& m : x.mean_steps) {
        j.begin_object().field("rule", m.rule).field("magnitude", m.magnitude).field("promised_fit_chi2", m.promised_fit_chi2).field("run", m.run);
        if (m.run) j.field("fit_chi2", m.fit_chi2).field("kept", m.kept);
        j.end_object();
      }
      j.end_array();
      if (x.response_model) {
        j.key("response_model").begin_object().field("runs", x.response_runs).field("dof", x.response_dof).field("magnitude_before", x.before_model);
        j.key("window").begin_array().value(x.response_window.first).value(x.response_window.second).end_array();
        j.key("steps").begin_array();
        for (const auto& m : x.leader_steps) {
          j.begin_object().field("magnitude", m.magnitude).field("promised_fit_chi2", m.promised_fit_chi2).field("gain", m.gain).field("run", m.run).field("rule", m.rule);
          if (m.rule == "bracket")
            j.field("model_minimum", m.model_minimum).field("edge", m.edge).field("edge_fit_chi2", m.edge_fit_chi2).field("fit_chi2", m.fit_chi2).field("window", m.window);
          j.end_object();
        }
        j.end_array();
        j.end_object();
      } else if (!x.response_model_not_used.empty()) {
        j.field("response_model_not_used", x.response_model_not_used);
      }
    } else {
      j.key("parameters").begin_object().field("magnitude", x.cand.baseline + x.score.step).end_object();
      j.key("interval").begin_array().end_array();
      j.field("explained_share", x.score.explained);
      j.key("heldout_error").null();
    }
    j.key("runs").begin_array();
    for (const auto& id : x.runs) j.value(id);
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.key("diagnosis").begin_object();
  j.field("effect", d.effect);
  j.field("kind", d.kind);
  j.key("parameters").begin_object();
  if (d.best >= 0 && d.effect != "none" && d.effect != "unexplained") {
    const auto& b = d.cands[d.best];
    j.field("magnitude", b.fitted);
    j.field("unit", b.cand.unit);
    j.field("baseline", b.cand.baseline);
    j.key("interval").begin_array().value(b.profile.lo).value(b.profile.hi).end_array();
  }
  j.end_object();
  j.field("confidence", d.confidence);
  j.field("likelihood_ratio_evidence", d.lr_evidence);
  j.key("indistinguishable_from").begin_array();
  for (const auto& s : d.indistinguishable) j.value(s);
  j.end_array();
  if (d.best >= 0) j.field("best_candidate", d.cands[d.best].cand.name);
  j.end_object();
  const int n_out = static_cast<int>(std::count(d.test.begin(), d.test.end(), true));
  j.key("gap_before").begin_object().field("heldout_rms_z", d.gap_before).field("heldout_chi2", d.x2_test).field("rows", n_out).field("excess_rms_z", gap::excess_rms_z(d.x2_test, n_out)).end_object();
  if (!d.hypotheses.empty()) {
    j.key("hypotheses").begin_array();
    for (const auto& h : d.hypotheses) {
      j.begin_object().field("effect", h.name).field("magnitude", h.magnitude).field("fit_chi2", h.chi2_train);
      j.field("heldout_chi2", h.chi2_test).field("heldout_rms_z", h.gap_after);
      j.field("shrink", shrink_of(d.gap_before, h.gap_after));
      j.field("run_seconds", h.run_seconds);
      j.key("runs").begin_array();
      for (const auto& id : h.runs) j.value(id);
      j.end_array().end_object();
    }
    j.end_array();
  }
  j.key("gap_after").begin_object();
  if (d.best >= 0) {
    const auto& b = d.cands[d.best];
    j.field("effect", b.cand.name);
    j.field("heldout_rms_z", b.gap_after);
    j.field("heldout_chi2", b.chi2_test);
    j.field("shrink", shrink_of(d.gap_before, b.gap_after));
    j.field("excess_rms_z", gap::excess_rms_z(b.chi2_test, n_out));
    j.field("excess_shrink", gap::excess_shrink(d.x2_test, b.chi2_test, n_out));
  }
  j.end_object();
  j.end_object();
  write_atomic(out / "gap.json", j.str() + "\n");
}

void print_diagnosis(const Diagnosis& d, const fs::path& out) {
  std::printf("demlab gap: baseline chi2 %.1f on %zu rows (p = %.3g; with the largest |z|, p = %.3g); held-out gap %.2f (rms z)\n", d.x2_all,
              d.features.size(), d.p_all, d.p_noise, d.gap_before);
  // the field observations' regions, when there are any: where in the box the baseline misses
  for (const std::string obsname : {"shear_strain", "g2_share"}) {
    std::string regions;
    for (const gap::Region& reg : gap::regions()) {
      std::vector<bool> m(d.features.size());
      int cnt = 0;
      for (std::size_t k = 0; k < d.features.size(); ++k) cnt += (m[k] = d.features[k].observable == obsname && d.features[k].region == reg.name);
      if (!cnt) continue;
      char b[96];
      std::snprintf(b, sizeof b, "%s %s %.2f (%d row%s)", regions.empty() ? "" : ",", reg.name, gap::rms_z(d.observed - d.base_mean, d.noise, m), cnt,
                    cnt == 1 ? "" : "s");
      regions += b;
    }
    if (!regions.empty())
      std::printf("demlab gap: by region of the box (%s, the baseline's rms z):%s\n", obsname == "shear_strain" ? "shear strain" : "G² share of the photoelastic images",
                  regions.c_str());
  }
  std::printf("  %-20s %9s %9s %12s %10s %10s %12s %9s\n", "candidate", "LM", "p", "fitted", "fit chi2", "out chi2", "held-out z", "shrink");
  for (const auto& x : d.cands) {
    if (!x.refit) continue;
    std::printf("  %-20s %9.2f %9.2g %12.4g %10.1f %10.1f %12.2f %8.0f%%%s\n", x.cand.name.c_str(), x.score.lm, x.score.p_value, x.fitted,
                x.chi2_train, x.chi2_test, x.gap_after,
                100.0 * shrink_of(d.gap_before, x.gap_after), x.confirmed ? "" : "  (seed 0 only)");
  }
  for (const auto& h : d.hypotheses)
    std::printf("  %-20s %9s %9s %12.4g %10.1f %10.1f %12.2f %8.0f%%  (--evaluate)\n", h.name.c_str(), "", "", h.magnitude, h.chi2_train,
                h.chi2_test, h.gap_after, 100.0 * shrink_of(d.gap_before, h.gap_after));
  std::printf("demlab gap: diagnosis: %s (%s), confidence %.2f; %s/gap.json, report.html\n", d.effect.c_str(), d.kind.c_str(), d.confidence,
              out.string().c_str());
  if (d.baseline_run_seconds > 0)
    std::printf("demlab gap: cost: %zu runs, %.0f run-s = %.1f baseline runs of %.0f s; %.0f s here\n", d.run_ids.size(), d.run_seconds,
                d.run_seconds / d.baseline_run_seconds, d.baseline_run_seconds, d.wall_s);
}

int gap_report(const fs::path& out) {
  if (run_plot_script({"gap", out.string()}, true) != 0) {
    std::fprintf(stderr, "demlab gap: warning: report.html not drawn (needs python3-matplotlib)\n");
    return 1;
  }
  return 0;
}

// ------------------------------------------------------------------------------------------------
// selftest

int write_field_observations(const std::string& run, const std::vector<double>& loads, const gap::FieldsSpec& spec, const std::string& out) {
  gap::write_fields(run, loads, spec, out);
  const auto fields = gap::read_strain_fields(out);
  for (const auto& f : fields) {
    int with = 0;
    for (Eigen::Index i = 0; i < f->strain.size(); ++i) with += std::isfinite(f->strain(i));
    std::printf("demlab gap fields: %s: %s at %.4g kPa, %zu x %zu cells of %.3g mm (%d with a value)", out.c_str(), f->name.c_str(), f->load_kPa,
                f->depth_mm.size(), f->x_mm.size(), f->cell_mm, with);
    for (const gap::Region& r : gap::regions()) {
      int cells = 0;
      const double m = gap::region_mean(f->strain, *f, r, nullptr, &cells);
      if (cells) std::printf("; %s %.3g %%", r.name, m);
    }
    std::printf("\n");
  }
  for (const auto& im : gap::read_photoelastic_images(out)) {
    std::printf("demlab gap fields: %s: photoelastic %s at %.4g kPa, %zu x %zu pixels of %.3g mm, fringe value %.4g kPa; G² shares", out.c_str(),
                im->name.c_str(), im->load_kPa, im->depth_mm.size(), im->x_mm.size(), im->pixel_mm, im->fringe_kPa);
    for (const gap::Region& r : gap::regions()) {
      int px = 0;
      const double sh = gap::g2_share(im->g2, *im, r, nullptr, &px);
      if (px) std::printf("; %s %.3f", r.name, sh);
    }
    std::printf("\n");
  }
  return 0;
}

int print_observation_rows(const std::string& dir, const std::string& spec) {
  const gap::Observations obs = gap::read_observations(dir);
  for (const auto& w : obs.warnings) std::fprintf(stderr, "demlab gap observations: warning: %s\n", w.c_str());
  const std::vector<gap::Feature> f = gap::make_features(obs, gap::parse_holdout(spec));
  // the steps after the zero (the placement's hold is never compared) with readings
  const auto with_course = obs.curve.course.empty() ? std::ptrdiff_t{0}
                                                    : std::count_if(obs.curve.course.begin() + 1, obs.curve.course.end(),
                                                                    [](const gap::HoldCourse& h) { return !h.time_s.empty(); });
  std::printf("demlab gap observations: %s (%s): %zu load steps (%td with a hold course), %zu field(s), %zu photoelastic image(s), %s; %zu rows, --holdout %s\n",
              dir.c_str(), obs.source.c_str(), obs.curve.load_kPa.size(), with_course, obs.fields.size(), obs.images.size(),
              obs.chains ? "chain statistics" : "no chain statistics", f.size(), spec.c_str());
  std::printf("  %-16s %-22s %10s %12s %10s  %s\n", "observable", "region / statistic", "load kPa", "observed", "sigma_obs", "use");
  for (const auto& x : f) {
    char at[40];
    std::snprintf(at, sizeof at, "at %.4g ms", 1e3 * x.window_s);
    if (x.observable == "course_spread") std::snprintf(at, sizeof at, "on a %.4g ms grid", 1e3 * x.window_s);
    const std::string what = !x.region.empty()                                                          ? x.region
                             : !x.statistic.empty()                                                     ? x.statistic
                             : x.observable == "course_share" || x.observable == "course_spread" ? at
                                                                                                         : "";
    std::printf("  %-16s %-22s %10.4g %12.5g %10.3g  %s\n", x.observable.c_str(), what.c_str(), x.load_kPa, x.observed, x.sigma_obs,
                x.held_out ? "held out" : "fitted");
  }
  return 0;
}

}  // namespace demlab::gap::driver
