// Observation folders, demlab results folders, and the observable vector built from them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "core/fields.hpp"
#include "core/photoelastic.hpp"
#include "core/gap.hpp"
#include "h5/reader.hpp"
#include "util/errors.hpp"
#include "util/json_read.hpp"

namespace demlab::gap {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    cell.erase(0, cell.find_first_not_of(" \t\r"));
    cell.erase(cell.find_last_not_of(" \t\r") + 1);
    out.push_back(cell);
  }
  return out;
}

double cell_number(const std::string& cell, const std::string& where) {
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || end == cell.c_str() || *end != '\0' || !std::isfinite(v))
    throw InputError(where + ": '" + cell + "' is not a number");
  return v;
}

// load_settlement.csv, located by header names.
Curve read_curve(const fs::path& path, bool observed) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": cannot be read (an observation folder needs load_settlement.csv)");
  std::string line;
  if (!std::getline(in, line)) throw InputError(path.string() + ": empty file");
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);   // a UTF-8 byte-order mark (a spreadsheet's export)
  const auto head = split_csv(line);
  int c_load = -1, c_s = -1, c_sig = -1, c_hold = -1, c_time = -1, c_chunks = -1, c_conv = -1, c_first = -1, c_window = -1;
  for (std::size_t i = 0; i < head.size(); ++i) {
    if (head[i] == "load_kPa") c_load = static_cast<int>(i);
    if (head[i] == "settlement_mm") c_s = static_cast<int>(i);
    if (head[i] == "sigma_mm") c_sig = static_cast<int>(i);
    if (head[i] == "hold_s") c_hold = static_cast<int>(i);
    if (head[i] == "sim_time_s") c_time = static_cast<int>(i);   // a demlab results folder
    if (head[i] == "chunks") c_chunks = static_cast<int>(i);
    if (head[i] == "converged") c_conv = static_cast<int>(i);   // a demlab results folder: the hold came to rest
    if (head[i] == "first_chunk_mm") c_first = static_cast<int>(i);
    if (head[i] == "first_chunk_s") c_window = static_cast<int>(i);
  }
  if (c_hold >= 0) c_time = -1;   // hold times as given win over the clock
  if (c_load < 0 || c_s < 0)
    throw InputError(path.string() + ":1: the header needs columns load_kPa and settlement_mm (and optionally sigma_mm); found '" + line + "'");
  Curve c;
  std::vector<double> time_s;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split_csv(line);
    const std::string where = path.string() + ":" + std::to_string(lineno);
    const int need = std::max({c_load, c_s, c_sig, c_hold, c_time, c_chunks, c_conv, c_first, c_window});
    if (static_cast<int>(cells.size()) <= need)
      throw InputError(where + ": " + std::to_string(cells.size()) + " columns, the header has " + std::to_string(head.size()));
    const double p = cell_number(cells[c_load], where + " load_kPa");
    if (!(p > 0)) throw InputError(where + ": load_kPa = " + cells[c_load] + " must be > 0");
    if (!c.load_kPa.empty() && !(p > c.load_kPa.back()))
      throw InputError(where + ": load_kPa = " + cells[c_load] + " does not increase (previous " + std::to_string(c.load_kPa.back()) + ")");
    c.load_kPa.push_back(p);
    c.settlement_mm.push_back(cell_number(cells[c_s], where + " settlement_mm"));
    if (c_sig >= 0 && observed) {
      const double sg = cell_number(cells[c_sig], where + " sigma_mm");
      if (!(sg >= 0)) throw InputError(where + ": sigma_mm = " + cells[c_sig] + " must be >= 0");
      c.sigma_mm.push_back(sg);
    }
    if (c_conv >= 0) {
      const std::string& v = cells[c_conv];
      if (v != "0" && v != "1") throw InputError(where + ": converged = '" + v + "' must be 0 or 1");
      c.at_rest.push_back(v == "1");
    }
    if (c_first >= 0) c.first_chunk_mm.push_back(cell_number(cells[c_first], where + " first_chunk_mm"));
    if (c_window >= 0) {
      const double w = cell_number(cells[c_window], where + " first_chunk_s");
      if (!(w > 0)) throw InputError(where + ": first_chunk_s = " + cells[c_window] + " must be > 0");
      if (c.first_chunk_s > 0 && std::fabs(w - c.first_chunk_s) > 1e-9 * c.first_chunk_s)
        throw InputError(where + ": first_chunk_s = " + cells[c_window] + " differs from the rows above (one window for every step)");
      c.first_chunk_s = w;
    }
    if (c_hold >= 0) {
      const double h = cell_number(cells[c_hold], where + " hold_s");
      // the zero's hold is never compared, so it may be anything finite
      if (c.load_kPa.size() > 1 && !(h > 0)) throw InputError(where + ": hold_s = " + cells[c_hold] + " must be > 0");
      c.hold_s.push_back(h);
    }
    if (c_time >= 0) {
      const double t = cell_number(cells[c_time], where + " sim_time_s");
      if (!time_s.empty() && !(t > time_s.back()))
        throw InputError(where + ": sim_time_s = " + cells[c_time] + " does not increase (previous " + std::to_string(time_s.back()) + ")");
      time_s.push_back(t);
      if (c_chunks >= 0 && time_s.size() > 1) {
        const double n = cell_number(cells[c_chunks], where + " chunks");
        if (n >= 1) {
          const double res = (t - time_s[time_s.size() - 2]) / n;
          c.hold_resolution_s = c.hold_resolution_s > 0 ? std::min(c.hold_resolution_s, res) : res;
        }
      }
    }
  }
  if (!time_s.empty()) {
    c.hold_s.assign(time_s.size(), 0.0);
    c.hold_s[0] = time_s[0];
    for (std::size_t k = 1; k < time_s.size(); ++k) c.hold_s[k] = time_s[k] - time_s[k - 1];
  }
  // a demlab results folder's first_chunk_mm is over its hold chunk; any other needs its window
  if (c_first >= 0 && c_window < 0) {
    if (c.hold_resolution_s > 0) c.first_chunk_s = c.hold_resolution_s;
    else throw InputError(path.string() + ":1: column first_chunk_mm needs first_chunk_s (the window it was taken over, s) or a run's sim_time_s and chunks");
  }
  if (c.load_kPa.size() < (observed ? 2u : 1u))
    throw InputError(path.string() + ": " + std::to_string(c.load_kPa.size()) + " load steps; at least " + (observed ? "2" : "1") + " are needed");
  return c;
}

// The base window of the course-share rows: the first window when one is given, else the median time
// of the steps' first readings.
void set_course_base(Curve& c) {
  if (c.first_chunk_s > 0) {
    c.course_base_s = c.first_chunk_s;
    return;
  }
  std::vector<double> first;
  for (const HoldCourse& h : c.course)
    if (!h.time_s.empty()) first.push_back(h.time_s.front());
  if (first.empty()) return;
  std::nth_element(first.begin(), first.begin() + static_cast<long>(first.size() / 2), first.end());
  c.course_base_s = first[first.size() / 2];
}

// hold_course.csv of an observation folder: columns load_kPa, time_s, drop_mm (any order, others
// ignored), one row per reading; load_kPa names the step (a load of load_settlement.csv), time_s the
// time since the step began (> 0, increasing within a step), drop_mm how far the footing has gone
// down since then.
void read_course_csv(const fs::path& path, Curve& c) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": cannot be read");
  std::string line;
  if (!std::getline(in, line)) throw InputError(path.string() + ": empty file");
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
  const auto head = split_csv(line);
  int c_load = -1, c_t = -1, c_d = -1;
  for (std::size_t i = 0; i < head.size(); ++i) {
    if (head[i] == "load_kPa") c_load = static_cast<int>(i);
    if (head[i] == "time_s") c_t = static_cast<int>(i);
    if (head[i] == "drop_mm") c_d = static_cast<int>(i);
  }
  if (c_load < 0 || c_t < 0 || c_d < 0)
    throw InputError(path.string() + ":1: the header needs columns load_kPa, time_s and drop_mm; found '" + line + "'");
  c.course.assign(c.load_kPa.size(), HoldCourse{});
  int lineno = 1;
  std::size_t readings = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split_csv(line);
    const std::string where = path.string() + ":" + std::to_string(lineno);
    if (static_cast<int>(cells.size()) <= std::max({c_load, c_t, c_d}))
      throw InputError(where + ": " + std::to_string(cells.size()) + " columns, the header has " + std::to_string(head.size()));
    const double p = cell_number(cells[c_load], where + " load_kPa");
    const double t = cell_number(cells[c_t], where + " time_s");
    const double d = cell_number(cells[c_d], where + " drop_mm");
    const auto it = std::find_if(c.load_kPa.begin(), c.load_kPa.end(), [&](double q) { return std::fabs(q - p) <= 1e-3; });
    if (it == c.load_kPa.end())
      throw InputError(where + ": load_kPa = " + cells[c_load] + " is not a load step of load_settlement.csv");
    HoldCourse& h = c.course[static_cast<std::size_t>(it - c.load_kPa.begin())];
    if (!(t > 0)) throw InputError(where + ": time_s = " + cells[c_t] + " must be > 0 (the time since the step began)");
    if (!h.time_s.empty() && !(t > h.time_s.back()))
      throw InputError(where + ": time_s = " + cells[c_t] + " does not increase within the step at " + cells[c_load] + " kPa (previous " +
                       std::to_string(h.time_s.back()) + ")");
    h.time_s.push_back(t);
    h.drop_mm.push_back(d);
    ++readings;
  }
  if (readings == 0) throw InputError(path.string() + ": no readings");
  set_course_base(c);
}

// A demlab results folder's hold courses: results.h5's /hold_course (index = the step, as the rows of
// its load_settlement.csv; time_s, drop_mm). Nothing when the file or the table is absent (a run of an
// older demlab).
void read_course_h5(const fs::path& path, Curve& c) {
  if (!fs::exists(path)) return;
  const h5::Reader h5(path.string());
  if (!h5.exists("/hold_course/index")) return;
  const h5::Array idx = h5.read("/hold_course/index"), t = h5.read("/hold_course/time_s"), d = h5.read("/hold_course/drop_mm");
  if (t.values.size() != idx.values.size() || d.values.size() != idx.values.size())
    throw InputError(path.string() + ": /hold_course: its columns index, time_s and drop_mm differ in length");
  c.course.assign(c.load_kPa.size(), HoldCourse{});
  for (std::size_t r = 0; r < idx.values.size(); ++r) {
    const double k = idx.values[r];
    if (!(k >= 0) || k >= static_cast<double>(c.load_kPa.size()) || k != std::floor(k))
      throw InputError(path.string() + ": /hold_course/index row " + std::to_string(r) + " = " + std::to_string(k) + " is not a step of load_settlement.csv (" +
                       std::to_string(c.load_kPa.size()) + " steps)");
    HoldCourse& h = c.course[static_cast<std::size_t>(k)];
    if (!(t.values[r] > 0))
      throw InputError(path.string() + ": /hold_course/time_s row " + std::to_string(r) + " = " + std::to_string(t.values[r]) +
                       " must be > 0 (the time since the step began)");
    if (!h.time_s.empty() && !(t.values[r] > h.time_s.back()))
      throw InputError(path.string() + ": /hold_course/time_s row " + std::to_string(r) + " does not increase within step " + std::to_string(static_cast<long>(k)));
    h.time_s.push_back(t.values[r]);
    h.drop_mm.push_back(d.values[r]);
  }
  set_course_base(c);
}

FailureInterval failure_of_summary(const JsonValue& j) {
  FailureInterval f;
  if (!j.bool_or("complete", false)) return f;
  f.known = true;
  f.detected = j.bool_or("failure.detected", false);
  f.min_kPa = j.number_or("failure.load_before_kPa", 0);
  f.max_kPa = j.number_or("failure.load_after_kPa", 0);
  return f;
}

}  // namespace

double course_share_at(const HoldCourse& h, double t_s) {
  if (h.time_s.empty() || h.time_s.size() != h.drop_mm.size()) return std::nan("");
  const double total = h.drop_mm.back();
  if (!(total > 0)) return std::nan("");
  if (t_s >= h.time_s.back()) return 1.0;
  if (t_s <= 0) return 0.0;
  const auto it = std::upper_bound(h.time_s.begin(), h.time_s.end(), t_s);
  const std::size_t b = static_cast<std::size_t>(it - h.time_s.begin());
  const double t0 = b ? h.time_s[b - 1] : 0.0, d0 = b ? h.drop_mm[b - 1] : 0.0;
  const double d = d0 + (t_s - t0) / (h.time_s[b] - t0) * (h.drop_mm[b] - d0);
  return d / total;
}

double course_spread_of(const HoldCourse& h, double grid_s) {
  if (!(grid_s > 0) || h.time_s.empty() || h.time_s.size() != h.drop_mm.size() || !(h.drop_mm.back() > 0)) return std::nan("");
  // the time the course, read at the grid's points, first reaches share q (it is 1 from the last reading on)
  const auto time_to = [&](double q) {
    double before = 0;
    for (long k = 1;; ++k) {
      const double s = course_share_at(h, static_cast<double>(k) * grid_s);
      if (s >= q) return (static_cast<double>(k - 1) + (q - before) / (s - before)) * grid_s;
      before = s;
    }
  };
  return time_to(0.75) / time_to(0.25);
}

Observations read_observations(const std::string& dir) {
  Observations o;
  o.path = dir;
  if (!fs::is_directory(dir)) throw InputError(dir + ": not a folder (--observed needs a folder with load_settlement.csv)");
  o.curve = read_curve(fs::path(dir) / "load_settlement.csv", true);
  const fs::path fj = fs::path(dir) / "failure.json", sj = fs::path(dir) / "summary.json";
  if (fs::exists(fj)) {
    o.source = "observations";
    const JsonValue j = read_json_file(fj.string());
    if (j.string_or("failure", "") == "none") {
      o.failure.known = true;
      o.failure.detected = false;
      o.failure.max_kPa = j.number_or("max_load_kPa", o.curve.load_kPa.back());
    } else {
      const JsonValue* a = j.find("failure_kPa_min");
      const JsonValue* b = j.find("failure_kPa_max");
      if (!a || !b || !a->is_number() || !b->is_number())
        throw InputError(fj.string() + ": needs numbers failure_kPa_min and failure_kPa_max (or \"failure\": \"none\")");
      if (!(a->number > 0) || !(b->number >= a->number))
        throw InputError(fj.string() + ": failure_kPa_min = " + std::to_string(a->number) + ", failure_kPa_max = " +
                         std::to_string(b->number) + ": need 0 < min <= max");
      o.failure = {true, true, a->number, b->number};
    }
  } else if (fs::exists(sj)) {
    o.source = "demlab run";
    o.failure = failure_of_summary(read_json_file(sj.string()));
  } else {
    o.source = "observations";
  }
  if (const fs::path hc = fs::path(dir) / "hold_course.csv"; fs::exists(hc)) read_course_csv(hc, o.curve);
  else if (o.source == "demlab run") read_course_h5(fs::path(dir) / "results.h5", o.curve);
  if (const fs::path fh = fs::path(dir) / "fields.h5"; fs::exists(fh)) {
    o.chains = read_chain_statistics(fh.string());
    const bool strain = h5::Reader(fh.string()).exists("/strain");
    if (strain) o.fields = read_strain_fields(fh.string());
    o.images = read_photoelastic_images(fh.string());
    if (!strain && !o.chains && o.images.empty())
      throw InputError(fh.string() + ": none of /strain (strain fields), /photoelastic (photoelastic images) and /chains (chain statistics)");
    // every field at a load step of the observations (the model is compared at its own load steps)
    const auto is_step = [&](double p) {
      return std::any_of(o.curve.load_kPa.begin(), o.curve.load_kPa.end(), [&](double q) { return std::fabs(q - p) <= 1e-3; });
    };
    for (const auto& fl : o.fields)
      if (!is_step(fl->load_kPa))
        throw InputError(fh.string() + ": /strain/" + fl->name + ": load_kPa = " + std::to_string(fl->load_kPa) +
                         " is not a load step of load_settlement.csv");
    for (const auto& im : o.images)
      if (!is_step(im->load_kPa))
        throw InputError(fh.string() + ": /photoelastic/" + im->name + ": load_kPa = " + std::to_string(im->load_kPa) +
                         " is not a load step of load_settlement.csv");
    if (o.chains)
      for (double p : o.chains->load_kPa)
        if (!is_step(p)) throw InputError(fh.string() + ": /chains/load_kPa: " + std::to_string(p) + " is not a load step of load_settlement.csv");
  }
  const fs::path csv = fs::path(dir) / "load_settlement.csv";
  for (std::size_t k : plunge_steps(o.curve)) {
    char b[400];
    std::snprintf(b, sizeof b,
                  "%s: the row at %.4g kPa (data row %zu) settles %.3g mm in one step, a plunge; with no column `converged` it is "
                  "compared as a settlement at rest. If the footing failed there, mark it converged = 0 (or leave it out) and give "
                  "the failure interval in failure.json",
                  csv.string().c_str(), o.curve.load_kPa[k], k + 1, o.curve.settlement_mm[k] - o.curve.settlement_mm[k - 1]);
    o.warnings.push_back(b);
  }
  return o;
}

std::vector<std::size_t> plunge_steps(const Curve& c) {
  std::vector<std::size_t> out;
  const std::size_t n = c.load_kPa.size();
  if (!c.at_rest.empty() || n < 3) return out;
  std::vector<double> inc;
  for (std::size_t k = 1; k < n; ++k) inc.push_back(c.settlement_mm[k] - c.settlement_mm[k - 1]);
  std::vector<double> sorted = inc;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double limit = std::max(1.0, 10.0 * median);
  for (std::size_t k = 1; k < n; ++k)
    if (inc[k - 1] > limit) out.push_back(k);
  return out;
}

RunResult read_run(const std::string& dir) {
  RunResult r;
  r.dir = dir;
  r.curve = read_curve(fs::path(dir) / "load_settlement.csv", false);
  const JsonValue j = read_json_file((fs::path(dir) / "summary.json").string());
  if (!j.bool_or("complete", false)) throw InputError(dir + "/summary.json: the run is not complete");
  // a response library keeps a run's courses as hold_course.csv (gap/library/store.hpp), a results
  // folder in results.h5
  if (const fs::path hc = fs::path(dir) / "hold_course.csv"; fs::exists(hc)) read_course_csv(hc, r.curve);
  else read_course_h5(fs::path(dir) / "results.h5", r.curve);
  r.failure = failure_of_summary(j);
  r.last_load_kPa = j.number_or("last_load_kPa", r.curve.load_kPa.back());
  r.wall_time_s = j.number_or("wall_time_s", 0);
  return r;
}

std::string missing_run_columns(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "load_settlement.csv");
  std::string line;
  if (!in || !std::getline(in, line)) return "load_settlement.csv";
  const auto head = split_csv(line);
  std::string missing;
  for (const char* c : {"load_kPa", "settlement_mm", "converged", "chunks", "sim_time_s", "first_chunk_mm"})
    if (std::find(head.begin(), head.end(), c) == head.end()) missing += (missing.empty() ? "" : ",") + std::string(c);
  return missing;
}

Holdout parse_holdout(const std::string& spec) {
  Holdout h;
  if (spec.empty()) return h;
  h.last_fraction = 0;
  h.observables.clear();
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "none") continue;
    // the number after '=', the whole of it (a typo is an error, not a zero)
    const auto value = [&](std::size_t skip) {
      const char* b = item.c_str() + skip;
      char* e = nullptr;
      const double v = std::strtod(b, &e);
      return e != b && *e == '\0' ? v : std::nan("");
    };
    if (item.rfind("last=", 0) == 0) {
      h.last_fraction = value(5);
      if (!(h.last_fraction >= 0 && h.last_fraction < 1)) throw InputError("--holdout " + spec + ": last=F needs a number 0 <= F < 1");
    } else if (item.rfind("above=", 0) == 0) {
      h.above_kPa = value(6);
      if (!(h.above_kPa > 0)) throw InputError("--holdout " + spec + ": above=P needs a number P > 0 kPa");
    } else if (item == "settlement" || item == "hold_time" || item == "early_share" || item == "course_share" || item == "course_spread" || item == "failure_load" ||
               item == "shear_strain" || item == "g2_share" || item == "chain_statistic") {
      h.observables.push_back(item);
    } else {
      throw InputError("--holdout " + spec + ": unknown item '" + item + "'; use last=F, above=P, settlement, hold_time, early_share, course_share, course_spread, failure_load, shear_strain, g2_share, chain_statistic or none");
    }
  }
  return h;
}

std::vector<Feature> make_features(const Observations& obs, const Holdout& h) {
  const Curve& c = obs.curve;
  const std::size_t n = c.load_kPa.size();
  const double p_fail = obs.failure.detected ? obs.failure.min_kPa : c.load_kPa.back();
  const auto stage_of = [&](double p) {
    if (obs.failure.detected && p > p_fail + 1e-9) return "failure";
    return p <= 0.5 * p_fail ? "elastic" : "approach";
  };
  // the steps compared: every step after the zero whose hold came to rest (a demlab results folder
  // marks the others converged = 0: the collapse that ended the test, stopped by its settlement limit)
  std::vector<std::size_t> steps;
  for (std::size_t k = 1; k < n; ++k)
    if (c.at_rest.empty() || c.at_rest[k]) steps.push_back(k);
  const std::size_t m = steps.size();
  const std::size_t n_out = static_cast<std::size_t>(std::ceil(h.last_fraction * static_cast<double>(m) - 1e-9));
  const auto held = [&](const std::string& observable) {
    return std::find(h.observables.begin(), h.observables.end(), observable) != h.observables.end();
  };
  // step i of `steps` is in the held-out part by position or load (before naming an observable)
  const auto held_by_place = [&](std::size_t i) {
    return i + n_out >= m || (h.above_kPa > 0 && c.load_kPa[steps[i]] > h.above_kPa);
  };
  std::vector<Feature> f;
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t k = steps[i];
    Feature x;
    x.observable = "settlement";
    x.load_kPa = c.load_kPa[k];
    x.stage = stage_of(x.load_kPa);
    x.held_out = held_by_place(i) || held("settlement");
    x.observed = c.settlement_mm[k] - c.settlement_mm[0];
    x.sigma_obs = c.sigma_mm.empty() ? 0.0 : std::hypot(c.sigma_mm[k], c.sigma_mm[0]);
    f.push_back(x);
  }
  // A per-step observable as rows: one for the fitted steps and one for the held-out steps, each over
  // the steps up to the observed failure where `value` is finite (at least 3): their interquartile mean,
  // with its standard error as the observation's own sampling error (holds scatter from step to step, a
  // liquid-filled bed's from 7 to 30 chunks within one run, so the mean of a few is known only so well)
  const auto step_group_rows = [&](const std::string& name, double window_s, const std::function<double(std::size_t)>& value) {
    constexpr std::size_t kMinGroup = 3;
    for (const bool out : {false, true}) {
      std::vector<double> v, loads;
      int elastic = 0;
      for (std::size_t i = 0; i < m; ++i) {
        const Feature& s = f[i];   // the settlement row of steps[i]
        if ((held_by_place(i) || held(name)) != out || s.stage == "failure") continue;
        const double y = value(steps[i]);
        if (!std::isfinite(y)) continue;
        v.push_back(y);
        loads.push_back(s.load_kPa);
        elastic += s.stage == "elastic";
      }
      if (v.size() < kMinGroup) continue;   // too few steps for a robust mean
      Feature x;
      x.observable = name;
      x.load_from_kPa = loads.front();
      x.load_kPa = loads.back();
      x.step_loads_kPa = loads;
      x.step_values = v;
      x.window_s = window_s;
      x.stage = 2 * elastic >= static_cast<int>(v.size()) ? "elastic" : "approach";   // where most of its steps are
      x.held_out = out;
      x.observed = interquartile_mean(v);
      x.sigma_obs = interquartile_mean_se(v);
      f.push_back(x);
    }
  };
  // hold times (a hold after the observed failure is a collapse, ended by the stop rule, not by rest)
  if (!c.hold_s.empty()) step_group_rows("hold_time", 0.0, [&](std::size_t k) { return c.hold_s[k]; });
  // A step's settlement stands out of the measurement noise when it is at least the settlement rows'
  // noise floor and twice the increment's sigma; below that a share of it is noise
  const auto stands_out = [&](std::size_t k, double drop_mm) {
    constexpr double kMinIncrement_mm = 0.02;   // the settlement rows' noise floor
    const double sig = c.sigma_mm.empty() ? 0.0 : std::hypot(c.sigma_mm[k], c.sigma_mm[k - 1]);
    return drop_mm >= std::max(kMinIncrement_mm, 2.0 * sig);
  };
  // early shares, over the steps whose increment stands out
  if (c.first_chunk_mm.size() == n) {
    step_group_rows("early_share", c.first_chunk_s, [&](std::size_t k) {
      const double inc = c.settlement_mm[k] - c.settlement_mm[k - 1];
      return stands_out(k, inc) ? c.first_chunk_mm[k] / inc : std::nan("");
    });
  }
  // course shares at 2, 4 and 8 base windows, over the steps whose final drop stands out
  if (c.course.size() == n && c.course_base_s > 0) {
    for (const double m_w : {2.0, 4.0, 8.0}) {
      const double t = m_w * c.course_base_s;
      step_group_rows("course_share", t, [&](std::size_t k) {
        const HoldCourse& hc = c.course[k];
        return !hc.drop_mm.empty() && stands_out(k, hc.drop_mm.back()) ? course_share_at(hc, t) : std::nan("");
      });
    }
    // and the courses' spread, read on the grid of the base window
    step_group_rows("course_spread", c.course_base_s, [&](std::size_t k) {
      const HoldCourse& hc = c.course[k];
      return !hc.drop_mm.empty() && stands_out(k, hc.drop_mm.back()) ? course_spread_of(hc, c.course_base_s) : std::nan("");
    });
  }
  // field observations: a row per region with at least 3 observed cells; held out with the steps at
  // or above the first held-out step's load
  double first_out = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < m; ++i)
    if (held_by_place(i)) first_out = std::min(first_out, c.load_kPa[steps[i]]);
  // a region's row of a field or an image, held out with the steps at or above the first held-out one
  const auto region_row = [&](const char* observable, const Region& r, double load_kPa, double observed, double sigma_obs) {
    Feature x;
    x.observable = observable;
    x.region = r.name;
    x.load_kPa = load_kPa;
    x.stage = stage_of(load_kPa);
    x.held_out = held(observable) || load_kPa >= first_out - 1e-9 || (h.above_kPa > 0 && load_kPa > h.above_kPa);
    x.observed = observed;
    x.sigma_obs = sigma_obs;
    return x;
  };
  for (const auto& field : obs.fields)
    for (const Region& r : regions()) {
      int cells = 0;
      const double mean = region_mean(field->strain, *field, r, nullptr, &cells);
      if (cells < 3) continue;
      f.push_back(region_row("shear_strain", r, field->load_kPa, mean, region_sigma(*field, r)));
      f.back().field = field;
    }
  for (const auto& image : obs.images)
    for (const Region& r : regions()) {
      int pixels = 0;
      const double share = g2_share(image->g2, *image, r, nullptr, &pixels);
      if (pixels < 3) continue;
      f.push_back(region_row("g2_share", r, image->load_kPa, share, image->sigma_share));
      f.back().image = image;
    }
  if (obs.chains) {
    const ChainStatistics& cs = *obs.chains;
    for (std::size_t n = 0; n < cs.names.size(); ++n)
      for (std::size_t k = 0; k < cs.load_kPa.size(); ++k) {
        if (!std::isfinite(cs.values[n][k])) continue;
        Feature x;
        x.observable = "chain_statistic";
        x.statistic = cs.names[n];
        x.load_kPa = cs.load_kPa[k];
        x.stage = stage_of(x.load_kPa);
        x.held_out = held("chain_statistic") || x.load_kPa >= first_out - 1e-9 || (h.above_kPa > 0 && x.load_kPa > h.above_kPa);
        x.observed = cs.values[n][k];
        x.sigma_obs = cs.sigma[n].empty() ? 0.0 : cs.sigma[n][k];
        f.push_back(x);
      }
  }
  if (obs.failure.known) {
    Feature x;
    x.observable = "failure_load";
    x.stage = "failure";
    if (obs.failure.detected) {
      x.observed = 0.5 * (obs.failure.min_kPa + obs.failure.max_kPa);
      x.sigma_obs = (obs.failure.max_kPa - obs.failure.min_kPa) / std::sqrt(12.0);
    } else {
      x.observed = std::max(obs.failure.max_kPa, c.load_kPa.back());   // censored: it held this much
    }
    x.load_kPa = x.observed;
    x.held_out = held("failure_load") || (h.above_kPa > 0 && x.observed > h.above_kPa);
    f.push_back(x);
  }
  return f;
}

namespace {
double settlement_at(const Curve& c, double p) {
  const auto& L = c.load_kPa;
  if (p <= L.front()) return c.settlement_mm.front();
  if (p >= L.back()) return c.settlement_mm.back();
  const auto it = std::upper_bound(L.begin(), L.end(), p);
  const std::size_t b = static_cast<std::size_t>(it - L.begin()), a = b - 1;
  const double t = (p - L[a]) / (L[b] - L[a]);
  return c.settlement_mm[a] + t * (c.settlement_mm[b] - c.settlement_mm[a]);
}

// The curve through the steps whose hold came to rest (the zero's always counts): a run's collapse,
// where the stop rule fired, is no settlement at rest, so a load beyond a run's failure is compared
// with its last settlement at rest, as the observation's own collapse is not compared at all. The
// failure load is the failure-load row's. Unchanged when at_rest is not given.
Curve at_rest_curve(const Curve& c) {
  if (c.at_rest.size() != c.load_kPa.size()) return c;
  Curve r;
  for (std::size_t k = 0; k < c.load_kPa.size(); ++k)
    if (k == 0 || c.at_rest[k]) {
      r.load_kPa.push_back(c.load_kPa[k]);
      r.settlement_mm.push_back(c.settlement_mm[k]);
    }
  return r;
}
}  // namespace

double interquartile_mean(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  if (n <= 3) return v[n / 2];
  // the middle half: drop the lowest and highest quarter (rounded down)
  const std::size_t cut = n / 4;
  double s = 0;
  for (std::size_t k = cut; k < n - cut; ++k) s += v[k];
  return s / static_cast<double>(n - 2 * cut);
}

double interquartile_mean_se(std::vector<double> v) {
  const std::size_t n = v.size();
  if (n < 2) return 0.0;
  std::sort(v.begin(), v.end());
  const auto sd = [](const std::vector<double>& x) {
    double m = 0, q = 0;
    for (double e : x) m += e;
    m /= static_cast<double>(x.size());
    for (double e : x) q += (e - m) * (e - m);
    return std::sqrt(q / static_cast<double>(x.size() - 1));
  };
  const double root_n = std::sqrt(static_cast<double>(n));
  if (n <= 3) return 1.2533 * sd(v) / root_n;   // the median's: sqrt(pi/2) s / sqrt(n)
  // Tukey-McLaughlin: the winsorized standard deviation over (1 - 2 g) sqrt(n), g the fraction trimmed each side
  const std::size_t cut = n / 4;
  for (std::size_t k = 0; k < cut; ++k) v[k] = v[cut], v[n - 1 - k] = v[n - 1 - cut];
  const double kept = static_cast<double>(n - 2 * cut) / static_cast<double>(n);
  return sd(v) / (kept * root_n);
}

namespace {
// The interquartile mean of a run's per-step value (`share`, a share or a spread, of a step index: NaN
// where it has none) at the row's step loads; its last 3 steps with a value when it failed before them;
// 0 when it has none.
double mean_over_steps(const Feature& row, const Curve& c, const std::function<double(std::size_t)>& share) {
  std::vector<double> v;
  for (double p : row.step_loads_kPa) {
    const double tol = 1e-6 * std::max(1.0, p);
    const auto it = std::lower_bound(c.load_kPa.begin(), c.load_kPa.end(), p - tol);
    if (it == c.load_kPa.end() || *it > p + tol || it == c.load_kPa.begin()) continue;
    const double x = share(static_cast<std::size_t>(it - c.load_kPa.begin()));
    if (std::isfinite(x)) v.push_back(x);
  }
  if (v.empty())   // failed before the row's loads: its last 3 steps with a share
    for (std::size_t t = c.load_kPa.size() - 1; t >= 1 && v.size() < 3; --t)
      if (const double x = share(t); std::isfinite(x)) v.push_back(x);
  return v.empty() ? 0.0 : interquartile_mean(v);
}

// The run's early share at the row's step loads: each step's first-chunk drop over its increment, for
// the steps that came to rest with a positive increment; its last 3 such steps when it failed before
// the row's loads; 0 when it has none (it never came to rest after settling).
double early_share(const Feature& row, const RunResult& run) {
  const Curve& c = run.curve;
  const std::string who = run.dir.empty() ? std::string("compared") : run.dir;
  if (c.first_chunk_mm.size() != c.load_kPa.size() || c.load_kPa.size() < 2)
    throw InputError("the observations give first-window drops (first_chunk_mm) but the run " + who + " has none");
  // The run's drop is over its own hold chunk, the only one in its load_settlement.csv. A candidate that
  // shortens the time step (stiffness above the base) shortens the chunk too: its share is then over
  // a shorter window than the observation's, which lowers it where the settlement is still under way
  // (an approximation, accepted down to half the window: 3 E gives 0.58 of it). Beyond a factor of
  // 2 either way the two are not the same observable.
  if (row.window_s > 0 && !(c.first_chunk_s >= 0.5 * row.window_s && c.first_chunk_s <= 2.0 * row.window_s))
    throw InputError("the observations' first-window drops are over " + std::to_string(row.window_s) + " s, the run " + who +
                     "'s over its hold chunk of " + std::to_string(c.first_chunk_s) + " s; give first_chunk_mm over the model's chunk ([hold] chunk_steps x [time] step)");
  return mean_over_steps(row, c, [&](std::size_t s) {
    const double inc = c.settlement_mm[s] - c.settlement_mm[s - 1];
    const bool rest = c.at_rest.size() != c.load_kPa.size() || c.at_rest[s];
    return rest && inc > 0 ? c.first_chunk_mm[s] / inc : std::nan("");
  });
}

// The run's course share at the row's time and step loads: course_share_at of each step's course, for
// the steps that came to rest with a positive final drop; its last 3 such steps when it failed before
// the row's loads; 0 when it has none (it never came to rest after settling).
// course spread: course_spread_of on the row's grid, over the same steps.
double course_statistic(const Feature& row, const RunResult& run) {
  const Curve& c = run.curve;
  if (c.course.size() != c.load_kPa.size() || c.load_kPa.size() < 2)
    throw InputError("the observations give hold courses (hold_course.csv) but the run " + (run.dir.empty() ? std::string("compared") : run.dir) +
                     " has none (its results.h5 lacks /hold_course)");
  const bool spread = row.observable == "course_spread";
  return mean_over_steps(row, c, [&](std::size_t s) {
    const bool rest = c.at_rest.size() != c.load_kPa.size() || c.at_rest[s];
    if (!rest) return std::nan("");
    return spread ? course_spread_of(c.course[s], row.window_s) : course_share_at(c.course[s], row.window_s);
  });
}
}  // namespace

Eigen::VectorXd predict(const std::vector<Feature>& f, const RunResult& run, double first_load_kPa) {
  Eigen::VectorXd y(static_cast<Eigen::Index>(f.size()));
  std::map<const StrainField*, Eigen::MatrixXd> grids;
  std::map<const PhotoelasticImage*, Eigen::MatrixXd> g2s;
  const Curve rest = at_rest_curve(run.curve);
  const double zero = settlement_at(rest, first_load_kPa);
  const Curve& c = run.curve;
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k].observable == "settlement") {
      y[static_cast<Eigen::Index>(k)] = settlement_at(rest, f[k].load_kPa) - zero;
    } else if (f[k].observable == "hold_time") {
      if (c.hold_s.size() < 2)
        throw InputError("the observations give hold times (hold_s) but the run " + (run.dir.empty() ? std::string("compared") : run.dir) +
                         " has none (its load_settlement.csv lacks sim_time_s)");
      // the run's holds at the group's loads, without its failing step (a collapse, not a hold to rest)
      const std::size_t end = c.load_kPa.size() - (run.failure.detected && c.load_kPa.size() > 2 ? 1 : 0);
      std::vector<double> h;
      const double tol = 1e-6 * std::max(1.0, f[k].load_kPa);
      for (std::size_t s = 1; s < end; ++s)
        if (c.load_kPa[s] >= f[k].load_from_kPa - tol && c.load_kPa[s] <= f[k].load_kPa + tol) h.push_back(c.hold_s[s]);
      if (h.empty())   // the run failed (or stopped) before these loads: its last 3 holds
        for (std::size_t s = end > 4 ? end - 3 : 1; s < end; ++s) h.push_back(c.hold_s[s]);
      y[static_cast<Eigen::Index>(k)] = interquartile_mean(h);
    } else if (f[k].observable == "early_share") {
      y[static_cast<Eigen::Index>(k)] = early_share(f[k], run);
    } else if (f[k].observable == "course_share" || f[k].observable == "course_spread") {
      y[static_cast<Eigen::Index>(k)] = course_statistic(f[k], run);
    } else if (f[k].observable == "chain_statistic") {
      y[static_cast<Eigen::Index>(k)] = run_chain_statistic((fs::path(run.dir) / "results.h5").string(), f[k].load_kPa, f[k].statistic);
    } else if (f[k].observable == "g2_share") {
      // the run's synthetic image on the observation's pixels, once per image; the region's share of its
      // G² over the pixels where the observation's G² has a value
      const PhotoelasticImage& obs = *f[k].image;
      auto it = g2s.find(&obs);
      if (it == g2s.end()) it = g2s.emplace(&obs, run_g2_map((fs::path(run.dir) / "results.h5").string(), obs)).first;
      const Region* r = find_region(f[k].region);
      y[static_cast<Eigen::Index>(k)] = r ? g2_share(it->second, obs, *r, &obs.g2) : std::nan("");
    } else if (f[k].observable == "shear_strain") {
      // the run's field on the observation's cells, once per field; the region's mean over the cells
      // where both have a value
      const StrainField& obs = *f[k].field;
      auto it = grids.find(&obs);
      if (it == grids.end()) it = grids.emplace(&obs, run_strain_field((fs::path(run.dir) / "results.h5").string(), obs)).first;
      // Both sides over the same cells: where the run lacks a value (too few grains: a shallower bed's
      // bottom row), the observation's mean over the shared cells stands in for it, so the residual is
      // the shared cells' observed mean less the run's
      const Region* r = find_region(f[k].region);
      int shared = 0, observed_cells = 0;
      const double run_mean = r ? region_mean(it->second, obs, *r, &obs.strain, &shared) : std::nan("");
      const double obs_shared = r ? region_mean(obs.strain, obs, *r, &it->second) : std::nan("");
      if (r) region_mean(obs.strain, obs, *r, nullptr, &observed_cells);
      if (!std::isfinite(run_mean) || 2 * shared < observed_cells)
        throw InputError("the run " + run.dir + " has a strain value in " + std::to_string(shared) + " of the " + std::to_string(observed_cells) +
                         " observed cells of the region " + f[k].region + " of the field " + obs.name + " (" + obs.file +
                         "): too few grains there to compare (at least half are needed)");
      y[static_cast<Eigen::Index>(k)] = run_mean + (f[k].observed - obs_shared);
    } else {
      y[static_cast<Eigen::Index>(k)] =
          run.failure.detected ? 0.5 * (run.failure.min_kPa + run.failure.max_kPa) : run.last_load_kPa;
    }
  }
  return y;
}

void censor_at(Eigen::VectorXd& y, const std::vector<Feature>& f, const RunResult& run, double cap_kPa) {
  if (!(cap_kPa > 0)) return;
  const double tol = 1e-9 * cap_kPa;
  if (run.failure.detected && run.failure.max_kPa <= cap_kPa + tol) return;   // seen below the cap
  double last = -std::numeric_limits<double>::infinity();
  for (double p : run.curve.load_kPa)
    if (p <= cap_kPa + tol) last = std::max(last, p);
  if (!std::isfinite(last)) return;
  for (std::size_t k = 0; k < f.size(); ++k)
    if (f[k].observable == "failure_load") y[static_cast<Eigen::Index>(k)] = std::min(y[static_cast<Eigen::Index>(k)], last);
}

}  // namespace demlab::gap
