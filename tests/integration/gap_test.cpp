// demlab gap on the tiny box: a pseudo-observation made with a hidden effect, the diagnosis end to end
// through the local executor, gap.json's schema, the run cache (a second invocation runs nothing and
// gives the same verdict), the selftest's selftest.json, and bad input named in the error.
// The tiny box's packing scatter is large (its failure load moves by +-30 kPa between seeds), so this
// checks the machinery and the verdict's vocabulary, not the diagnosis's power: docs/gap.md has the
// reduced-box selftest figures. Even the observation's liquid of 700 kg/m^3, which takes 72 % of the
// grains' weight, lies within that noise here: baseline chi2 44.9 on 41 rows on 2 seeds (measured
// 2026-12-21), so no assertion on the verdict could hold.
#include <gtest/gtest.h>

#include <cstdlib>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include "util/json_read.hpp"

#include "core/gap.hpp"
#include "support/cli_run.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kTiny = std::string(DEMLAB_SOURCE_DIR) + "/tests/data/tiny.toml";

using demlab::test::demlab;
using demlab::test::read;


const std::set<std::string> kVocabulary = {"rolling_resistance", "buoyancy", "fluid_drag", "adhesion", "viscoelastic_creep",
                                           "polydispersity", "loading_rate", "friction", "wall_friction", "stiffness",
                                           "restitution", "none", "unexplained"};

class Gap : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("demlab-gap-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path dir_;
};
fs::path Gap::dir_;

TEST_F(Gap, DiagnosesAPseudoObservationWritesTheSchemaAndReusesItsCache) {
  // the observation: the tiny scenario with a dense immersion liquid, on its own packing seed
  std::string text = read(kTiny);
  text.replace(text.find("seed = 12345"), 12, "seed = 999");
  text += "\n[effects]\nfluid_density = 700.0\n";
  const fs::path sc = dir_ / "hidden.toml";
  std::ofstream(sc) << text;
  ASSERT_EQ(demlab("run " + sc.string() + " --out " + (dir_ / "obs").string() + " --quiet --no-figures --threads 1", dir_ / "obs.log"), 0)
      << read(dir_ / "obs.log");

  // a field observation at the observation's third load step (fitted): its DIC-like strain grid,
  // made from its own snapshots with `demlab gap fields`
  double field_load = 0;
  {
    std::ifstream csv(dir_ / "obs" / "load_settlement.csv");
    std::string line;
    for (int k = 0; k < 4 && std::getline(csv, line); ++k) {
    }
    field_load = std::stod(line.substr(line.find(',') + 1));
  }
  ASSERT_GT(field_load, 10.0);
  char loads[32];
  std::snprintf(loads, sizeof loads, "%.3f", field_load);
  ASSERT_EQ(demlab("gap fields " + (dir_ / "obs").string() + " --loads " + loads + " --fringe-kPa auto --out " + (dir_ / "obs" / "fields.h5").string(),
                   dir_ / "fields.log"),
            0)
      << read(dir_ / "fields.log");
  EXPECT_NE(read(dir_ / "fields.log").find("under_foundation"), std::string::npos) << read(dir_ / "fields.log");
  EXPECT_NE(read(dir_ / "fields.log").find("photoelastic at_"), std::string::npos) << "--fringe-kPa adds a photoelastic image: " << read(dir_ / "fields.log");
  EXPECT_EQ(demlab("gap fields " + (dir_ / "obs").string() + " --loads " + loads + " --fringe-kPa -3 --out " + (dir_ / "f3.h5").string(), dir_ / "fields3.log"), 2);
  EXPECT_NE(read(dir_ / "fields3.log").find("--fringe-kPa -3"), std::string::npos) << read(dir_ / "fields3.log");
  // an error found while the file is being written (pixels coarser than the bed) leaves nothing behind
  EXPECT_EQ(demlab("gap fields " + (dir_ / "obs").string() + " --loads " + loads + " --fringe-kPa auto --pixel-mm 1000 --out " + (dir_ / "f3.h5").string(),
                   dir_ / "fields4.log"),
            2);
  EXPECT_NE(read(dir_ / "fields4.log").find("--pixel-mm"), std::string::npos) << read(dir_ / "fields4.log");
  EXPECT_FALSE(fs::exists(dir_ / "f3.h5"));
  EXPECT_FALSE(fs::exists(dir_ / "f3.h5.tmp"));
  EXPECT_EQ(demlab("gap fields " + (dir_ / "obs").string() + " --loads 7.5 --out " + (dir_ / "f2.h5").string(), dir_ / "fields2.log"), 2);
  EXPECT_NE(read(dir_ / "fields2.log").find("no snapshot at 7.5"), std::string::npos) << read(dir_ / "fields2.log");
  EXPECT_FALSE(fs::exists(dir_ / "f2.h5"));

  const std::string cmd = "gap --observed " + (dir_ / "obs").string() + " --scenario " + kTiny +
                          " --effects buoyancy,friction --seeds 2 --leaders 2 -j 2 --threads 1 --out " + (dir_ / "gap").string();
  ASSERT_EQ(demlab(cmd, dir_ / "gap.log"), 0) << read(dir_ / "gap.log");
  const demlab::JsonValue g = demlab::read_json_file((dir_ / "gap" / "gap.json").string());
  EXPECT_EQ(g.string_or("schema", ""), "demlab.gap/1");
  EXPECT_EQ(g.string_or("observed_source", ""), "demlab run");
  EXPECT_EQ(g.string_or("holdout", ""), "last=0.333") << "the default holdout, as it is applied (the failure load is fitted)";
  ASSERT_TRUE(g.at("where.by_stage") && g.at("where.by_stage")->is_array());
  EXPECT_FALSE(g.at("where.by_stage")->items.empty());
  // a demlab results folder gives its hold times through its clock: a fitted and a held-out hold row,
  // each a positive time; and the step a run stopped on (converged = 0) is no settlement row
  int hold_rows = 0, held_out_holds = 0;
  std::vector<double> settlement_loads;
  for (const auto& r : g.at("where.rows")->items) {
    if (r.string_or("observable", "") == "settlement") settlement_loads.push_back(r.number_or("load_kPa", 0));
    if (r.string_or("observable", "") != "hold_time") continue;
    ++hold_rows;
    held_out_holds += r.bool_or("held_out", false);
    EXPECT_GT(r.number_or("observed", 0), 0.0);
    EXPECT_GT(r.number_or("sigma", 0), 0.0);
  }
  EXPECT_EQ(hold_rows, 2);
  EXPECT_EQ(held_out_holds, 1);
  {
    // the field's rows: one per region with cells (strain) or pixels (G² share), at its load, fitted;
    // where.regions sums them up, one entry per region and observable
    std::map<std::string, int> per_region;
    double share_sum = 0;
    for (const auto& r : g.at("where.rows")->items) {
      const std::string o = r.string_or("observable", "");
      if (o != "shear_strain" && o != "g2_share") continue;
      ++per_region[o + ":" + r.string_or("region", "?")];
      EXPECT_NEAR(r.number_or("load_kPa", 0), field_load, 1e-3);
      EXPECT_FALSE(r.bool_or("held_out", true));
      EXPECT_GT(r.number_or("observed", 0), 0.0) << "the strain, and the photoelastic gradient, under a loaded footing";
      EXPECT_GT(r.number_or("sigma", 0), 0.0);
      if (o == "g2_share") {
        share_sum += r.number_or("observed", 0);
        EXPECT_LE(r.number_or("observed", 2), 1.0);
        EXPECT_GE(r.number_or("baseline", -1), 0.0);
      }
    }
    EXPECT_TRUE(per_region.count("shear_strain:under_foundation")) << "the footing is 12 mm wide, the cells 5 mm";
    EXPECT_TRUE(per_region.count("g2_share:under_foundation")) << "the pixels 0.25 mm";
    EXPECT_LE(share_sum, 1.0 + 1e-9) << "the regions do not overlap";
    ASSERT_TRUE(g.at("where.regions") && g.at("where.regions")->is_array());
    EXPECT_EQ(g.at("where.regions")->items.size(), per_region.size());
    for (const auto& reg : g.at("where.regions")->items) {
      const std::string k = reg.string_or("observable", "?") + ":" + reg.string_or("region", "?");
      EXPECT_EQ(reg.number_or("rows", -1), per_region[k]) << k;
    }
    EXPECT_NE(g.string_or("where.regions_note", "").find("fields.h5"), std::string::npos);
    EXPECT_NE(g.string_or("where.regions_note", "").find("photoelastic image"), std::string::npos) << g.string_or("where.regions_note", "");
    EXPECT_NE(read(dir_ / "gap.log").find("by region of the box (shear strain, the baseline's rms z): under_foundation"), std::string::npos)
        << "the printed summary names the regions";
    EXPECT_NE(read(dir_ / "gap.log").find("by region of the box (G² share of the photoelastic images, the baseline's rms z): under_foundation"),
              std::string::npos)
        << read(dir_ / "gap.log");
    EXPECT_TRUE(fs::exists(dir_ / "gap" / "regions.png"));
    EXPECT_NE(read(dir_ / "gap" / "report.html").find("residual map: the baseline"), std::string::npos) << "the residual map is in the report";
  }
  {
    std::ifstream csv(dir_ / "obs" / "load_settlement.csv");
    std::string line;
    std::getline(csv, line);
    int unconverged = 0;
    while (std::getline(csv, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      if (cells.size() > 3 && cells[3] == "0") {   // step,load_kPa,settlement_mm,converged
        ++unconverged;
        for (double p : settlement_loads) EXPECT_NE(p, std::stod(cells[1])) << "the collapse at " << cells[1] << " kPa is a settlement row";
      }
    }
    EXPECT_LE(unconverged, 1);
  }
  ASSERT_TRUE(g.find("ranking") && g.find("ranking")->items.size() == 2u);
  for (const auto& r : g.find("ranking")->items) {
    EXPECT_TRUE(kVocabulary.count(r.string_or("effect", "?"))) << r.string_or("effect", "?");
    EXPECT_TRUE(r.find("interval") && r.find("explained_share") && r.find("heldout_error"));
    // every leader is confirmed by default, each right after its own search (the chains): on both
    // seeds, at a magnitude that is not its baseline, with its runs listed (search, then confirmation)
    EXPECT_TRUE(r.bool_or("confirmed", false)) << r.string_or("effect", "?");
    const demlab::JsonValue* all = r.find("evaluated_all_seeds");
    ASSERT_TRUE(all && all->items.size() >= 2u) << r.string_or("effect", "?");
    EXPECT_NE(all->items[1].number, r.number_or("baseline", -1));
    ASSERT_TRUE(r.find("runs"));
    EXPECT_GE(r.find("runs")->items.size(), 3u);   // screening, at least the seed-1 confirmation, one search run or more
  }
  // every confirmed candidate carries its response model, or says why it has none (docs/gap.md, Method
  // step 9): a line through the baseline's 2 runs and the candidate's (its confirmation's 2 at least;
  // its seed-0 search shares a run with them when the search ends on its screening magnitude), reported
  // inside its own interval
  int models = 0;
  for (const auto& r : g.find("ranking")->items) {
    const demlab::JsonValue* m = r.find("response_model");
    EXPECT_NE(m != nullptr, r.find("response_model_not_used") != nullptr) << r.string_or("effect", "?") << ": a model or the reason for none";
    if (!m) continue;
    ++models;
    EXPECT_GE(m->number_or("runs", 0), 4.0) << r.string_or("effect", "?");
    EXPECT_EQ(m->number_or("dof", -1), m->number_or("runs", 0) - 3.0) << "2 seed offsets and a slope";
    const double mag = r.number_or("parameters.magnitude", -1);
    ASSERT_TRUE(r.find("interval") && r.find("interval")->items.size() == 2u);
    EXPECT_LE(r.find("interval")->items[0].number, mag);
    EXPECT_GE(r.find("interval")->items[1].number, mag);
    ASSERT_TRUE(m->find("steps"));
    EXPECT_GE(m->find("steps")->items.size(), 1u);
    int brackets = 0;
    for (const auto& step : m->find("steps")->items) {
      const std::string rule = step.string_or("rule", "?");
      EXPECT_TRUE(rule == "model" || rule == "bracket") << rule;
      if (rule != "bracket") continue;
      // a bracket is made once, and its magnitude is then run on every seed
      ++brackets;
      EXPECT_TRUE(step.bool_or("run", false));
      bool listed = false;
      for (const auto& e : r.find("evaluated_all_seeds")->items) listed = listed || std::fabs(e.number - step.number_or("magnitude", -1)) < 1e-9;
      EXPECT_TRUE(listed) << "the bracket's magnitude is among those run on every seed";
      const std::string window = step.string_or("window", "?");
      EXPECT_TRUE(window == "beyond" || window == "across") << window;
      EXPECT_EQ(window == "beyond", step.number_or("fit_chi2", 0) < step.number_or("edge_fit_chi2", 0)) << "the better seed mean sets the window";
    }
    EXPECT_LE(brackets, 1);
  }
  EXPECT_GE(models, 1);
  const std::string effect = g.string_or("diagnosis.effect", "?");
  EXPECT_TRUE(kVocabulary.count(effect)) << effect;
  const std::string kind = g.string_or("diagnosis.kind", "?");
  EXPECT_TRUE(kind == "effect" || kind == "parameter" || kind == "none" || kind == "unexplained") << kind;
  const double before = g.number_or("gap_before.heldout_rms_z", -1);
  EXPECT_GT(before, 0.0);
  {
    // the gap above the noise: sqrt(max(0, chi2/n - 1)) of the held-out rows
    const double chi2 = g.number_or("gap_before.heldout_chi2", -1), rows = g.number_or("gap_before.rows", 0);
    EXPECT_NEAR(g.number_or("gap_before.excess_rms_z", -1), std::sqrt(std::max(0.0, chi2 / rows - 1.0)), 1e-9);
  }
  const double conf = g.number_or("diagnosis.confidence", -1);
  EXPECT_GE(conf, 0.0);
  EXPECT_LE(conf, 1.0);
  EXPECT_TRUE(fs::exists(dir_ / "gap" / "report.html"));
  {
    // predictions.csv: the observations, then one line per run with a value for every row; noise.csv:
    // a square covariance under the same row names, with the rows' sigma^2 on its diagonal
    std::ifstream csv(dir_ / "gap" / "predictions.csv");
    std::string head, line;
    std::getline(csv, head);
    const std::size_t rows = g.at("where.rows")->items.size();
    EXPECT_EQ(static_cast<std::size_t>(std::count(head.begin(), head.end(), ',')), 3 + rows) << head;
    std::size_t lines = 0, baselines = 0;
    while (std::getline(csv, line)) {
      ++lines;
      EXPECT_EQ(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')), 3 + rows) << line;
      baselines += line.find(",baseline,") != std::string::npos;
    }
    EXPECT_EQ(lines, 1 + static_cast<std::size_t>(g.number_or("runs", 0))) << "the observations and every run";
    EXPECT_EQ(baselines, 2u);
    std::ifstream nz(dir_ / "gap" / "noise.csv");
    std::getline(nz, line);
    EXPECT_EQ(head.substr(head.find(',', head.find(',', head.find(',', head.find(',') + 1) + 1) + 1) + 1), line);
    std::size_t n = 0;
    for (; std::getline(nz, line); ++n) {
      std::vector<double> v;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) v.push_back(std::stod(c));
      ASSERT_EQ(v.size(), rows);
      const double sigma = g.at("where.rows")->items[n].number_or("sigma", -1);
      EXPECT_NEAR(v[n], sigma * sigma, 1e-6 * sigma * sigma + 1e-12) << "row " << n;
    }
    EXPECT_EQ(n, rows);
  }

  // again: every run comes from the cache, and the verdict is the same
  std::size_t cases = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "gap" / "cache" / "cases")) cases += e.is_directory();
  ASSERT_EQ(demlab(cmd, dir_ / "gap2.log"), 0) << read(dir_ / "gap2.log");
  std::size_t cases2 = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "gap" / "cache" / "cases")) cases2 += e.is_directory();
  EXPECT_EQ(cases2, cases);
  EXPECT_EQ(read(dir_ / "gap2.log").find("running"), std::string::npos) << "no simulation should have run: " << read(dir_ / "gap2.log");
  const demlab::JsonValue g2 = demlab::read_json_file((dir_ / "gap" / "gap.json").string());
  EXPECT_EQ(g2.string_or("diagnosis.effect", "?"), effect);
  EXPECT_EQ(g2.number_or("gap_before.heldout_rms_z", -2), before);
  // the cost is the runs' own wall times, the same whether they ran now or came from the cache
  EXPECT_EQ(g2.number_or("runs", -1), static_cast<double>(cases)) << "this diagnosis used every cached run";
  EXPECT_GT(g.number_or("run_seconds", 0), 0.0);
  EXPECT_EQ(g2.number_or("run_seconds", -1), g.number_or("run_seconds", -2));
  // the host-independent cost: run_seconds in units of the median baseline run (of 2 seeds: their mean)
  ASSERT_TRUE(g.find("baseline_runs") && g.find("baseline_runs")->items.size() == 2u);
  double base_walls = 0;
  for (const auto& id : g.find("baseline_runs")->items)
    base_walls += demlab::read_json_file((dir_ / "gap" / "cache" / "cases" / id.string / "run" / "summary.json").string()).number_or("wall_time_s", -1e9);
  EXPECT_NEAR(g.number_or("baseline_run_seconds", -1), base_walls / 2, 1e-9);
  EXPECT_NEAR(g.number_or("cost_in_baseline_runs", -1), g.number_or("run_seconds", 0) / (base_walls / 2), 1e-9);
  EXPECT_GT(g.number_or("cost_in_baseline_runs", -1), 1.0) << "a diagnosis is more than its baseline";

  // --evaluate: the hidden magnitude run on both seeds and judged on the same rows, the verdict unchanged
  ASSERT_EQ(demlab(cmd + " --evaluate buoyancy=700", dir_ / "gap3.log"), 0) << read(dir_ / "gap3.log");
  const demlab::JsonValue g3 = demlab::read_json_file((dir_ / "gap" / "gap.json").string());
  EXPECT_EQ(g3.string_or("diagnosis.effect", "?"), effect);
  const demlab::JsonValue* hyp = g3.find("hypotheses");
  ASSERT_TRUE(hyp && hyp->items.size() == 1u);
  const demlab::JsonValue& h = hyp->items.front();
  EXPECT_EQ(h.string_or("effect", "?"), "buoyancy");
  EXPECT_EQ(h.number_or("magnitude", 0), 700.0);
  ASSERT_TRUE(h.find("runs"));
  EXPECT_EQ(h.find("runs")->items.size(), 2u);
  EXPECT_LT(h.number_or("heldout_chi2", 1e300), g3.number_or("gap_before.heldout_chi2", 0)) << "the truth predicts the held-out rows better than the baseline";
  const std::string log3 = read(dir_ / "gap3.log");
  EXPECT_NE(log3.find("(--evaluate)"), std::string::npos) << log3;
  // the verdict is in the log before the --evaluate runs start: a run stopped during them keeps it
  const auto verdict_at = log3.find("demlab gap: verdict " + effect);
  const auto evaluate_at = log3.find("--evaluate on every seed");
  EXPECT_NE(verdict_at, std::string::npos) << log3;
  ASSERT_NE(evaluate_at, std::string::npos) << "the --evaluate runs' progress: " << log3;
  EXPECT_LT(verdict_at, evaluate_at) << log3;
  EXPECT_FALSE(g2.find("hypotheses")) << "no --evaluate, no hypotheses";
  EXPECT_NE(read(dir_ / "gap" / "report.html").find("Evaluated magnitudes"), std::string::npos) << "the report lists them";
  EXPECT_NE(read(dir_ / "gap" / "report.html").find("times a baseline run"), std::string::npos) << "the report gives the cost";
}

TEST_F(Gap, SelftestWritesItsTrials) {
  const fs::path out = dir_ / "selftest";
  ASSERT_EQ(demlab("gap selftest --scenario " + kTiny + " --trials 1 --seed 2 --effects friction,buoyancy --seeds 2 --leaders 2 --confirm 1 "
                   "--fields 0.5 --hold-course 0.005 -j 2 --threads 1 --out " + out.string(), dir_ / "selftest.log"), 0)
      << read(dir_ / "selftest.log");
  const demlab::JsonValue s = demlab::read_json_file((out / "selftest.json").string());
  EXPECT_EQ(s.string_or("schema", ""), "demlab.gap-selftest/1");
  {
    // --hold-course 0.005: the hidden run's hold courses, a reading per chunk of every step after the
    // zero, and the trial's diagnosis has course-share rows at 2, 4 and 8 base windows
    EXPECT_TRUE(s.bool_or("hold_course", false));
    EXPECT_EQ(s.number_or("hold_course_error_mm", -1), 0.005);
    std::ifstream hc(out / "trial-0" / "observed" / "hold_course.csv");
    std::string line;
    ASSERT_TRUE(std::getline(hc, line));
    EXPECT_EQ(line, "load_kPa,time_s,drop_mm");
    std::set<std::string> steps;
    while (std::getline(hc, line)) steps.insert(line.substr(0, line.find(',')));
    std::ifstream ls(out / "trial-0" / "observed" / "load_settlement.csv");
    int rows = -2;   // the header and the zero have no hold course
    while (std::getline(ls, line)) ++rows;
    EXPECT_EQ(static_cast<int>(steps.size()), rows) << "every step after the zero has readings";
    const demlab::JsonValue tg = demlab::read_json_file((out / "trial-0" / "gap.json").string());
    std::set<double> times;
    for (const auto& r : tg.at("where.rows")->items)
      if (r.string_or("observable", "") == "course_share") {
        times.insert(r.number_or("time_s", -1));
        EXPECT_GE(r.number_or("observed", -1), 0.0);
        EXPECT_LE(r.number_or("observed", 9), 1.1) << "a share of the final drop, with reading errors";
      }
    ASSERT_EQ(times.size(), 3u) << "rows at 2, 4 and 8 windows";
    EXPECT_NEAR(*times.rbegin() / *times.begin(), 4.0, 1e-9);
    // and the courses' spread, t75 / t25 on the grid of the base window (half the first time): at least
    // 1 when its readings rise, as they do on average with errors of 0.005 mm
    int spread_rows = 0;
    for (const auto& r : tg.at("where.rows")->items)
      if (r.string_or("observable", "") == "course_spread") {
        ++spread_rows;
        EXPECT_NEAR(r.number_or("grid_s", -1), 0.5 * *times.begin(), 1e-12);
        EXPECT_GT(r.number_or("observed", -1), 1.0);
        EXPECT_LT(r.number_or("observed", 1e9), 100.0);
      }
    EXPECT_GE(spread_rows, 1) << "a fitted and, with enough held-out steps, a held-out row";
  }
  {
    // --fields 0.5: the pseudo-observation has a strain field at the last load step at rest at or
    // below half its failure load, with noise, and the trial's diagnosis compares it region by region
    ASSERT_TRUE(s.find("field_fractions") && s.find("field_fractions")->items.size() == 1u);
    EXPECT_EQ(s.number_or("field_noise_percent", -1), 0.05);
    ASSERT_TRUE(fs::exists(out / "trial-0" / "observed" / "fields.h5"));
    const demlab::JsonValue tg = demlab::read_json_file((out / "trial-0" / "gap.json").string());
    const double fail_min = demlab::read_json_file((out / "trial-0" / "observed" / "failure.json").string()).number_or("failure_kPa_min", -1);
    int strain_rows = 0;
    for (const auto& r : tg.at("where.rows")->items)
      if (r.string_or("observable", "") == "shear_strain") {
        ++strain_rows;
        EXPECT_LE(r.number_or("load_kPa", 1e9), 0.5 * fail_min + 1e-6);
      }
    EXPECT_GE(strain_rows, 1);
    int share_rows = 0;
    for (const auto& r : tg.at("where.rows")->items) share_rows += r.string_or("observable", "") == "g2_share";
    EXPECT_GE(share_rows, 1) << "and a photoelastic image at the same load";
    EXPECT_FALSE(tg.at("where.regions")->items.empty());
  }
  ASSERT_TRUE(s.find("trials") && s.find("trials")->items.size() == 1u);
  const demlab::JsonValue& t = s.find("trials")->items[0];
  const std::string hidden = t.string_or("hidden", "?"), named = t.string_or("named", "?");
  EXPECT_TRUE(hidden == "friction" || hidden == "buoyancy" || hidden == "none") << hidden;
  EXPECT_TRUE(kVocabulary.count(named)) << named;
  EXPECT_TRUE(t.find("true_magnitude") && t.find("fitted_magnitude") && t.find("gap_before") && t.find("gap_after"));
  EXPECT_EQ(s.number_or("summary.trials", 0), 1);
  EXPECT_TRUE(s.at("confusion." + hidden + "." + named)) << "the confusion matrix counts the trial";
  // the hidden effect's size against its twin (same packing, no hidden cause); none has no twin
  ASSERT_TRUE(t.find("detectable") && t.find("effect_chi2"));
  if (hidden != "none") {
    EXPECT_GE(t.number_or("effect_chi2", -1), 0.0);
    // the truth judged on the diagnosis's seeds, after its verdict: in selftest.json and as the trial's hypothesis
    ASSERT_TRUE(t.find("truth")) << "a hidden cause is judged at its true magnitude";
    EXPECT_GE(t.number_or("truth.fit_chi2", -1), 0.0);
    EXPECT_GE(t.number_or("truth.heldout_chi2", -1), 0.0);
    EXPECT_GT(t.number_or("truth.run_seconds", 0), 0.0);
    {
      // the hidden cause's expected held-out gap, its seed mean against the baseline's on the same seeds,
      // and what the answer leaves of it
      const double sb = t.number_or("truth.signature_before", -1), sa = t.number_or("truth.signature_after", -1);
      EXPECT_GT(sb, 0.0) << "the hidden cause moves its own packings' held-out rows";
      EXPECT_GE(sa, 0.0);
      EXPECT_NEAR(t.number_or("truth.signature_shrink", -9), 1.0 - sa / sb, 1e-12);
      // recomputed from the trial's predictions.csv and noise.csv: the truth's runs' mean less the
      // baseline's, over the held-out columns, in the diagnosis's noise
      const demlab::JsonValue tg = demlab::read_json_file((out / "trial-0" / "gap.json").string());
      std::set<std::string> truth_runs;
      for (const auto& id : tg.find("hypotheses")->items[0].find("runs")->items) truth_runs.insert(id.string);
      const auto cells = [](const std::string& line) {
        std::vector<std::string> c;
        std::stringstream ss(line);
        for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
        return c;
      };
      std::ifstream pc(out / "trial-0" / "predictions.csv");
      std::string line;
      std::getline(pc, line);
      const std::vector<std::string> head = cells(line);
      const std::size_t n = head.size() - 4;
      Eigen::VectorXd truth = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n)), base = truth;
      int nt = 0, nb = 0;
      while (std::getline(pc, line)) {
        const std::vector<std::string> c = cells(line);
        const bool is_truth = truth_runs.count(c[0]) > 0, is_base = c[1] == "baseline";
        if (!is_truth && !is_base) continue;
        for (std::size_t k = 0; k < n; ++k) (is_truth ? truth : base)[static_cast<Eigen::Index>(k)] += std::stod(c[4 + k]);
        (is_truth ? nt : nb) += 1;
      }
      ASSERT_EQ(nt, 2);
      ASSERT_EQ(nb, 2);
      std::ifstream nz(out / "trial-0" / "noise.csv");
      std::getline(nz, line);
      Eigen::MatrixXd cov(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
      for (std::size_t i = 0; i < n && std::getline(nz, line); ++i) {
        const std::vector<std::string> c = cells(line);
        for (std::size_t j = 0; j < n; ++j) cov(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = std::stod(c[j]);
      }
      std::vector<bool> test(n);
      for (std::size_t k = 0; k < n; ++k) test[k] = head[4 + k].find("(held out)") != std::string::npos;
      const demlab::gap::Noise noise(cov.diagonal().cwiseSqrt(), cov);
      EXPECT_NEAR(demlab::gap::rms_z(truth / nt - base / nb, noise, test), sb, 1e-5 * sb) << "the signature is the truth's mean less the baseline's";
      if (t.bool_or("correct", false))
        EXPECT_NEAR(s.number_or("summary.median_signature_shrink", -9), 1.0 - sa / sb, 1e-12);
      else
        EXPECT_FALSE(s.at("summary.median_signature_shrink") && s.at("summary.median_signature_shrink")->is_number()) << "counted when named right only";
    }
    const demlab::JsonValue g = demlab::read_json_file((out / "trial-0" / "gap.json").string());
    ASSERT_TRUE(g.find("hypotheses") && g.find("hypotheses")->items.size() == 1u);
    const demlab::JsonValue& h = g.find("hypotheses")->items[0];
    EXPECT_EQ(h.string_or("effect", "?"), hidden);
    EXPECT_DOUBLE_EQ(h.number_or("magnitude", -1), t.number_or("true_magnitude", -2));
    EXPECT_DOUBLE_EQ(h.number_or("heldout_chi2", -1), t.number_or("truth.heldout_chi2", -2));
    EXPECT_EQ(h.find("runs")->items.size(), 2u) << "on each of the --seeds 2";
    // the diagnosis's cost leaves them out: the trial's runs are its own, the observation's and the twin's
    EXPECT_EQ(t.number_or("runs", -1), g.number_or("runs", -9) + 2) << "the truth's runs are not the diagnosis's";
    for (const auto& r : g.find("ranking")->items)
      for (const auto& id : r.find("runs")->items)
        for (const auto& hid : h.find("runs")->items) EXPECT_NE(id.string, hid.string) << "a truth run among " << r.string_or("effect", "?") << "'s";
    // named right: the fitted interval is gap.json's, whether it holds the truth, and whether the truth
    // fits the fitted rows better than the named magnitude by more than 3.84
    ASSERT_TRUE(t.find("fitted_interval") && t.find("fitted_interval")->items.size() == 2u);
    if (named == hidden) {
      const double lo = t.find("fitted_interval")->items[0].number, hi = t.find("fitted_interval")->items[1].number;
      ASSERT_TRUE(g.at("diagnosis.parameters.interval") && g.at("diagnosis.parameters.interval")->items.size() == 2u);
      EXPECT_DOUBLE_EQ(lo, g.at("diagnosis.parameters.interval")->items[0].number);
      EXPECT_DOUBLE_EQ(hi, g.at("diagnosis.parameters.interval")->items[1].number);
      EXPECT_LE(lo, t.number_or("fitted_magnitude", -1));
      EXPECT_GE(hi, t.number_or("fitted_magnitude", 1e300));
      const double m = t.number_or("true_magnitude", -1);
      EXPECT_EQ(t.find("truth_in_interval")->boolean, m >= lo && m <= hi);
      const double dchi2 = t.number_or("truth.fit_chi2_minus_named", 1e300);
      const auto& ranking = g.find("ranking")->items;
      const auto entry = std::find_if(ranking.begin(), ranking.end(), [&](const demlab::JsonValue& r) { return r.string_or("effect", "") == named; });
      ASSERT_NE(entry, ranking.end()) << "the named candidate is in the ranking";
      EXPECT_NEAR(dchi2, t.number_or("truth.fit_chi2", 0) - entry->number_or("fit_chi2", 0), 1e-9);
      ASSERT_TRUE(t.at("truth.resolved"));
      EXPECT_EQ(t.at("truth.resolved")->boolean, dchi2 < -3.84);
      EXPECT_EQ(s.number_or("summary.truth_in_interval", -1), (m >= lo && m <= hi) ? 1 : 0);
    } else {
      EXPECT_FALSE(t.find("truth_in_interval")->boolean) << "named wrong: no interval of the hidden cause";
    }
  } else {
    EXPECT_FALSE(t.find("truth")) << "nothing hidden, nothing to judge";
  }
  EXPECT_GE(s.number_or("summary.correct_or_undetectable_named_none", -1), s.number_or("summary.correct", 0));
}

// loading_rate: every step after the first ramps its increment at the rate, then is held by the rule:
// 5 kPa at 666.7 kPa/s = 7.5 ms = 625 steps of 12 us, then whole 3 ms chunks (at least min_chunks).
TEST_F(Gap, LoadingRateRampsEachStepThenHoldsIt) {
  std::string text = read(kTiny);
  text.replace(text.find("start_kPa = 5.886"), 17, "start_kPa = 5.886\nrate_kPa_per_s = 666.6667");
  text.replace(text.find("max_kPa = 400.0"), 15, "max_kPa = 30.0");
  const fs::path sc = dir_ / "rate.toml";
  std::ofstream(sc) << text;
  ASSERT_EQ(demlab("run " + sc.string() + " --out " + (dir_ / "rate").string() + " --quiet --no-figures --threads 1", dir_ / "rate.log"), 0)
      << read(dir_ / "rate.log");
  std::ifstream f(dir_ / "rate" / "load_settlement.csv");
  std::string line;
  std::getline(f, line);
  ASSERT_NE(line.find("chunks"), std::string::npos);
  int rows = 0;
  double t_prev = -1;
  while (std::getline(f, line)) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    const int chunks = std::stoi(c[4]);
    const double t = std::stod(c[7]);
    if (rows > 0) {
      EXPECT_GE(chunks, 3) << line;
      EXPECT_NEAR(t - t_prev, 0.0075 + chunks * 0.003, 1e-6) << "a 7.5 ms ramp, then the hold's chunks: " << line;
    }
    if (rows == 0) {
      EXPECT_GE(chunks, 3) << "the first step is held to equilibrium: " << line;
    }
    t_prev = t;
    ++rows;
  }
  EXPECT_GE(rows, 3);
}

TEST_F(Gap, BadInputIsNamed) {
  EXPECT_EQ(demlab("gap --observed " + (dir_ / "nothing").string() + " --scenario " + kTiny + " --out " + (dir_ / "x").string(), dir_ / "e1.log"), 2);
  EXPECT_NE(read(dir_ / "e1.log").find("not a folder"), std::string::npos) << read(dir_ / "e1.log");
  fs::create_directories(dir_ / "o");
  std::ofstream(dir_ / "o" / "load_settlement.csv") << "load_kPa,settlement_mm\n5,0\n10,0.5\n15,oops\n";
  EXPECT_EQ(demlab("gap --observed " + (dir_ / "o").string() + " --scenario " + kTiny + " --out " + (dir_ / "x").string(), dir_ / "e2.log"), 2);
  EXPECT_NE(read(dir_ / "e2.log").find("load_settlement.csv:4"), std::string::npos) << read(dir_ / "e2.log");
  std::ofstream(dir_ / "o" / "load_settlement.csv") << "load_kPa,settlement_mm\n5,0\n10,0.5\n15,1\n";
  EXPECT_EQ(demlab("gap --observed " + (dir_ / "o").string() + " --scenario " + kTiny + " --effects gravity --out " + (dir_ / "x").string(), dir_ / "e3.log"), 2);
  EXPECT_NE(read(dir_ / "e3.log").find("unknown candidate 'gravity'"), std::string::npos) << read(dir_ / "e3.log");
  EXPECT_EQ(demlab("gap --observed " + (dir_ / "o").string() + " --scenario " + kTiny + " --holdout last=3 --out " + (dir_ / "x").string(), dir_ / "e4.log"), 2);
  EXPECT_NE(read(dir_ / "e4.log").find("last=F"), std::string::npos) << read(dir_ / "e4.log");
  EXPECT_EQ(demlab("gap --observed " + (dir_ / "o").string() + " --scenario " + kTiny + " --mean-steps 9 --out " + (dir_ / "x").string(), dir_ / "e5.log"), 2);
  EXPECT_NE(read(dir_ / "e5.log").find("--mean-steps 9"), std::string::npos) << read(dir_ / "e5.log");
  for (const auto& [arg, says] : std::vector<std::pair<std::string, std::string>>{
           {"buoyancy", "give NAME=VALUE"}, {"gravity=1", "give NAME=VALUE"}, {"buoyancy=heavy", "'heavy' is not a number"},
           {"buoyancy=1e9", "outside buoyancy's range"}}) {
    EXPECT_EQ(demlab("gap --observed " + (dir_ / "o").string() + " --scenario " + kTiny + " --evaluate " + arg + " --out " + (dir_ / "x").string(), dir_ / "e7.log"), 2) << arg;
    EXPECT_NE(read(dir_ / "e7.log").find(says), std::string::npos) << read(dir_ / "e7.log");
  }
  // a damaged fields.h5 is named before anything runs
  std::ofstream(dir_ / "o" / "fields.h5") << "not an HDF5 file\n";
  EXPECT_EQ(demlab("gap --observed " + (dir_ / "o").string() + " --scenario " + kTiny + " --out " + (dir_ / "x").string(), dir_ / "e10.log"), 2);
  EXPECT_NE(read(dir_ / "e10.log").find("fields.h5: not an HDF5 file"), std::string::npos) << read(dir_ / "e10.log");
  // and by the check that runs nothing; without it the folder's rows are listed
  EXPECT_EQ(demlab("gap observations " + (dir_ / "o").string(), dir_ / "e10b.log"), 2);
  EXPECT_NE(read(dir_ / "e10b.log").find("fields.h5: not an HDF5 file"), std::string::npos) << read(dir_ / "e10b.log");
  fs::remove(dir_ / "o" / "fields.h5");
  EXPECT_EQ(demlab("gap observations " + (dir_ / "o").string() + " --holdout above=10", dir_ / "e10c.log"), 0) << read(dir_ / "e10c.log");
  EXPECT_NE(read(dir_ / "e10c.log").find("held out"), std::string::npos) << read(dir_ / "e10c.log");
  EXPECT_NE(read(dir_ / "e10c.log").find("settlement"), std::string::npos) << read(dir_ / "e10c.log");
  EXPECT_EQ(demlab("gap observations " + (dir_ / "o").string() + " --holdout bogus", dir_ / "e10d.log"), 2);
  EXPECT_NE(read(dir_ / "e10d.log").find("bogus"), std::string::npos) << read(dir_ / "e10d.log");
  EXPECT_FALSE(fs::exists(dir_ / "x" / "gap.json"));
  // a selftest trial that was not drawn is named, and nothing runs (--cache is an option of the selftest too)
  EXPECT_EQ(demlab("gap selftest --scenario " + kTiny + " --trials 2 --only 1,2 --max-kPa 50 --cache " + (dir_ / "stc").string() +
                       " --out " + (dir_ / "st").string(), dir_ / "e6.log"), 2);
  EXPECT_NE(read(dir_ / "e6.log").find("'2' is not a trial number 0-1"), std::string::npos) << read(dir_ / "e6.log");
  EXPECT_FALSE(fs::exists(dir_ / "st" / "selftest.json"));
  EXPECT_EQ(demlab("gap selftest --scenario " + kTiny + " --trials 2 --fields 0.5,1.5 --out " + (dir_ / "st").string(), dir_ / "e11.log"), 2);
  EXPECT_NE(read(dir_ / "e11.log").find("'1.5' is not a fraction"), std::string::npos) << read(dir_ / "e11.log");
  // the selftest judges each hidden truth itself; --evaluate there is named, and --no-truth is not an option of gap
  EXPECT_EQ(demlab("gap selftest --scenario " + kTiny + " --trials 2 --evaluate buoyancy=700 --max-kPa 50 --out " + (dir_ / "st").string(), dir_ / "e8.log"), 2);
  EXPECT_NE(read(dir_ / "e8.log").find("--evaluate is not an option of the selftest"), std::string::npos) << read(dir_ / "e8.log");
  EXPECT_EQ(demlab("gap --observed " + (dir_ / "o").string() + " --scenario " + kTiny + " --no-truth --out " + (dir_ / "x").string(), dir_ / "e9.log"), 2);
  EXPECT_NE(read(dir_ / "e9.log").find("unknown option --no-truth"), std::string::npos) << read(dir_ / "e9.log");
  EXPECT_EQ(demlab("gap selftest --scenario " + kTiny + " --trials 2 --hold-course -0.01 --out " + (dir_ / "st").string(), dir_ / "e12.log"), 2);
  EXPECT_NE(read(dir_ / "e12.log").find("--hold-course needs each reading's error in mm, a number >= 0"), std::string::npos) << read(dir_ / "e12.log");
  EXPECT_FALSE(fs::exists(dir_ / "st" / "selftest.json"));
  EXPECT_FALSE(fs::exists(dir_ / "x" / "gap.json"));
}

}  // namespace
