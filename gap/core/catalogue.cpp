// The candidate catalogue: every effect and calibrated parameter the diagnosis can switch on, with
// its range, screening magnitude and selftest draw range, as scenario overrides (docs/gap.md lists them).
// Ranges are physical bounds of the model, not tuned to any data set.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "core/gap.hpp"
#include "scenario/scenario.hpp"

namespace demlab::gap {

std::string toml_float(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", v);
  std::string s = b;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a TOML float, not an integer
  return s;
}

namespace {

std::string lit(double v) { return toml_float(v); }

using Overrides = std::vector<std::pair<std::string, std::string>>;

Candidate make(const std::string& name, const std::string& kind, const std::string& unit, const std::string& key) {
  Candidate c;
  c.name = name;
  c.kind = kind;
  c.unit = unit;
  c.key = key;
  return c;
}

}  // namespace

const std::vector<std::string>& vocabulary() {
  static const std::vector<std::string> v = {"rolling_resistance", "buoyancy",      "fluid_drag", "adhesion",
                                             "viscoelastic_creep", "polydispersity", "loading_rate", "friction",
                                             "wall_friction",      "stiffness",      "restitution", "none",
                                             "unexplained"};
  return v;
}

std::vector<Candidate> catalogue(const scn::Scenario& sc) {
  const std::string g = sc.grains.material;
  double rho = 0, young = 0;
  for (const auto& m : sc.materials)
    if (m.name == g) rho = m.density, young = m.youngs_modulus;
  // the pairs of the grains with everything they touch
  std::set<std::string> walls = {sc.box.bottom, sc.box.left, sc.box.right, sc.box.front, sc.box.back};
  std::vector<std::string> grain_pairs;
  double mu = 0, e = 0, mu_w = 0;
  int n_w = 0;
  for (const auto& it : sc.interactions) {
    if (it.a != g && it.b != g) continue;
    const std::string other = it.a == g ? it.b : it.a;
    grain_pairs.push_back(it.a + "/" + it.b);
    if (other == g) mu = it.friction, e = it.restitution;
    if (other != g && walls.count(other)) mu_w += it.friction, ++n_w;
  }
  if (n_w) mu_w /= n_w;
  std::vector<std::string> wall_pairs;
  for (const auto& it : sc.interactions)
    if ((it.a == g && walls.count(it.b)) || (it.b == g && walls.count(it.a))) wall_pairs.push_back(it.a + "/" + it.b);
  const double dt = sc.time.step;
  const double chunk_time = static_cast<double>(sc.hold.chunk_steps) * (dt > 0 ? dt : 1e-5);
  const double d_mean = 0.5 * (sc.grains.diameter_min + sc.grains.diameter_max);
  const double spread0 = (sc.grains.diameter_max - sc.grains.diameter_min) / (sc.grains.diameter_max + sc.grains.diameter_min);
  // Rolling resistance as the paper and LIGGGHTS model it (`rolling_friction cdt`) unless the base names
  // its own model. The two differ in more than magnitude: CDT's torque flips with the spin, so a loaded
  // bed jitters and a hold takes 20-30 chunks on the reduced box (LIGGGHTS and demlab alike, mu_r = 0.1),
  // where EPSD2's spring holds in 3; an observation's hold times tell them apart (docs/gap.md).
  const std::string rolling_model = sc.rolling_model == "none" ? "cdt" : sc.rolling_model;

  std::vector<Candidate> c;
  {
    Candidate x = make("rolling_resistance", "effect", "-", "[contact] rolling_model = " + rolling_model + ", rolling_friction of every grain pair");
    double mu_r0 = 0;
    for (const auto& it : sc.interactions)
      if (it.a == g && it.b == g) mu_r0 = sc.rolling_model == "none" ? 0.0 : it.rolling_friction;
    x.baseline = mu_r0;
    x.lo = 0;
    x.hi = 0.3;
    x.screen = mu_r0 + 0.1;
    x.trial_lo = 0.08, x.trial_hi = 0.2;
    x.overrides = [=](double v) {
      Overrides o{{"contact.rolling_model", "\"" + rolling_model + "\""}};
      for (const auto& p : grain_pairs) o.push_back({"interaction." + p + ".rolling_friction", lit(v)});
      return o;
    };
    c.push_back(x);
  }
  {
    Candidate x = make("buoyancy", "effect", "kg/m^3", "[effects] fluid_density");
    x.baseline = sc.effects.fluid_density;
    x.lo = 0, x.hi = 0.9 * rho;
    x.screen = x.baseline + 0.4 * rho;
    x.trial_lo = 0.3 * rho, x.trial_hi = 0.6 * rho;
    x.overrides = [](double v) { return Overrides{{"effects.fluid_density", lit(v)}}; };
    c.push_back(x);
  }
  {
    Candidate x = make("fluid_drag", "effect", "Pa s", "[effects] fluid_viscosity (Stokes drag + lubrication)");
    x.baseline = sc.effects.fluid_viscosity;
    // the range stops where the lubrication of the smallest grains reaches its stability cap: beyond it
    // the drag no longer follows eta but the step, so a fitted "viscosity" there would be an artefact
    // (1.2 Pa s on scenarios/quick.toml; docs/gap.md)
    x.lo = 0, x.hi = std::min(2.0, scn::lubrication_cap_viscosity(sc));
    x.screen = x.baseline + std::min(0.5, 0.5 * x.hi);
    x.trial_lo = std::min(0.3, 0.25 * x.hi), x.trial_hi = std::min(1.0, 0.85 * x.hi);
    x.overrides = [](double v) { return Overrides{{"effects.fluid_viscosity", lit(v)}}; };
    c.push_back(x);
  }
  {
    Candidate x = make("adhesion", "effect", "J/m^3", "[effects] cohesion_energy_density (SJKR)");
    x.baseline = sc.effects.cohesion_energy_density;
    x.lo = 0, x.hi = 1e6;
    x.screen = x.baseline + 1e5;
    x.trial_lo = 5e4, x.trial_hi = 2e5;
    x.overrides = [](double v) { return Overrides{{"effects.cohesion_energy_density", lit(v)}}; };
    c.push_back(x);
  }
  {
    Candidate x = make("viscoelastic_creep", "effect", "-", "[effects] creep_fraction (tau = creep_time)");
    x.baseline = sc.effects.creep_fraction;
    x.lo = 0, x.hi = 0.8;
    x.screen = x.baseline + 0.3;
    x.trial_lo = 0.2, x.trial_hi = 0.5;
    x.overrides = [](double v) { return Overrides{{"effects.creep_fraction", lit(v)}}; };
    c.push_back(x);
  }
  if (sc.grains.source == "lattice" && d_mean > 0) {
    Candidate x = make("polydispersity", "effect", "-", "[grains] diameter_min/max = d_mean (1 -/+ s)");
    x.baseline = spread0;
    x.lo = 0, x.hi = 0.3;
    x.screen = std::min(x.hi, spread0 + 0.15);
    x.trial_lo = std::min(x.hi, spread0 + 0.1), x.trial_hi = std::min(x.hi, spread0 + 0.22);
    const double spacing0 = sc.grains.lattice_spacing;
    const dem::LatticeSpec lattice = scn::lattice_spec(sc);
    const double insertion0 = sc.grains.insertion_height, box0 = sc.box.height;
    x.overrides = [=](double s) {
      const double dmin = d_mean * (1 - s), dmax = d_mean * (1 + s), spacing = std::max(spacing0, 1.04 * dmax);
      Overrides o{{"grains.diameter_min", lit(dmin)}, {"grains.diameter_max", lit(dmax)}, {"grains.lattice_spacing", lit(spacing)}};
      // a wider spread means larger grains on a coarser lattice, which may no longer fit under the
      // insertion height: raise it (and the box top) to what that lattice needs, with 2 % to spare
      dem::LatticeSpec l = lattice;
      l.d_min = dmin, l.d_max = dmax, l.spacing_x = spacing;
      const double top = dem::lattice_top(l);
      if (top > insertion0) {
        o.push_back({"grains.insertion_height", lit(1.02 * top)});
        if (1.02 * top > box0) o.push_back({"box.height", lit(1.02 * top)});
      }
      return o;
    };
    c.push_back(x);
  }
  {
    Candidate x = make("loading_rate", "effect", "kPa/s", "[loading] rate_kPa_per_s (simulated time)");
    // the screening rate holds a coarse step for 5 chunks (the quasi-static holds take 10-60)
    const double r5 = sc.loading.coarse_step_kPa / (5.0 * chunk_time);
    x.baseline = sc.loading.rate_kPa_per_s;
    x.lo = 0, x.hi = 4 * r5;
    x.screen = x.baseline > 0 ? 1.5 * x.baseline : r5;
    x.trial_lo = 0.6 * r5, x.trial_hi = 2 * r5;
    x.overrides = [](double v) { return Overrides{{"loading.rate_kPa_per_s", lit(v)}}; };
    c.push_back(x);
  }
  {
    Candidate x = make("friction", "parameter", "-", "[[interaction]] " + g + "/" + g + " friction");
    x.baseline = mu;
    x.lo = 0.05, x.hi = 1.2;
    x.screen = mu - 0.15;
    x.trial_lo = mu - 0.25, x.trial_hi = mu - 0.1;
    x.overrides = [=](double v) { return Overrides{{"interaction." + g + "/" + g + ".friction", lit(v)}}; };
    c.push_back(x);
  }
  if (!wall_pairs.empty()) {
    Candidate x = make("wall_friction", "parameter", "-", "[[interaction]] friction of the grains on the box walls");
    x.baseline = mu_w;
    x.lo = 0.0, x.hi = 1.0;
    x.screen = std::max(0.0, mu_w - 0.3);
    x.trial_lo = std::max(0.0, mu_w - 0.45), x.trial_hi = std::max(0.0, mu_w - 0.25);
    x.overrides = [=](double v) {
      Overrides o;
      for (const auto& p : wall_pairs) o.push_back({"interaction." + p + ".friction", lit(v)});
      return o;
    };
    c.push_back(x);
  }
  {
    Candidate x = make("stiffness", "parameter", "Pa", "[[material]] " + g + " youngs_modulus");
    x.baseline = young;
    x.lo = 0.2 * young, x.hi = 3.0 * young;
    x.screen = 0.6 * young;
    x.trial_lo = 0.4 * young, x.trial_hi = 0.7 * young;
    x.overrides = [=](double v) {
      Overrides o{{"material." + g + ".youngs_modulus", lit(v)}};
      if (dt > 0 && v > young) o.push_back({"time.step", lit(dt * std::sqrt(young / v))});  // keep dt / T_R
      return o;
    };
    c.push_back(x);
  }
  {
    Candidate x = make("restitution", "parameter", "-", "[[interaction]] " + g + "/" + g + " restitution");
    x.baseline = e;
    x.lo = 0.1, x.hi = 0.95;
    x.screen = e > 0.4 ? e - 0.35 : e + 0.35;
    x.trial_lo = e > 0.4 ? 0.1 : e + 0.25, x.trial_hi = e > 0.4 ? e - 0.3 : 0.9;
    x.overrides = [=](double v) { return Overrides{{"interaction." + g + "/" + g + ".restitution", lit(v)}}; };
    c.push_back(x);
  }
  for (auto& x : c) {
    x.screen = std::clamp(x.screen, x.lo, x.hi);
    x.trial_lo = std::clamp(x.trial_lo, x.lo, x.hi);
    x.trial_hi = std::clamp(x.trial_hi, x.trial_lo, x.hi);
  }
  return c;
}

}  // namespace demlab::gap
