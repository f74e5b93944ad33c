#include "library/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "util/files.hpp"

namespace demlab::gap::library {

namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return o;
}

std::string num(double v, const char* fmt = "%.4g") {
  char b[48];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

// a line chart of (x, y) series in a w x h box, with its axes' ranges written at the corners
struct Series {
  std::vector<double> x, y;
  std::string colour, label;
  bool dots = false;
};

std::string chart(const std::vector<Series>& s, const std::string& xlabel, const std::string& ylabel, double mark_lo = NAN, double mark_hi = NAN) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& k : s)
    for (std::size_t i = 0; i < k.x.size(); ++i)
      if (std::isfinite(k.y[i])) x0 = std::min(x0, k.x[i]), x1 = std::max(x1, k.x[i]), y0 = std::min(y0, k.y[i]), y1 = std::max(y1, k.y[i]);
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!(y1 > y0)) y1 = y0 + 1;
  const double w = 420, h = 220, m = 40;
  const auto X = [&](double v) { return m + (v - x0) / (x1 - x0) * (w - 2 * m); };
  const auto Y = [&](double v) { return h - m - (v - y0) / (y1 - y0) * (h - 2 * m); };
  std::ostringstream o;
  o << "<svg width='" << w << "' height='" << h << "' viewBox='0 0 " << w << " " << h << "'>";
  o << "<rect x='" << m << "' y='" << m << "' width='" << w - 2 * m << "' height='" << h - 2 * m << "' fill='none' stroke='#999'/>";
  if (std::isfinite(mark_lo) && std::isfinite(mark_hi))
    o << "<rect x='" << X(mark_lo) << "' y='" << m << "' width='" << std::max(1.0, X(mark_hi) - X(mark_lo)) << "' height='" << h - 2 * m
      << "' fill='#fde9c9'/>";
  for (const auto& k : s) {
    if (k.dots) {
      for (std::size_t i = 0; i < k.x.size(); ++i)
        if (std::isfinite(k.y[i])) o << "<circle cx='" << X(k.x[i]) << "' cy='" << Y(k.y[i]) << "' r='2.5' fill='" << k.colour << "'/>";
    } else {
      o << "<polyline fill='none' stroke='" << k.colour << "' stroke-width='1.5' points='";
      for (std::size_t i = 0; i < k.x.size(); ++i)
        if (std::isfinite(k.y[i])) o << X(k.x[i]) << "," << Y(k.y[i]) << " ";
      o << "'/>";
    }
  }
  o << "<text x='" << m << "' y='" << h - 8 << "' font-size='11'>" << num(x0) << "</text>";
  o << "<text x='" << w - m << "' y='" << h - 8 << "' font-size='11' text-anchor='end'>" << num(x1) << "</text>";
  o << "<text x='" << w / 2 << "' y='" << h - 8 << "' font-size='11' text-anchor='middle'>" << esc(xlabel) << "</text>";
  o << "<text x='4' y='" << m - 6 << "' font-size='11'>" << esc(ylabel) << " " << num(y0) << " to " << num(y1) << "</text>";
  double ly = m + 14;
  for (const auto& k : s)
    if (!k.label.empty()) {
      o << "<text x='" << w - m - 4 << "' y='" << ly << "' font-size='11' text-anchor='end' fill='" << k.colour << "'>" << esc(k.label) << "</text>";
      ly += 13;
    }
  o << "</svg>";
  return o.str();
}

}  // namespace

std::string library_report_html(const Library& lib, const Observations& obs, const Diagnosis& d) {
  const inference::Result& r = d.result;
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset='utf-8'><title>demlab gap: " << esc(obs.path) << "</title>"
    << "<style>body{font-family:sans-serif;max-width:960px;margin:1em auto}td,th{padding:2px 8px;text-align:right}"
       "th:first-child,td:first-child{text-align:left}.bar{background:#4a7ab5;height:10px;display:inline-block}</style></head><body>";
  h << "<h1>Gap diagnosis</h1><p>Observation <code>" << esc(obs.path) << "</code> against the library <code>" << esc(lib.dir.string()) << "</code> ("
    << lib.runs.size() << " runs, physics " << esc(lib.manifest.fingerprint) << "); " << d.features.size() << " rows, " << r.n_fit << " fitted, " << r.n_heldout
    << " held out; " << num(d.seconds, "%.2f") << " s, no DEM run.</p>";
  h << "<h2>Verdict: " << esc(r.verdict) << "</h2><p>" << esc(r.reason) << "</p>";
  h << "<p>Held-out gap (excess rms z): " << num(r.gap_before, "%.2f") << " at the baseline, " << num(r.gap_after, "%.2f") << " after.</p>";
  h << "<h2>Candidates</h2><table><tr><th>candidate</th><th>posterior</th><th></th><th>log10 evidence vs none</th><th>magnitude</th><th>90 % interval</th><th>p (rows)</th></tr>";
  h << "<tr><td>none</td><td>" << num(r.posterior_none, "%.3f") << "</td><td><span class='bar' style='width:" << 120 * r.posterior_none
    << "px'></span></td><td>0</td><td></td><td></td><td>" << num(r.p_all_none, "%.2g") << "</td></tr>";
  for (const auto& c : r.cands)
    h << "<tr><td>" << esc(c.name) << "</td><td>" << num(c.posterior, "%.3f") << "</td><td><span class='bar' style='width:" << 120 * c.posterior
      << "px'></span></td><td>" << num((c.log_evidence - r.log_evidence_none) / std::log(10.0), "%.2f") << "</td><td>" << num(c.best) << "</td><td>" << num(c.lo)
      << " – " << num(c.hi) << "</td><td>" << num(c.p_all, "%.2g") << (c.at_edge ? " (range end)" : "") << "</td></tr>";
  h << "</table>";
  // the settlement rows: observed, baseline, best candidate
  Series so{{}, {}, "#000", "observed", true}, sb{{}, {}, "#888", "baseline"}, sc{{}, {}, "#c0392b", r.cands.empty() ? "" : r.cands.front().name};
  std::size_t best = 0;
  for (std::size_t k = 0; k < d.candidates.size(); ++k)
    if (!r.cands.empty() && d.candidates[k].name == r.cands.front().name) best = k;
  for (std::size_t k = 0; k < d.features.size(); ++k)
    if (d.features[k].observable == "settlement") {
      so.x.push_back(d.features[k].load_kPa), so.y.push_back(d.features[k].observed);
      sb.x.push_back(d.features[k].load_kPa), sb.y.push_back(d.baseline.mean[static_cast<Eigen::Index>(k)]);
      if (!d.at_best.empty()) sc.x.push_back(d.features[k].load_kPa), sc.y.push_back(d.at_best[best].mean[static_cast<Eigen::Index>(k)]);
    }
  h << "<h2>Settlement</h2>" << chart({sb, sc, so}, "load [kPa]", "settlement [mm]");
  h << "<h2>Each candidate: likelihood and response over its magnitude</h2><p>The shaded band is the 90 % interval; the response is the "
       "emulator's seed mean, through the magnitudes the library ran.</p>";
  for (const auto& c : r.cands) {
    std::vector<double> rel;
    const double top = *std::max_element(c.loglik.begin(), c.loglik.end());
    for (double v : c.loglik) rel.push_back(std::exp(v - top));
    h << "<h3>" << esc(c.name) << "</h3>" << chart({{c.grid, rel, "#4a7ab5", ""}}, "magnitude", "relative likelihood", c.lo, c.hi);
    for (std::size_t k = 0; k < d.candidates.size(); ++k)
      if (d.candidates[k].name == c.name && !d.response_x[k].empty()) {
        Series nodes{d.nodes[k], {}, "#c0392b", "library magnitudes", true};
        for (double x : d.nodes[k]) {
          const auto it = std::lower_bound(d.response_x[k].begin(), d.response_x[k].end(), x - 1e-12);
          const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(it - d.response_x[k].begin()), d.response_x[k].size() - 1);
          nodes.y.push_back(d.response_y[k][i]);
        }
        h << chart({{d.response_x[k], d.response_y[k], "#2c7a4b", "emulator"}, nodes}, "magnitude", d.response_row, c.lo, c.hi);
      }
  }
  h << "</body></html>\n";
  return h.str();
}

void write_library_report(const std::filesystem::path& out, const Library& lib, const Observations& obs, const Diagnosis& d) {
  write_atomic(out / "report.html", library_report_html(lib, obs, d));
}

}  // namespace demlab::gap::library
