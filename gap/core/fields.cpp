#include "core/fields.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include <Eigen/Dense>

#include "core/photoelastic.hpp"
#include "h5/reader.hpp"
#include "h5/results_file.hpp"
#include "util/errors.hpp"

namespace demlab::gap {

namespace fs = std::filesystem;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();

// The spacing of sorted cell centres (0 for fewer than 2).
double spacing(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  return (v.back() - v.front()) / static_cast<double>(v.size() - 1);
}
}  // namespace

double even_spacing(const std::vector<double>& v) {
  const double h = spacing(v);
  for (std::size_t k = 1; k < v.size(); ++k)
    if (std::fabs(v[k] - v[k - 1] - h) > 1e-6 * std::max(1.0, std::fabs(h))) return 0;
  return h;
}

void read_field_grid(const h5::Reader& r, const std::string& top, const std::string& name, std::size_t min_points, FieldGrid& grid) {
  const std::string g = top + "/" + name;
  const auto where = [&](const std::string& what) { return r.path() + ": " + g + ": " + what; };
  grid.file = r.path();
  grid.name = name;
  grid.load_kPa = r.require_attr(g, "load_kPa");
  grid.foundation_width_mm = r.require_attr(g, "foundation_width_mm");
  if (!(grid.load_kPa > 0) || !std::isfinite(grid.load_kPa))
    throw InputError(where("load_kPa = " + std::to_string(grid.load_kPa) + ": needs a load > 0"));
  if (!(grid.foundation_width_mm > 0) || !std::isfinite(grid.foundation_width_mm))
    throw InputError(where("foundation_width_mm = " + std::to_string(grid.foundation_width_mm) + ": needs a width > 0"));
  const auto axis = [&](const std::string& ds) {
    const h5::Array a = r.read(g + "/" + ds);
    if (a.shape.size() != 1 || a.values.size() < min_points)
      throw InputError(where(ds + " must be a 1-D dataset of at least " + std::to_string(min_points) + " centre" + (min_points == 1 ? "" : "s")));
    for (std::size_t k = 0; k < a.values.size(); ++k)
      if (!std::isfinite(a.values[k]) || (k && !(a.values[k] > a.values[k - 1])))
        throw InputError(where(ds + " must be finite and increasing (element " + std::to_string(k) + ")"));
    return a.values;
  };
  grid.x_mm = axis("x_mm");
  grid.depth_mm = axis("depth_mm");
}

std::vector<std::shared_ptr<const StrainField>> read_strain_fields(const std::string& file) {
  const h5::Reader r(file);
  std::vector<std::shared_ptr<const StrainField>> out;
  const std::vector<std::string> names = r.members("/strain");
  if (names.empty()) throw InputError(file + ": no field observations (a group /strain with one group per field)");
  for (const auto& name : names) {
    const std::string g = "/strain/" + name;
    const auto where = [&](const std::string& what) { return file + ": " + g + ": " + what; };
    auto f = std::make_shared<StrainField>();
    read_field_grid(r, "/strain", name, 1, *f);
    const auto grid_of = [&](const std::string& ds) {
      const h5::Array a = r.read(g + "/" + ds);
      if (a.shape.size() != 2 || a.shape[0] != f->depth_mm.size() || a.shape[1] != f->x_mm.size())
        throw InputError(where(ds + " must be a (depth_mm, x_mm) = (" + std::to_string(f->depth_mm.size()) + ", " +
                               std::to_string(f->x_mm.size()) + ") grid"));
      Eigen::MatrixXd m(static_cast<Eigen::Index>(a.shape[0]), static_cast<Eigen::Index>(a.shape[1]));
      for (std::size_t i = 0; i < a.shape[0]; ++i)
        for (std::size_t j = 0; j < a.shape[1]; ++j) m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = a.values[i * a.shape[1] + j];
      return m;
    };
    f->strain = grid_of("max_shear_strain");
    if (f->strain.array().isInf().any()) throw InputError(where("max_shear_strain has infinite values (use NaN for no value)"));
    const auto even = [](const std::vector<double>& v) { return v.size() < 2 || even_spacing(v) > 0; };
    if (r.exists(g + "/sigma")) {
      f->sigma = grid_of("sigma");
      for (Eigen::Index i = 0; i < f->sigma.size(); ++i)
        if (std::isfinite(f->strain(i)) && !(std::isfinite(f->sigma(i)) && f->sigma(i) >= 0))
          throw InputError(where("sigma must be finite and >= 0 wherever max_shear_strain has a value"));
    }
    f->sigma_percent = r.attr(g, "sigma_percent").value_or(0.0);
    if (!(f->sigma_percent >= 0)) throw InputError(where("sigma_percent must be >= 0"));
    const double dx = spacing(f->x_mm), dz = spacing(f->depth_mm);
    if (!r.attr(g, "cell_mm") && (!even(f->x_mm) || !even(f->depth_mm)))
      throw InputError(where("x_mm or depth_mm is not evenly spaced: give the cells' size as the attribute cell_mm"));
    f->cell_mm = r.attr(g, "cell_mm").value_or(dx > 0 ? dx : dz);
    if (!(f->cell_mm > 0)) throw InputError(where("needs the attribute cell_mm (a single cell has no spacing)"));
    out.push_back(std::move(f));
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a->load_kPa < b->load_kPa; });
  return out;
}

const std::vector<Region>& regions() {
  static const std::vector<Region> r = {
      {"under_foundation", 0.0, 0.5, 0.0, 1.0},
      {"corners", 0.5, 1.0, 0.0, 0.5},
      {"depth_1B_2B", 0.0, 0.5, 1.0, 2.0},
      {"depth_2B_3B", 0.0, 0.5, 2.0, 3.0},
      {"sides", 1.0, 2.0, 0.0, 1.0},
  };
  return r;
}

const Region* find_region(const std::string& name) {
  for (const Region& r : regions())
    if (name == r.name) return &r;
  return nullptr;
}

bool in_region(const FieldGrid& f, const Region& r, std::size_t iz, std::size_t ix) {
  const double b = f.foundation_width_mm;
  const double ax = std::fabs(f.x_mm[ix]) / b, d = f.depth_mm[iz] / b;
  return ax >= r.x_from && ax < r.x_to && d >= r.depth_from && d < r.depth_to;
}

double region_mean(const Eigen::MatrixXd& grid, const FieldGrid& f, const Region& region, const Eigen::MatrixXd* only_where,
                   int* cells) {
  double sum = 0;
  int n = 0;
  for (std::size_t iz = 0; iz < f.depth_mm.size(); ++iz)
    for (std::size_t ix = 0; ix < f.x_mm.size(); ++ix) {
      const auto i = static_cast<Eigen::Index>(iz), j = static_cast<Eigen::Index>(ix);
      if (!in_region(f, region, iz, ix) || !std::isfinite(grid(i, j))) continue;
      if (only_where && !std::isfinite((*only_where)(i, j))) continue;
      sum += grid(i, j);
      ++n;
    }
  if (cells) *cells = n;
  return n ? sum / n : kNaN;
}

double region_sigma(const StrainField& f, const Region& region) {
  double s2 = 0;
  int n = 0;
  for (std::size_t iz = 0; iz < f.depth_mm.size(); ++iz)
    for (std::size_t ix = 0; ix < f.x_mm.size(); ++ix) {
      const auto i = static_cast<Eigen::Index>(iz), j = static_cast<Eigen::Index>(ix);
      if (!in_region(f, region, iz, ix) || !std::isfinite(f.strain(i, j))) continue;
      const double s = f.sigma.size() ? f.sigma(i, j) : f.sigma_percent;
      s2 += s * s;
      ++n;
    }
  return n ? std::sqrt(s2 / n) / std::sqrt(static_cast<double>(n)) : 0.0;
}

Eigen::MatrixXd max_shear_strain(const GrainDisplacements& g, const std::vector<double>& x_mm, const std::vector<double>& depth_mm,
                                 double cell_mm) {
  const auto nz = static_cast<Eigen::Index>(depth_mm.size()), nx = static_cast<Eigen::Index>(x_mm.size());
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(nz, nx, kNaN);
  const std::size_t n = g.ref_x.size();
  // the grains in the plane's coordinates [m]: x from the centre line, depth below the base
  std::vector<double> gx(n), gd(n);
  for (std::size_t k = 0; k < n; ++k) {
    gx[k] = g.ref_x[k] - g.x_center_m;
    gd[k] = g.base0_m - g.ref_z[k];
  }
  // the grains sorted by depth, so each row of cells looks at its band only
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return gd[a] < gd[b]; });
  std::vector<double> sorted_d(n);
  for (std::size_t k = 0; k < n; ++k) sorted_d[k] = gd[order[k]];
  const double rc = 1.5 * cell_mm * 1e-3;
  constexpr int kMinGrains = 6;
  std::vector<std::size_t> near;
  for (Eigen::Index iz = 0; iz < nz; ++iz) {
    const double zc = depth_mm[static_cast<std::size_t>(iz)] * 1e-3;
    const auto lo = std::lower_bound(sorted_d.begin(), sorted_d.end(), zc - rc) - sorted_d.begin();
    const auto hi = std::upper_bound(sorted_d.begin(), sorted_d.end(), zc + rc) - sorted_d.begin();
    for (Eigen::Index ix = 0; ix < nx; ++ix) {
      const double xc = x_mm[static_cast<std::size_t>(ix)] * 1e-3;
      near.clear();
      for (auto s = lo; s < hi; ++s) {
        const std::size_t k = order[static_cast<std::size_t>(s)];
        if (std::fabs(gx[k] - xc) < rc) near.push_back(k);
      }
      if (static_cast<int>(near.size()) < kMinGrains) continue;
      // least squares u = u0 + L (X - X0) over the grains: L = (U^T X)(X^T X)^-1 on centred values
      double mx = 0, mz = 0, mux = 0, muz = 0;
      for (std::size_t k : near) mx += gx[k], mz += gd[k], mux += g.ux[k], muz += g.uz[k];
      const double inv = 1.0 / static_cast<double>(near.size());
      mx *= inv, mz *= inv, mux *= inv, muz *= inv;
      Eigen::Matrix2d A = Eigen::Matrix2d::Zero(), B = Eigen::Matrix2d::Zero();
      for (std::size_t k : near) {
        // in (x, z) with z up: the reference z is base0 - depth
        const Eigen::Vector2d X(gx[k] - mx, -(gd[k] - mz));
        const Eigen::Vector2d U(g.ux[k] - mux, g.uz[k] - muz);
        A += X * X.transpose();
        B += U * X.transpose();
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(A);
      const double lmin = es.eigenvalues()[0], lmax = es.eigenvalues()[1];
      if (!(lmin > 0) || lmax / lmin > 1e6) continue;
      const Eigen::Matrix2d L = B * A.inverse();
      const Eigen::Matrix2d e = 0.5 * (L + L.transpose());
      out(iz, ix) = 100.0 * std::sqrt((e(0, 0) - e(1, 1)) * (e(0, 0) - e(1, 1)) + 4.0 * e(0, 1) * e(0, 1));
    }
  }
  return out;
}

SnapshotPick pick_snapshot(const h5::Reader& r, double load_kPa) {
  const std::string& results_h5 = r.path();
  const std::vector<std::string> frames = r.members("/snapshots");
  if (frames.empty()) throw InputError(results_h5 + ": no snapshots (/snapshots): the run wrote none, so it gives no field");
  const auto num = [&](const std::string& g, const char* key) { return r.require_attr(g, key); };
  // the load step's own snapshot: the last frame at that load (a periodic one during the hold comes
  // before it); the run's last frame when it ended before that load
  SnapshotPick s;
  double first_step = std::numeric_limits<double>::infinity(), best_step = -1, last_step = -1;
  std::string last;
  const double tol = 1e-3;
  double top = -std::numeric_limits<double>::infinity();
  for (const auto& name : frames) {
    const std::string g = "/snapshots/" + name;
    const double step = num(g, "step"), p = num(g, "load_kPa");
    top = std::max(top, p);
    if (step < first_step) first_step = step, s.first = g;
    if (step > last_step) last_step = step, last = g;
    if (std::fabs(p - load_kPa) <= tol && step > best_step) best_step = step, s.at = g;
  }
  if (s.at.empty()) {
    if (top >= load_kPa) {
      char b[160];
      std::snprintf(b, sizeof b, ": no snapshot at %.6g kPa, which is not one of the run's load steps (a field is compared at a load step of both)", load_kPa);
      throw InputError(results_h5 + b);
    }
    s.at = last;   // it ended (failed) before that load
  }
  return s;
}

GrainDisplacements read_displacements(const std::string& results_h5, double load_kPa) {
  const h5::Reader r(results_h5);
  const auto num = [&](const std::string& g, const char* key) { return r.require_attr(g, key); };
  const SnapshotPick s = pick_snapshot(r, load_kPa);
  const std::string &pick = s.at, &first = s.first;
  GrainDisplacements d;
  d.base0_m = num(first, "foundation_z_m");
  d.x_center_m = num(pick, "foundation_x_center_m");
  d.foundation_width_m = num(pick, "foundation_width_m");
  d.box_width_m = num(pick, "box_width_m");
  d.load_kPa = num(pick, "load_kPa");
  const h5::Array pos = r.read(pick + "/position");
  if (pos.shape.size() != 2 || pos.shape[1] != 3) throw InputError(results_h5 + ": " + pick + "/position is not an (n, 3) array");
  if (!r.exists(pick + "/displacement"))
    throw InputError(results_h5 + ": " + pick + " has no displacement (the snapshot precedes the first load step)");
  const h5::Array disp = r.read(pick + "/displacement");
  if (disp.shape != pos.shape) throw InputError(results_h5 + ": " + pick + "/displacement does not match position's shape");
  const std::size_t n = pos.shape[0];
  d.ref_x.resize(n), d.ref_z.resize(n), d.ux.resize(n), d.uz.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    d.ux[k] = disp.values[3 * k];
    d.uz[k] = disp.values[3 * k + 2];
    d.ref_x[k] = pos.values[3 * k] - d.ux[k];
    d.ref_z[k] = pos.values[3 * k + 2] - d.uz[k];
  }
  return d;
}

const std::vector<std::string>& chain_statistic_names() {
  static const std::vector<std::string> n = {"chains",          "mean_length",       "max_length",    "mean_orientation_deg",
                                             "branching",       "load_share",        "strong_contacts", "strong_load_share",
                                             "bulb_depth_mm",   "bulb_half_width_mm"};
  return n;
}

std::shared_ptr<const ChainStatistics> read_chain_statistics(const std::string& file) {
  const h5::Reader r(file);
  if (!r.exists("/chains")) return nullptr;
  auto c = std::make_shared<ChainStatistics>();
  c->file = file;
  const auto where = [&](const std::string& what) { return file + ": /chains/" + what; };
  const auto column = [&](const std::string& ds) {
    const h5::Array a = r.read("/chains/" + ds);
    if (a.shape.size() != 1) throw InputError(where(ds + " must be a 1-D dataset, one value per load"));
    return a.values;
  };
  c->load_kPa = column("load_kPa");
  if (c->load_kPa.empty()) throw InputError(where("load_kPa is empty"));
  for (std::size_t k = 0; k < c->load_kPa.size(); ++k)
    if (!(c->load_kPa[k] > 0) || (k && !(c->load_kPa[k] > c->load_kPa[k - 1])))
      throw InputError(where("load_kPa must be positive and increasing (element " + std::to_string(k) + ")"));
  const std::vector<std::string>& known = chain_statistic_names();
  for (const auto& m : r.members("/chains")) {
    if (m == "load_kPa") continue;
    const std::string base = m.size() > 6 && m.compare(m.size() - 6, 6, "_sigma") == 0 ? m.substr(0, m.size() - 6) : m;
    if (std::find(known.begin(), known.end(), base) == known.end()) {
      std::string list;
      for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
      throw InputError(where(m + " is not a chain statistic demlab computes; use " + list + " (and <name>_sigma)"));
    }
  }
  for (const auto& n : known) {
    if (!r.exists("/chains/" + n)) continue;
    std::vector<double> v = column(n);
    if (v.size() != c->load_kPa.size()) throw InputError(where(n + " has " + std::to_string(v.size()) + " values for " + std::to_string(c->load_kPa.size()) + " loads"));
    std::vector<double> sg;
    if (r.exists("/chains/" + n + "_sigma")) {
      sg = column(n + "_sigma");
      if (sg.size() != v.size()) throw InputError(where(n + "_sigma must have one value per load"));
      for (double x : sg)
        if (!(x >= 0)) throw InputError(where(n + "_sigma must be >= 0"));
    }
    c->names.push_back(n);
    c->values.push_back(std::move(v));
    c->sigma.push_back(std::move(sg));
  }
  for (const auto& m : r.members("/chains"))
    if (m.size() > 6 && m.compare(m.size() - 6, 6, "_sigma") == 0 && !r.exists("/chains/" + m.substr(0, m.size() - 6)))
      throw InputError(where(m + " has no statistic " + m.substr(0, m.size() - 6) + " beside it"));
  if (c->names.empty()) throw InputError(where("no statistic beside load_kPa"));
  return c;
}

namespace {
// the results file's chain report at a load: the last frame at that load, else the last frame
std::string chain_frame(const h5::Reader& r, double load_kPa) {
  const std::vector<std::string> frames = r.members("/chains");
  if (frames.empty()) throw InputError(r.path() + ": no chain reports (/chains): the analyzer wrote none");
  std::string pick, last;
  double best = -1, last_id = -1, top = -1;
  for (const auto& name : frames) {
    const std::string g = "/chains/" + name;
    const double id = r.attr(g, "frame_id").value_or(-1), p = r.attr(g, "load_kPa").value_or(-1);
    top = std::max(top, p);
    if (id > last_id) last_id = id, last = g;
    if (std::fabs(p - load_kPa) <= 1e-3 && id > best) best = id, pick = g;
  }
  if (pick.empty() && top >= load_kPa) {
    char b[160];
    std::snprintf(b, sizeof b, ": no chain report at %.6g kPa, which is not one of the run's load steps", load_kPa);
    throw InputError(r.path() + b);
  }
  return pick.empty() ? last : pick;   // the run ended (failed) before that load: its last report
}
double frame_statistic(const h5::Reader& r, const std::string& g, const std::string& name) {
  const bool mm = name == "bulb_depth_mm" || name == "bulb_half_width_mm";
  const std::string key = mm ? name.substr(0, name.size() - 3) + "_m" : name;
  const double v = r.require_attr(g, key);
  return mm ? v * 1e3 : v;
}
}  // namespace

double run_chain_statistic(const std::string& results_h5, double load_kPa, const std::string& name) {
  const h5::Reader r(results_h5);
  return frame_statistic(r, chain_frame(r, load_kPa), name);
}

Eigen::MatrixXd run_strain_field(const std::string& results_h5, const StrainField& like) {
  return max_shear_strain(read_displacements(results_h5, like.load_kPa), like.x_mm, like.depth_mm, like.cell_mm);
}

namespace {
void write_sorted(const std::string& run_dir, const std::vector<double>& loads_kPa, const FieldsSpec& spec, const std::string& out_file,
                  std::mt19937_64* noise);
}

void write_fields(const std::string& run_dir, const std::vector<double>& loads_kPa, const FieldsSpec& spec, const std::string& out_file,
                  std::mt19937_64* noise) {
  if (!(spec.cell_mm > 0)) throw InputError("demlab gap fields: --cell-mm must be > 0");
  if (!(spec.sigma_percent >= 0)) throw InputError("demlab gap fields: --sigma must be >= 0");
  if (!(spec.pixel_mm > 0) || !std::isfinite(spec.pixel_mm)) throw InputError("demlab gap fields: --pixel-mm must be > 0");
  if (spec.fringe_kPa && !(*spec.fringe_kPa > 0 && std::isfinite(*spec.fringe_kPa)))
    throw InputError("demlab gap fields: --fringe-kPa must be a fringe value > 0 in kPa, or auto");
  if (!(spec.intensity_noise >= 0)) throw InputError("demlab gap fields: the intensity noise must be >= 0");
  if (loads_kPa.empty()) throw InputError("demlab gap fields: --loads needs at least one load");
  std::vector<double> sorted = loads_kPa;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end(), [](double a, double b) { return std::fabs(a - b) <= 1e-3; }), sorted.end());
  return write_sorted(run_dir, sorted, spec, out_file, noise);
}

namespace {
// centres of cells of size c, symmetric about 0, within [-half, half]
std::vector<double> symmetric_centres(double half, double c) {
  std::vector<double> xs, out;
  for (double x = 0.5 * c; x + 0.5 * c <= half + 1e-9; x += c) xs.push_back(x);
  for (auto it = xs.rbegin(); it != xs.rend(); ++it) out.push_back(-*it);
  out.insert(out.end(), xs.begin(), xs.end());
  return out;
}
std::vector<double> depth_centres(double depth_max, double c) {
  std::vector<double> ds;
  for (double d = 0.5 * c; d <= depth_max; d += c) ds.push_back(d);
  return ds;
}

void write_sorted(const std::string& run_dir, const std::vector<double>& loads_kPa, const FieldsSpec& spec, const std::string& out_file,
                  std::mt19937_64* noise) {
  const std::string h5p = (fs::path(run_dir) / "results.h5").string();
  std::vector<GrainDisplacements> at;
  {
    const h5::Reader r(h5p);
    std::vector<double> run_loads;
    for (const auto& name : r.members("/snapshots"))
      if (const auto p = r.attr("/snapshots/" + name, "load_kPa")) run_loads.push_back(*p);
    for (double p : loads_kPa) {
      const bool found = std::any_of(run_loads.begin(), run_loads.end(), [&](double q) { return std::fabs(q - p) <= 1e-3; });
      if (!found) throw InputError("demlab gap fields: " + h5p + " has no snapshot at " + std::to_string(p) + " kPa (a load step of the run)");
    }
  }
  for (double p : loads_kPa) at.push_back(read_displacements(h5p, p));
  std::vector<GrainStresses> stress;
  if (spec.photoelastic)
    for (double p : loads_kPa) stress.push_back(read_grain_stresses(h5p, p));
  const double fringe = !spec.photoelastic ? 0.0 : spec.fringe_kPa ? *spec.fringe_kPa : auto_fringe_kPa(stress.back());
  // cells symmetric about the centre line, across the box, and down to the bed's bottom
  const GrainDisplacements& g0 = at.front();
  double depth_max = 0;
  for (double z : g0.ref_z) depth_max = std::max(depth_max, g0.base0_m - z);
  const double c = spec.cell_mm;
  const std::vector<double> x_mm = symmetric_centres(0.5 * g0.box_width_m * 1e3, c), ds = depth_centres(depth_max * 1e3, c);
  if (x_mm.empty() || ds.empty()) throw InputError("demlab gap fields: --cell-mm " + std::to_string(c) + " is larger than the bed");
  if (fs::exists(out_file)) throw InputError("demlab gap fields: " + out_file + " exists; it is not overwritten");
  const std::string tmp = out_file + ".tmp";
  struct Tmp {
    const std::string& path;
    bool keep = false;
    ~Tmp() {
      if (!keep) fs::remove(path);
    }
  } guard{tmp};
  const auto flat_of = [](const Eigen::MatrixXd& e) {
    std::vector<double> flat(static_cast<std::size_t>(e.size()));
    for (Eigen::Index i = 0; i < e.rows(); ++i)
      for (Eigen::Index j = 0; j < e.cols(); ++j) flat[static_cast<std::size_t>(i * e.cols() + j)] = e(i, j);
    return flat;
  };
  {
    h5::ResultsFile w(tmp, h5::ResultsFile::Mode::kCreate);
    for (std::size_t k = 0; k < loads_kPa.size(); ++k) {
      char name[64];
      std::snprintf(name, sizeof name, "/strain/at_%.3f_kPa", loads_kPa[k]);
      Eigen::MatrixXd e = max_shear_strain(at[k], x_mm, ds, c);
      if (noise && spec.sigma_percent > 0) {
        std::normal_distribution<double> nd(0.0, spec.sigma_percent);
        for (Eigen::Index i = 0; i < e.size(); ++i)
          if (std::isfinite(e(i))) e(i) += nd(*noise);
      }
      const std::vector<double> flat = flat_of(e);
      const std::string g = name;
      w.write_array(g + "/x_mm", x_mm.data(), static_cast<long long>(x_mm.size()), 1);
      w.write_array(g + "/depth_mm", ds.data(), static_cast<long long>(ds.size()), 1);
      w.write_array(g + "/max_shear_strain", flat.data(), e.rows(), static_cast<int>(e.cols()));
      w.set_attr(g, "load_kPa", at[k].load_kPa);
      w.set_attr(g, "foundation_width_mm", at[k].foundation_width_m * 1e3);
      w.set_attr(g, "cell_mm", c);
      w.set_attr(g, "sigma_percent", spec.sigma_percent);
      w.set_attr(g, "source", run_dir);
    }
    // photoelastic images on square pixels, from the foundation's base down to the bed's bottom
    for (std::size_t k = 0; k < stress.size(); ++k) {
      const GrainStresses& s = stress[k];
      double bottom = 0;
      for (std::size_t p = 0; p < s.depth_mm.size(); ++p) bottom = std::max(bottom, s.depth_mm[p] + s.radius_mm[p]);
      const std::vector<double> px = symmetric_centres(0.5 * s.box_width_mm, spec.pixel_mm), pd = depth_centres(bottom, spec.pixel_mm);
      if (px.size() < 3 || pd.size() < 3) throw InputError("demlab gap fields: --pixel-mm " + std::to_string(spec.pixel_mm) + " is too coarse for the bed");
      Eigen::MatrixXd img = synthesize_image(s, px, pd, fringe);
      {
        const Eigen::MatrixXd g2 = g2_map(img);
        if (!(g2.array().isFinite().select(g2.array(), 0.0).sum() > 0))
          throw InputError("demlab gap fields: " + h5p + ": the photoelastic image at " + std::to_string(s.load_kPa) +
                           " kPa has no gradient anywhere (no grain carries a stress): it gives no G² shares");
      }
      if (noise && spec.intensity_noise > 0) {
        std::normal_distribution<double> nd(0.0, spec.intensity_noise);
        for (Eigen::Index i = 0; i < img.size(); ++i) img(i) += nd(*noise);
      }
      char name[64];
      std::snprintf(name, sizeof name, "/photoelastic/at_%.3f_kPa", loads_kPa[k]);
      const std::string g = name;
      const std::vector<double> flat = flat_of(img);
      w.write_array(g + "/x_mm", px.data(), static_cast<long long>(px.size()), 1);
      w.write_array(g + "/depth_mm", pd.data(), static_cast<long long>(pd.size()), 1);
      w.write_array(g + "/intensity", flat.data(), img.rows(), static_cast<int>(img.cols()));
      w.set_attr(g, "load_kPa", s.load_kPa);
      w.set_attr(g, "foundation_width_mm", s.foundation_width_mm);
      w.set_attr(g, "fringe_kPa", fringe);
      w.set_attr(g, "intensity_noise", noise ? spec.intensity_noise : 0.0);
      w.set_attr(g, "source", run_dir);
    }
    // the chain statistics at the same loads, from the analyzer's reports
    const h5::Reader r(h5p);
    if (!r.members("/chains").empty()) {
      std::vector<double> p;
      for (const auto& d : at) p.push_back(d.load_kPa);
      w.write_array("/chains/load_kPa", p.data(), static_cast<long long>(p.size()), 1);
      for (const auto& n : chain_statistic_names()) {
        std::vector<double> v;
        for (double q : p) v.push_back(frame_statistic(r, chain_frame(r, q), n));
        w.write_array("/chains/" + n, v.data(), static_cast<long long>(v.size()), 1);
      }
    }
    w.flush();
  }
  fs::rename(tmp, out_file);
  guard.keep = true;
}
}  // namespace

}  // namespace demlab::gap
