#include "core/photoelastic.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "h5/reader.hpp"
#include "util/errors.hpp"

namespace demlab::gap {

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
}  // namespace

std::vector<std::shared_ptr<const PhotoelasticImage>> read_photoelastic_images(const std::string& file) {
  const h5::Reader r(file);
  std::vector<std::shared_ptr<const PhotoelasticImage>> out;
  for (const auto& name : r.members("/photoelastic")) {
    const std::string g = "/photoelastic/" + name;
    const auto where = [&](const std::string& what) { return file + ": " + g + ": " + what; };
    auto im = std::make_shared<PhotoelasticImage>();
    read_field_grid(r, "/photoelastic", name, 3, *im);
    im->fringe_kPa = r.require_attr(g, "fringe_kPa");
    if (!(im->fringe_kPa > 0) || !std::isfinite(im->fringe_kPa))
      throw InputError(where("fringe_kPa = " + std::to_string(im->fringe_kPa) +
                             ": needs the grains' fringe value > 0 (sigma1 - sigma2 of one fringe through a grain's diameter)"));
    im->sigma_share = r.attr(g, "sigma_share").value_or(0.0);
    if (!(im->sigma_share >= 0) || !std::isfinite(im->sigma_share)) throw InputError(where("sigma_share must be finite and >= 0"));
    im->intensity_noise = r.attr(g, "intensity_noise").value_or(0.0);
    if (!(im->intensity_noise >= 0) || !std::isfinite(im->intensity_noise)) throw InputError(where("intensity_noise must be finite and >= 0"));
    const double hx = even_spacing(im->x_mm), hz = even_spacing(im->depth_mm);
    if (!(hx > 0) || !(hz > 0) || std::fabs(hx - hz) > 1e-6 * hx)
      throw InputError(where("x_mm and depth_mm must be evenly spaced by the same pixel size (square pixels): G² is a pixel gradient"));
    im->pixel_mm = hx;
    const h5::Array a = r.read(g + "/intensity");
    if (a.shape.size() != 2 || a.shape[0] != im->depth_mm.size() || a.shape[1] != im->x_mm.size())
      throw InputError(where("intensity must be a (depth_mm, x_mm) = (" + std::to_string(im->depth_mm.size()) + ", " + std::to_string(im->x_mm.size()) +
                             ") image"));
    im->intensity.resize(static_cast<Eigen::Index>(a.shape[0]), static_cast<Eigen::Index>(a.shape[1]));
    for (std::size_t i = 0; i < a.shape[0]; ++i)
      for (std::size_t j = 0; j < a.shape[1]; ++j) {
        const double v = a.values[i * a.shape[1] + j];
        if (std::isinf(v)) throw InputError(where("intensity has infinite values (use NaN for masked pixels)"));
        im->intensity(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = v;
      }
    im->g2 = g2_map(im->intensity);
    double total = 0;
    for (Eigen::Index i = 0; i < im->g2.size(); ++i)
      if (std::isfinite(im->g2(i))) total += im->g2(i);
    if (!(total > 0)) throw InputError(where("intensity has no gradient anywhere (a uniform or fully masked image has no G² to share among the regions)"));
    out.push_back(std::move(im));
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a->load_kPa < b->load_kPa; });
  return out;
}

GrainStresses read_grain_stresses(const std::string& results_h5, double load_kPa) {
  const h5::Reader r(results_h5);
  const SnapshotPick s = pick_snapshot(r, load_kPa);
  const auto num = [&](const std::string& g, const char* key) { return r.require_attr(g, key); };
  const double base0 = num(s.first, "foundation_z_m"), xc = num(s.at, "foundation_x_center_m");
  GrainStresses g;
  g.load_kPa = num(s.at, "load_kPa");
  g.foundation_width_mm = num(s.at, "foundation_width_m") * 1e3;
  g.box_width_mm = num(s.at, "box_width_m") * 1e3;
  const h5::Array pos = r.read(s.at + "/position"), rad = r.read(s.at + "/radius");
  const std::size_t n = rad.values.size();
  if (pos.shape.size() != 2 || pos.shape[1] != 3 || pos.shape[0] != n)
    throw InputError(results_h5 + ": " + s.at + ": position is not an (n, 3) array beside radius (n)");
  const std::string c = s.at + "/contacts";
  if (!r.exists(c)) throw InputError(results_h5 + ": " + s.at + " has no contacts: a photoelastic image needs the contact forces");
  const h5::Array ci = r.read(c + "/i"), cj = r.read(c + "/j"), force = r.read(c + "/force"), point = r.read(c + "/point");
  const std::size_t m = ci.values.size();
  if (cj.values.size() != m || force.values.size() != 3 * m || point.values.size() != 3 * m)
    throw InputError(results_h5 + ": " + c + ": i, j, force (m, 3) and point (m, 3) do not match");
  // the in-plane (x, z) particle stress, sigma = (1/V) sum f (x) l, l from the grain's centre to the contact
  std::vector<double> sxx(n, 0.0), szz(n, 0.0), sxz(n, 0.0);
  const auto add = [&](double who, double sign, std::size_t k) {
    if (!(who >= 0) || who >= static_cast<double>(n))
      throw InputError(results_h5 + ": " + c + ": contact " + std::to_string(k) + " names grain " + std::to_string(who) + ", not one of the frame's");
    const auto p = static_cast<std::size_t>(who);
    const double fx = sign * force.values[3 * k], fz = sign * force.values[3 * k + 2];
    const double lx = point.values[3 * k] - pos.values[3 * p], lz = point.values[3 * k + 2] - pos.values[3 * p + 2];
    sxx[p] += fx * lx;
    szz[p] += fz * lz;
    sxz[p] += 0.5 * (fx * lz + fz * lx);
  };
  for (std::size_t k = 0; k < m; ++k) {
    add(ci.values[k], 1.0, k);
    if (cj.values[k] >= 0) add(cj.values[k], -1.0, k);   // j < 0: a wall or the foundation
  }
  g.x_mm.resize(n), g.depth_mm.resize(n), g.y_mm.resize(n), g.radius_mm.resize(n), g.dsigma_kPa.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    const double R = rad.values[p];
    const double v = 4.0 / 3.0 * kPi * R * R * R;
    const double a = (sxx[p] - szz[p]) / v, b = sxz[p] / v;
    g.dsigma_kPa[p] = std::sqrt(a * a + 4.0 * b * b) * 1e-3;
    g.x_mm[p] = (pos.values[3 * p] - xc) * 1e3;
    g.depth_mm[p] = (base0 - pos.values[3 * p + 2]) * 1e3;
    g.y_mm[p] = pos.values[3 * p + 1] * 1e3;
    g.radius_mm[p] = R * 1e3;
  }
  return g;
}

Eigen::MatrixXd synthesize_image(const GrainStresses& g, const std::vector<double>& x_mm, const std::vector<double>& depth_mm,
                                 double fringe_kPa) {
  const auto nz = static_cast<Eigen::Index>(depth_mm.size()), nx = static_cast<Eigen::Index>(x_mm.size());
  Eigen::MatrixXd img = Eigen::MatrixXd::Zero(nz, nx);
  if (nz < 2 || nx < 2) return img;
  Eigen::MatrixXd front = Eigen::MatrixXd::Constant(nz, nx, std::numeric_limits<double>::infinity());
  const double hx = (x_mm.back() - x_mm.front()) / static_cast<double>(nx - 1);
  const double hz = (depth_mm.back() - depth_mm.front()) / static_cast<double>(nz - 1);
  for (std::size_t p = 0; p < g.radius_mm.size(); ++p) {
    const double R = g.radius_mm[p], cx = g.x_mm[p], cd = g.depth_mm[p];
    const auto lo = [](double v) { return static_cast<Eigen::Index>(std::ceil(v)); };
    const auto hi = [](double v) { return static_cast<Eigen::Index>(std::floor(v)); };
    const Eigen::Index j0 = std::max<Eigen::Index>(0, lo((cx - R - x_mm.front()) / hx)), j1 = std::min(nx - 1, hi((cx + R - x_mm.front()) / hx));
    const Eigen::Index i0 = std::max<Eigen::Index>(0, lo((cd - R - depth_mm.front()) / hz)), i1 = std::min(nz - 1, hi((cd + R - depth_mm.front()) / hz));
    const double phase = kPi * g.dsigma_kPa[p] / fringe_kPa;
    for (Eigen::Index i = i0; i <= i1; ++i) {
      const double dz = depth_mm[static_cast<std::size_t>(i)] - cd;
      for (Eigen::Index j = j0; j <= j1; ++j) {
        const double dx = x_mm[static_cast<std::size_t>(j)] - cx;
        const double q = 1.0 - (dx * dx + dz * dz) / (R * R);
        if (q <= 0) continue;
        const double c = std::sqrt(q);   // the chord through this pixel over the diameter
        const double surface = g.y_mm[p] - R * c;
        if (surface >= front(i, j)) continue;
        front(i, j) = surface;
        const double s = std::sin(phase * c);
        img(i, j) = s * s;
      }
    }
  }
  return img;
}

Eigen::MatrixXd g2_map(const Eigen::MatrixXd& c) {
  const Eigen::Index nz = c.rows(), nx = c.cols();
  Eigen::MatrixXd g = Eigen::MatrixXd::Constant(nz, nx, kNaN);
  for (Eigen::Index i = 1; i + 1 < nz; ++i)
    for (Eigen::Index j = 1; j + 1 < nx; ++j) {
      bool ok = true;
      for (Eigen::Index a = -1; a <= 1 && ok; ++a)
        for (Eigen::Index b = -1; b <= 1; ++b)
          if (!std::isfinite(c(i + a, j + b))) {
            ok = false;
            break;
          }
      if (!ok) continue;
      const double d1 = 0.5 * (c(i, j - 1) - c(i, j + 1)), d2 = 0.5 * (c(i - 1, j) - c(i + 1, j));
      const double d3 = (c(i - 1, j - 1) - c(i + 1, j + 1)) / (2.0 * std::sqrt(2.0));
      const double d4 = (c(i + 1, j - 1) - c(i - 1, j + 1)) / (2.0 * std::sqrt(2.0));
      g(i, j) = 0.25 * (d1 * d1 + d2 * d2 + d3 * d3 + d4 * d4);
    }
  return g;
}

double g2_share(const Eigen::MatrixXd& g2, const FieldGrid& grid, const Region& region, const Eigen::MatrixXd* only_where, int* pixels) {
  double in = 0, all = 0;
  int n = 0;
  for (std::size_t iz = 0; iz < grid.depth_mm.size(); ++iz)
    for (std::size_t ix = 0; ix < grid.x_mm.size(); ++ix) {
      const auto i = static_cast<Eigen::Index>(iz), j = static_cast<Eigen::Index>(ix);
      if (!std::isfinite(g2(i, j)) || (only_where && !std::isfinite((*only_where)(i, j)))) continue;
      all += g2(i, j);
      if (in_region(grid, region, iz, ix)) in += g2(i, j), ++n;
    }
  if (pixels) *pixels = n;
  return all > 0 ? in / all : 0.0;
}

Eigen::MatrixXd run_g2_map(const std::string& results_h5, const PhotoelasticImage& like) {
  Eigen::MatrixXd g = g2_map(synthesize_image(read_grain_stresses(results_h5, like.load_kPa), like.x_mm, like.depth_mm, like.fringe_kPa));
  // the noise's expected G²: each of the four differences has variance sigma^2/2, sigma^2/2, sigma^2/4, sigma^2/4
  return (g.array() + 0.375 * like.intensity_noise * like.intensity_noise).matrix();
}

double auto_fringe_kPa(const GrainStresses& g) {
  std::vector<double> d;
  for (double v : g.dsigma_kPa)
    if (std::isfinite(v)) d.push_back(v);
  if (d.empty()) throw InputError("no grains to choose a fringe value from");
  const auto k = static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(d.size() - 1));
  std::nth_element(d.begin(), d.begin() + k, d.end());
  return std::max(d[static_cast<std::size_t>(k)], 1e-6);
}

}  // namespace demlab::gap
