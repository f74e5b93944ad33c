// `demlab gap`, `demlab gap selftest`, `demlab gap fields` and `demlab gap observations`: their options,
// read and checked, then handed to the diagnosis's driver (gap/driver/).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli.hpp"
#include "driver/diagnosis.hpp"
#include "driver/selftest.hpp"
#include "library/build.hpp"
#include "library/diagnose.hpp"
#include "library/selftest.hpp"
#include "library/validate.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"

namespace demlab::cli {

namespace fs = std::filesystem;
using gap::driver::Settings;
using gap::driver::set_load_cap;
using exec::ExecConfig;

namespace {

double number_option(const Args& a, const std::string& key, double def) {
  const std::string v = a.option(key, "");
  if (v.empty()) return def;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (end == v.c_str() || *end) throw InputError(std::string("demlab gap: ") + key + " '" + v + "' is not a number");
  return x;
}

Settings read_settings(const Args& a, const std::string& default_cap) {
  Settings s;
  s.scenario_path = a.option("--scenario", "");
  if (s.scenario_path.empty()) throw InputError("demlab gap: --scenario BASE.toml is required");
  s.base = scn::load_scenario(s.scenario_path);
  s.base_text = read_file(s.scenario_path);
  s.base_dir = fs::absolute(s.scenario_path).parent_path().string();
  const std::string eff = a.option("--effects", "");
  if (!eff.empty()) {
    std::stringstream ss(eff);
    std::string item;
    const auto& voc = gap::vocabulary();
    while (std::getline(ss, item, ',')) {
      if (std::find(voc.begin(), voc.end() - 2, item) == voc.end() - 2) {
        std::string list;
        for (auto it = voc.begin(); it != voc.end() - 2; ++it) list += (list.empty() ? "" : ", ") + *it;
        throw InputError("demlab gap: --effects: unknown candidate '" + item + "'; known: " + list);
      }
      s.effects.push_back(item);
    }
  }
  const std::string hyp = a.option("--evaluate", "");
  if (!hyp.empty()) {
    std::stringstream ss(hyp);
    std::string item;
    const auto cat = gap::catalogue(s.base);
    while (std::getline(ss, item, ',')) {
      const auto eq = item.find('=');
      const std::string name = item.substr(0, eq);
      const auto c = std::find_if(cat.begin(), cat.end(), [&](const gap::Candidate& x) { return x.name == name; });
      if (eq == std::string::npos || c == cat.end())
        throw InputError("demlab gap: --evaluate '" + item + "': give NAME=VALUE with NAME a candidate this scenario allows (demlab gap --help)");
      char* end = nullptr;
      const std::string v = item.substr(eq + 1);
      const double value = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(value))
        throw InputError("demlab gap: --evaluate '" + item + "': '" + v + "' is not a number");
      if (value < c->lo || value > c->hi)
        throw InputError("demlab gap: --evaluate '" + item + "': outside " + name + "'s range " + std::to_string(c->lo) + " to " + std::to_string(c->hi) + " " + c->unit);
      if (!s.effects.empty() && std::find(s.effects.begin(), s.effects.end(), name) == s.effects.end())
        throw InputError("demlab gap: --evaluate '" + item + "': " + name + " is not among --effects");
      s.hypotheses.push_back({name, value});
    }
  }
  s.holdout_spec = a.option("--holdout", "");
  s.holdout = gap::parse_holdout(s.holdout_spec);
  if (s.holdout_spec.empty()) s.holdout_spec = gap::kDefaultHoldoutSpec;   // parsed as Holdout{}, reported by name
  s.seeds = static_cast<int>(a.integer("--seeds", 3));
  s.leaders = static_cast<int>(a.integer("--leaders", 3));
  // every leader by default: which refit carries over best is not told reliably by seed 0 alone (on the
  // README's example friction 0.344, true 0.341, was left unconfirmed behind polydispersity on its
  // seed-0 held-out chi2, and stiffness was named)
  s.confirm = static_cast<int>(a.integer("--confirm", s.leaders));
  s.mean_steps = static_cast<int>(a.integer("--mean-steps", 1));
  if (s.mean_steps < 0 || s.mean_steps > 5) throw InputError("demlab gap: --mean-steps " + std::to_string(s.mean_steps) + "; allowed 0-5");
  s.leader_steps = static_cast<int>(a.integer("--leader-steps", 2));
  if (s.leader_steps < 0 || s.leader_steps > 5) throw InputError("demlab gap: --leader-steps " + std::to_string(s.leader_steps) + "; allowed 0-5");
  if (s.seeds < 1 || s.seeds > 50) throw InputError("demlab gap: --seeds " + std::to_string(s.seeds) + "; allowed 1-50");
  if (s.leaders < 1 || s.leaders > 20) throw InputError("demlab gap: --leaders " + std::to_string(s.leaders) + "; allowed 1-20");
  if (s.confirm < 1 || s.confirm > s.leaders) throw InputError("demlab gap: --confirm must be 1..--leaders");
  // --max-kPa P | auto | none; `auto` is resolved against the observations (set_auto_cap)
  s.cap_spec = a.option("--max-kPa", default_cap);
  if (s.cap_spec != "auto" && s.cap_spec != "none") {
    const double cap = number_option(a, "--max-kPa", 0.0);
    if (!(cap > 0)) throw InputError("demlab gap: --max-kPa must be > 0 kPa, auto or none");
    set_load_cap(s, cap);
  }
  return s;
}

ExecConfig exec_config(const Args& a, const std::string& self) {
  ExecConfig c;
  c.executor = a.option("--executor", "local");
  if (c.executor != "local" && c.executor != "slurm") throw InputError("demlab gap: --executor '" + c.executor + "'; use local or slurm");
  c.jobs = static_cast<int>(a.integer("--jobs", std::max(1u, std::thread::hardware_concurrency())));
  c.threads = static_cast<int>(a.integer("--threads", std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / c.jobs)));
  c.retries = static_cast<int>(a.integer("--retries", 1));
  c.partition = a.option("--partition", "");
  c.self = self;
  c.job_name = "gap";
  c.figures = false;
  return c;
}

int cmd_gap_selftest(const Args& a, const std::string& self) {
  if (a.has("--library")) {
    gap::library::SelftestOptions o;
    o.library = a.option("--library", "");
    o.out = a.option("--out", "results/gap-selftest");
    o.cache = a.option("--cache", "");
    o.seed = a.integer("--seed", 1);
    o.trials = static_cast<int>(a.integer("--trials", 20));
    o.exec = exec_config(a, self);
    o.exec.job_name = "gap-selftest";
    a.reject_unknown();
    return gap::library::run_library_selftest(o);
  }
  Settings st = read_settings(a, "none");
  if (st.cap_spec == "auto")
    throw InputError("demlab gap selftest: --max-kPa auto would give every trial its own runs; give a load in kPa (the trials share their baseline and screening runs)");
  const int trials = static_cast<int>(a.integer("--trials", 10));
  const long seed = a.integer("--seed", 1);
  const double noise = number_option(a, "--noise-mm", 0.03);
  const fs::path out = a.option("--out", "results/gap-selftest");
  const std::string only_spec = a.option("--only", "");
  const fs::path cache_dir = a.option("--cache", (out / "cache").string());
  const bool judge_truth = !a.flag("--no-truth");
  // --fields F1,F2: field observations too, at these fractions of the hidden run's failure load
  const std::string fields_spec = a.option("--fields", "");
  const double field_noise = number_option(a, "--field-noise", 0.05);
  // --hold-course E: each hold's time course too, every reading with an error of E mm
  const bool with_course = a.has("--hold-course");
  const double course_error = number_option(a, "--hold-course", 0.0);
  ExecConfig ec = exec_config(a, self);
  a.reject_unknown();
  std::vector<double> field_fractions;
  {
    std::stringstream ss(fields_spec);
    for (std::string item; std::getline(ss, item, ',');) {
      char* e = nullptr;
      const double f = std::strtod(item.c_str(), &e);
      if (item.empty() || *e != '\0' || !(f > 0 && f <= 1))
        throw InputError("demlab gap selftest: --fields " + fields_spec + ": '" + item + "' is not a fraction 0 < F <= 1 of the failure load");
      field_fractions.push_back(f);
    }
  }
  if (!(field_noise >= 0)) throw InputError("demlab gap selftest: --field-noise must be >= 0 (% strain)");
  if (with_course && (a.option("--hold-course", "").empty() || !(course_error >= 0)))
    throw InputError("demlab gap selftest: --hold-course needs each reading's error in mm, a number >= 0 (e.g. --hold-course 0.005)");
  if (!st.hypotheses.empty())
    throw InputError("demlab gap selftest: --evaluate is not an option of the selftest: it judges every trial's hidden cause at its true magnitude itself (--no-truth skips that)");
  if (trials < 1 || trials > 1000) throw InputError("demlab gap selftest: --trials " + std::to_string(trials) + "; allowed 1-1000");
  // --only I,J,...: run just these trials of the N drawn (the draws do not depend on which are run),
  // so a long selftest can be split over machines or runs and its trials compared one by one
  std::vector<int> only;
  {
    std::stringstream ss(only_spec);
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const long t = std::strtol(item.c_str(), &end, 10);
      if (item.empty() || *end || t < 0 || t >= trials)
        throw InputError("demlab gap selftest: --only '" + only_spec + "': '" + item + "' is not a trial number 0-" + std::to_string(trials - 1));
      if (std::find(only.begin(), only.end(), static_cast<int>(t)) == only.end()) only.push_back(static_cast<int>(t));
    }
    if (only.empty())
      for (int t = 0; t < trials; ++t) only.push_back(t);
    std::sort(only.begin(), only.end());
  }
  if (!(noise >= 0)) throw InputError("demlab gap selftest: --noise-mm must be >= 0");
  gap::driver::SelftestOptions o;
  o.trials = trials;
  o.seed = seed;
  o.only = only;
  o.noise_mm = noise;
  o.out = out;
  o.cache_dir = cache_dir;
  o.judge_truth = judge_truth;
  o.field_fractions = field_fractions;
  o.fields_spec = fields_spec;
  o.field_noise = field_noise;
  o.with_course = with_course;
  o.course_error = course_error;
  return gap::driver::run_selftest(st, o, ec);
}

// `demlab gap fields RUN_DIR --loads P1,P2 [--fringe-kPa F|auto] --out FILE.h5`: field observations
// from a demlab run
int cmd_gap_fields(const Args& a) {
  if (a.positional_count() < 2) throw InputError("demlab gap fields: needs RUN_DIR, a demlab results folder");
  const std::string run = a.positional(1, "RUN_DIR");
  const std::string loads_spec = a.option("--loads", "");
  const std::string out = a.option("--out", "");
  gap::FieldsSpec spec;
  spec.cell_mm = number_option(a, "--cell-mm", 5.0);
  spec.sigma_percent = number_option(a, "--sigma", 0.05);
  const std::string fringe = a.option("--fringe-kPa", "");
  spec.pixel_mm = number_option(a, "--pixel-mm", 0.25);
  a.reject_unknown();
  if (out.empty()) throw InputError("demlab gap fields: --out FILE.h5 is required (an observation folder's fields.h5)");
  spec.photoelastic = !fringe.empty();
  if (!fringe.empty() && fringe != "auto") {
    char* e = nullptr;
    const double f = std::strtod(fringe.c_str(), &e);
    if (*e != '\0' || !(f > 0) || !std::isfinite(f))
      throw InputError("demlab gap fields: --fringe-kPa " + fringe + ": needs the grains' fringe value in kPa (> 0), or auto");
    spec.fringe_kPa = f;
  }
  std::vector<double> loads;
  std::stringstream ss(loads_spec);
  for (std::string item; std::getline(ss, item, ',');) {
    char* e = nullptr;
    const double p = std::strtod(item.c_str(), &e);
    if (item.empty() || *e != '\0' || !(p > 0)) throw InputError("demlab gap fields: --loads " + loads_spec + ": '" + item + "' is not a load in kPa");
    loads.push_back(p);
  }
  return gap::driver::write_field_observations(run, loads, spec, out);
}

// `demlab gap observations OBS [--holdout SPEC]`: the rows an observation folder gives the diagnosis,
// read and checked as `demlab gap` reads them, without running anything
int cmd_gap_observations(const Args& a) {
  if (a.positional_count() < 2) throw InputError("demlab gap observations: needs OBS, an observation folder");
  const std::string dir = a.positional(1, "OBS");
  const std::string spec = a.option("--holdout", "last=0.333");
  a.reject_unknown();
  return gap::driver::print_observation_rows(dir, spec);
}

// `demlab gap library build|info`
int cmd_gap_library(const Args& a, const std::string& self) {
  if (a.positional_count() < 2) throw InputError("demlab gap library: needs build, info or validate");
  const std::string sub = a.positional(1, "build|info");
  if (sub == "info") {
    if (a.positional_count() < 3) throw InputError("demlab gap library info: needs LIB, a library folder");
    const std::string lib = a.positional(2, "LIB");
    a.reject_unknown();
    return gap::library::print_library_info(lib);
  }
  if (sub == "validate") {
    if (a.positional_count() < 3) throw InputError("demlab gap library validate: needs LIB, a library folder");
    const std::string lib = a.positional(2, "LIB");
    const std::string out = a.option("--out", "");
    a.reject_unknown();
    return gap::library::run_validation(lib, out);
  }
  if (sub != "build") throw InputError("demlab gap library: unknown subcommand '" + sub + "'; use build, info or validate");
  gap::library::BuildOptions o;
  o.scenario_path = a.option("--scenario", "");
  if (o.scenario_path.empty()) throw InputError("demlab gap library build: --scenario BASE.toml is required");
  o.out = a.option("--out", "");
  if (o.out.empty()) throw InputError("demlab gap library build: --out LIB is required");
  o.cache = a.option("--cache", "");
  o.seeds = static_cast<int>(a.integer("--seeds", 8));
  o.baseline_seeds = static_cast<int>(a.integer("--baseline-seeds", 3 * o.seeds));
  std::stringstream ss(a.option("--candidates", ""));
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) o.candidates.push_back(item);
  o.exec = exec_config(a, self);
  o.exec.job_name = "gap-library";
  a.reject_unknown();
  return gap::library::build_library(o);
}

}  // namespace

int cmd_gap(const Args& a) {
  const std::string self = fs::canonical("/proc/self/exe").string();
  if (a.positional_count() > 0) {
    const std::string sub = a.positional(0, "selftest");
    if (sub == "fields") return cmd_gap_fields(a);
    if (sub == "observations") return cmd_gap_observations(a);
    if (sub == "library") return cmd_gap_library(a, self);
    if (sub != "selftest") throw InputError("demlab gap: unknown subcommand '" + sub + "'; use library, selftest, fields or observations");
    return cmd_gap_selftest(a, self);
  }
  const std::string observed = a.option("--observed", "");
  if (observed.empty()) throw InputError("demlab gap: --observed OBS is required (a folder with load_settlement.csv)");
  if (a.has("--library")) {
    gap::library::DiagnosisOptions o;
    o.library = a.option("--library", "");
    o.observed = observed;
    o.out = a.option("--out", "results/gap");
    o.holdout_spec = a.option("--holdout", gap::kDefaultHoldoutSpec);
    o.confirm = static_cast<int>(a.integer("--confirm", 0));
    o.cache = a.option("--cache", "");
    o.exec = exec_config(a, self);
    o.exec.job_name = "gap-confirm";
    a.reject_unknown();
    return gap::library::run_library_diagnosis(o);
  }
  Settings st = read_settings(a, "auto");
  const fs::path out = a.option("--out", "results/gap");
  const ExecConfig ec = exec_config(a, self);
  const fs::path cache_dir = a.option("--cache", (out / "cache").string());
  a.reject_unknown();
  return gap::driver::run_diagnosis(st, observed, out, ec, cache_dir);
}

}  // namespace demlab::cli
