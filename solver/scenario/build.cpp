// Scenario -> Model and initial State.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "core/forces.hpp"
#include "core/materials.hpp"
#include "core/random.hpp"
#include "scenario/scenario.hpp"
#include "core/fluid.hpp"
#include "util/errors.hpp"

namespace demlab::scn {

namespace {
int material_id(const dem::Model& m, const std::string& name) {
  const int id = m.materials.find(name);
  DEMLAB_ASSERT(id >= 0, "scenario validated material names");
  return id;
}

void set_time_step(const Scenario& sc, dem::Model& m, double r_min, std::vector<std::string>* warnings) {
  const dem::Material& g = m.materials.material(material_id(m, sc.grains.material));
  const double r_grain = r_min;   // the smallest grain (r_min may become a surcharge bead's below)
  double tr = dem::rayleigh_time(r_min, g);
  if (sc.surcharge.mode == "beads") {
    const dem::Material& b = m.materials.material(material_id(m, sc.surcharge.bead_material));
    const double tb = dem::rayleigh_time(0.5 * sc.surcharge.bead_diameter, b);
    if (sc.time.step > tb) {
      std::ostringstream os;
      os << sc.path << ": [time] step = " << sc.time.step << " s exceeds the Rayleigh time " << tb
         << " s of the surcharge beads ([surcharge] bead_material = \"" << b.name << "\", bead_diameter = "
         << sc.surcharge.bead_diameter << " m); use a smaller step, bigger beads or a softer bead material";
      throw InputError(os.str());
    }
    if (tb < tr) {
      tr = tb;
      r_min = 0.5 * sc.surcharge.bead_diameter;
    }
  }
  if (sc.time.step > 0) {
    if (sc.time.step > tr) {
      std::ostringstream os;
      os << sc.path << ": [time] step = " << sc.time.step << " s exceeds the Rayleigh time " << tr
         << " s of the smallest grain (R = " << r_min << " m); use at most " << sc.time.warn_fraction * tr
         << " s (" << sc.time.warn_fraction << " T_R)";
      throw InputError(os.str());
    }
    if (sc.time.step > sc.time.warn_fraction * tr && warnings) {
      std::ostringstream os;
      os << "time step " << sc.time.step << " s is " << 100 * sc.time.step / tr << " % of the Rayleigh time " << tr
         << " s (warn above " << 100 * sc.time.warn_fraction << " %)";
      warnings->push_back(os.str());
    }
    m.dt = sc.time.step;
  } else {
    m.dt = sc.time.rayleigh_fraction * tr;
  }
  // lubrication beyond the stable explicit step is capped, and the drag then stops following eta. Two of
  // the smallest grains reach the cap first while d_max / d_min <= 2 (m* / R*^2 falls with the size
  // ratio only beyond it); every shipped scenario and the polydispersity candidate are below 1.9.
  const dem::EffectsSpec& fx = sc.effects;
  if (fx.drag() && fx.lubrication_max_gap > 0 && warnings) {
    const double eta_cap = dem::lubrication_cap_viscosity(r_grain, g.density, m.dt, fx.lubrication_min_gap);
    if (fx.fluid_viscosity > eta_cap) {
      std::ostringstream os;
      os << sc.path << ": [effects] fluid_viscosity = " << fx.fluid_viscosity << " Pa s exceeds " << eta_cap
         << " Pa s, at which the lubrication of the smallest grains (R = " << r_grain << " m) at gaps below lubrication_min_gap = "
         << fx.lubrication_min_gap << " m reaches the stable limit m*/(2 dt) of the " << m.dt
         << " s step; those pairs are capped there, so the drag grows less than the viscosity and depends on the step.";
      const double gap = fx.lubrication_min_gap * fx.fluid_viscosity / eta_cap;
      if (gap < fx.lubrication_max_gap)
        os << " Raise lubrication_min_gap (to " << gap << " m) or lower [time] step";
      else
        os << " Lower [time] step (to " << m.dt * eta_cap / fx.fluid_viscosity << " s; a minimum gap of " << gap
           << " m would exceed lubrication_max_gap)";
      warnings->push_back(os.str());
    }
  }
}
}  // namespace

dem::Model build_model(const Scenario& sc, std::vector<std::string>* warnings) {
  dem::Model m;
  for (const auto& e : sc.materials) m.materials.add({e.name, e.youngs_modulus, e.poisson_ratio, e.density});
  for (const auto& e : sc.interactions)
    m.materials.set_pair(material_id(m, e.a), material_id(m, e.b), {e.friction, e.restitution, e.rolling_friction});
  // pairs that never touch (wall-wall, wall-foundation) need no coefficients: mark them inert
  std::vector<char> is_grain(m.materials.size(), 0);
  is_grain[material_id(m, sc.grains.material)] = 1;
  if (sc.surcharge.mode == "beads") is_grain[material_id(m, sc.surcharge.bead_material)] = 1;
  for (const auto& t : sc.grains.dump_types)
    if (t != "-") is_grain[material_id(m, t)] = 1;
  for (int a = 0; a < m.materials.size(); ++a)
    for (int b = a; b < m.materials.size(); ++b) {
      bool given = false;
      for (const auto& e : sc.interactions) {
        const int ea = material_id(m, e.a), eb = material_id(m, e.b);
        given = given || (ea == a && eb == b) || (ea == b && eb == a);
      }
      if (given) continue;
      if (is_grain[a] && is_grain[b])
        throw InputError(sc.path + ": no [[interaction]] for grain materials [\"" + m.materials.material(a).name +
                         "\", \"" + m.materials.material(b).name + "\"]");
      m.materials.set_pair(a, b, {0.0, 1.0, 0.0});
    }
  m.materials.finalize();
  m.gravity = dem::Vec3(0, 0, -sc.gravity);
  m.skin = sc.skin;
  m.rolling = dem::rolling_model_from_name(sc.rolling_model, sc.path + ": [contact] rolling_model");
  m.law.limit_force = sc.limit_force;
  m.effects = sc.effects;
  m.overlap_warn_fraction = sc.overlap_warn_fraction;
  const double W = sc.box.width, T = sc.box.thickness;
  m.walls = {
      {"bottom", dem::Vec3(0, 0, 1), 0.0, material_id(m, sc.box.bottom)},
      {"left", dem::Vec3(1, 0, 0), 0.0, material_id(m, sc.box.left)},
      {"right", dem::Vec3(-1, 0, 0), -W, material_id(m, sc.box.right)},
      {"front", dem::Vec3(0, 1, 0), 0.0, material_id(m, sc.box.front)},
      {"back", dem::Vec3(0, -1, 0), -T, material_id(m, sc.box.back)},
  };
  m.box_lo = dem::Vec3(0, 0, 0);
  m.box_hi = dem::Vec3(W, T, sc.box.height);
  m.foundation.enabled = false;
  if (sc.grains.source == "lattice") {
    set_time_step(sc, m, 0.5 * sc.grains.diameter_min, warnings);
    m.validate();
  } else {
    // the smallest radius is known only once the dump is read: create_grains sets and checks the step
    m.dt = 0.0;
  }
  return m;
}

std::vector<double> load_ladder(const Scenario& sc) {
  const LoadingScn& l = sc.loading;
  std::vector<double> out = l.steps_kPa;
  if (out.empty()) {
    // start, fine steps up to fine_until, then coarse steps up to max (rounded to 1e-9 to avoid drift)
    double p = l.start_kPa;
    for (int k = 0; p <= l.max_kPa + 1e-9; ++k) {
      out.push_back(std::round(p * 1e9) / 1e9);
      p = p < l.fine_until_kPa - 1e-9 ? p + l.fine_step_kPa : p + l.coarse_step_kPa;
    }
  }
  for (double v : l.surcharge_kPa) {
    if (!out.empty() && !(v > out.back()))
      throw InputError(sc.path + ": [loading] surcharge_kPa must exceed the last ladder load " + std::to_string(out.back()));
    out.push_back(v);
  }
  return out;
}

dem::LatticeSpec lattice_spec(const Scenario& sc) {
  const GrainsSpec& g = sc.grains;
  dem::LatticeSpec spec;
  spec.count = g.count;
  spec.d_min = g.diameter_min;
  spec.d_max = g.diameter_max;
  spec.width = sc.box.width;
  spec.thickness = sc.box.thickness;
  spec.spacing_x = g.lattice_spacing;
  spec.velocity_jitter = g.velocity_jitter;
  spec.seed = sc.seed;
  return spec;
}

void create_grains(const Scenario& sc, dem::Model& m, dem::State& s, std::vector<std::string>* warnings) {
  const GrainsSpec& g = sc.grains;
  if (g.source == "lattice") {
    dem::LatticeSpec spec = lattice_spec(sc);
    spec.material = material_id(m, g.material);
    dem::generate_lattice(m, s, spec);
    double ztop = 0;
    for (int i = 0; i < s.n; ++i) ztop = std::max(ztop, s.x(2, i) + s.radius[i]);
    if (ztop > g.insertion_height) {
      std::ostringstream os;
      os << sc.path << ": [grains] count = " << g.count << " does not fit: the insertion lattice reaches z = " << ztop
         << " m, above insertion_height = " << g.insertion_height << " m; raise [box] height/insertion_height, "
         << "widen the box or use fewer grains";
      throw InputError(os.str());
    }
  } else {
    std::vector<int> map;
    for (const auto& t : g.dump_types) map.push_back(t == "-" ? -1 : material_id(m, t));
    dem::import_liggghts_dump(m, s, g.dump, map);
    if (g.count > 0 && s.n != g.count)
      throw InputError(sc.path + ": [grains] count = " + std::to_string(g.count) + " but " + g.dump + " holds " +
                       std::to_string(s.n) + " grains");
    double rmin = 1e300;
    for (int i = 0; i < s.n; ++i) {
      rmin = std::min(rmin, s.radius[i]);
      for (int c = 0; c < 3; ++c)
        if (s.x(c, i) < m.box_lo[c] || s.x(c, i) > m.box_hi[c])
          throw InputError(g.dump + ": grain id " + std::to_string(s.id[i]) + " lies outside the scenario's box");
    }
    set_time_step(sc, m, rmin, warnings);
    m.validate();
  }
  for (auto& w : s.walls) w = dem::SurfaceList{};
}

void configure_foundation(const Scenario& sc, dem::Model& m) {
  const FoundationScn& f = sc.foundation;
  if (!f.enabled) return;
  dem::FoundationSpec& fd = m.foundation;
  fd.x_center = 0.5 * sc.box.width;
  fd.width = f.width;
  fd.y_min = f.y_margin;
  fd.y_max = sc.box.thickness - f.y_margin;
  fd.height = f.height;
  fd.material = material_id(m, f.material);
  fd.mass = f.mass;
  fd.control = f.control == "servo" ? dem::FoundationControl::kServo : dem::FoundationControl::kDeadLoad;
  fd.servo_gain = f.servo_gain;
  fd.servo_vmax = f.servo_vmax;
  fd.load_area = f.width * sc.box.thickness;
  fd.enabled = true;
  m.validate();
}

void place_foundation(const Scenario& sc, dem::Model& m, dem::State& s) {
  const FoundationScn& f = sc.foundation;
  if (!f.enabled) return;
  configure_foundation(sc, m);
  dem::FoundationSpec& fd = m.foundation;
  fd.enabled = false;
  double ztop = 0;
  for (int i = 0; i < s.n; ++i)
    if (std::fabs(s.x(0, i) - fd.x_center) < 0.5 * fd.width + s.radius[i]) ztop = std::max(ztop, s.x(2, i) + s.radius[i]);
  s.foundation = dem::FoundationState{};
  s.foundation.z = ztop + f.gap;
  s.foundation.target_force = 0.0;
  fd.enabled = true;
  m.validate();
  s.lists_valid = false;
}

namespace {
// Adds the beads of `pressure` x side area, on a jittered lattice above the bed beside the footprint.
SurchargeReport pour_beads(const Scenario& sc, const dem::Model& m, dem::State& s) {
  SurchargeReport r;
  const double W = sc.box.width, T = sc.box.thickness, B = sc.foundation.width, xc = 0.5 * W;
  const double d = sc.surcharge.bead_diameter;
  const int mat = material_id(m, sc.surcharge.bead_material);
  const double rho = m.materials.material(mat).density;
  const double bead_mass = rho * std::acos(-1.0) / 6.0 * d * d * d;
  const double area = 0.5 * (W - B) * T;
  const int per_side = static_cast<int>(std::lround(sc.surcharge.pressure * area / (sc.gravity * bead_mass)));
  if (per_side < 1) throw InputError(sc.path + ": [surcharge] pressure gives no beads; raise it or use smaller beads");
  double top = 0;
  int max_id = 0;
  for (int i = 0; i < s.n; ++i) {
    top = std::max(top, s.x(2, i) + s.radius[i]);
    max_id = std::max(max_id, s.id[i]);
  }
  const double a = 1.15 * d;                 // lattice spacing: beads never touch at insertion
  const double x_in = 0.5 * B + 0.6 * d;     // keep clear of the foundation's sides
  const int nx = static_cast<int>(std::floor((xc - x_in - 0.6 * d) / a));
  const int ny = static_cast<int>(std::floor((T - 0.2 * d) / a));
  if (nx < 1 || ny < 1) throw InputError(sc.path + ": [surcharge] bead_diameter too large for the space beside the foundation");
  dem::Rng rng(sc.seed ^ 0x5eedbeadULL);
  std::vector<dem::Vec3> sites;
  for (int side = 0; side < 2; ++side) {
    for (int k = 0; k < per_side; ++k) {
      const int layer = k / (nx * ny), q = k % (nx * ny);
      const int ix = q / ny, iy = q % ny;
      const double off = x_in + (ix + 0.5) * a;
      const double x = side == 0 ? xc - off : xc + off;
      sites.emplace_back(x + rng.uniform(-0.05, 0.05) * d, 0.6 * d + iy * a + rng.uniform(-0.05, 0.05) * d,
                         top + 0.6 * d + layer * a);
    }
  }
  double zmax = 0;
  for (const auto& p : sites) zmax = std::max(zmax, p.z() + 0.5 * d);
  if (zmax > sc.box.height)
    throw InputError(sc.path + ": [surcharge] the beads reach z = " + std::to_string(zmax) +
                     " m, above [box] height; raise the box height or use bigger beads");
  const int n0 = s.n;
  dem::grow_state(s, n0 + static_cast<int>(sites.size()));
  for (std::size_t k = 0; k < sites.size(); ++k)
    dem::set_particle(m, s, n0 + static_cast<int>(k), max_id + 1 + static_cast<int>(k), mat, 0.5 * d, sites[k]);
  dem::update_derived(s);
  r.left = r.right = per_side;
  r.force_per_grain_left = r.force_per_grain_right = bead_mass * sc.gravity;
  return r;
}
}  // namespace

SurchargeReport apply_surcharge(const Scenario& sc, const dem::Model& m, dem::State& s) {
  SurchargeReport r;
  if (sc.surcharge.mode == "none" || !sc.foundation.enabled) return r;
  if (sc.surcharge.mode == "beads") return pour_beads(sc, m, s);
  const double W = sc.box.width, T = sc.box.thickness, B = sc.foundation.width;
  const double xc = 0.5 * W;
  double dsum = 0;
  for (int i = 0; i < s.n; ++i) dsum += 2 * s.radius[i];
  const double d = dsum / s.n;
  const int nxb = std::max(1, static_cast<int>(W / d)), nyb = std::max(1, static_cast<int>(T / d));
  std::map<std::pair<int, int>, int> best;
  for (int i = 0; i < s.n; ++i) {
    if (std::fabs(s.x(0, i) - xc) <= 0.5 * B + 0.5 * d) continue;
    const std::pair<int, int> k{std::min(nxb - 1, static_cast<int>(s.x(0, i) / W * nxb)),
                                std::min(nyb - 1, static_cast<int>(s.x(1, i) / T * nyb))};
    auto it = best.find(k);
    if (it == best.end() || s.x(2, i) > s.x(2, it->second)) best[k] = i;
  }
  std::vector<int> left, right;
  for (const auto& [k, i] : best) (s.x(0, i) < xc ? left : right).push_back(i);
  const double area = 0.5 * (W - B) * T;
  r.left = static_cast<int>(left.size());
  r.right = static_cast<int>(right.size());
  if (r.left == 0 || r.right == 0) throw InputError(sc.path + ": [surcharge] no grains found beside the foundation");
  r.force_per_grain_left = sc.surcharge.pressure * area / r.left;
  r.force_per_grain_right = sc.surcharge.pressure * area / r.right;
  for (int i : left) s.external_force(2, i) = -r.force_per_grain_left;
  for (int i : right) s.external_force(2, i) = -r.force_per_grain_right;
  (void)m;
  return r;
}

double lubrication_cap_viscosity(const Scenario& sc) {
  const dem::Model m = build_model(sc);
  const dem::Material& g = m.materials.material(material_id(m, sc.grains.material));
  // a bed whose step is set from its imported grains has no step yet: no cap is known before it is read
  if (!(m.dt > 0) || !(sc.grains.diameter_min > 0)) return std::numeric_limits<double>::infinity();
  return dem::lubrication_cap_viscosity(0.5 * sc.grains.diameter_min, g.density, m.dt, sc.effects.lubrication_min_gap);
}

}  // namespace demlab::scn
