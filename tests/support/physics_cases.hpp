// Helpers for the physics verification suite (tests/physics/): closed-form Hertz impact analytics, an
// independent RK4 integrator of the LIGGGHTS normal law, single-impact drivers for sphere-plane and
// sphere-sphere cases, energy/momentum bookkeeping and a state hash.
//
// Everything here is written from the formulas in docs/reference/contact-model.md and
// science.md §4.1, not from the solver's headers, so that a test compares two independent
// implementations (the analytic side never calls solver/core/contact/*).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"
#include "support/test_model.hpp"

// Readable test-parameter names in gtest output (found by ADL in the types' namespace).
namespace demlab::dem {
inline void PrintTo(const Material& m, std::ostream* os) { *os << m.name; }
inline void PrintTo(RollingModelKind k, std::ostream* os) { *os << rolling_model_name(k); }
}  // namespace demlab::dem

namespace demlab::test::phys {

using dem::Vec3;

// ---------------------------------------------------------------------------------------------
// Material mixing, restated independently (contact-model.md §0).
inline double y_star(const dem::Material& a, const dem::Material& b) {
  return 1.0 / ((1.0 - a.poisson * a.poisson) / a.youngs + (1.0 - b.poisson * b.poisson) / b.youngs);
}
inline double g_star(const dem::Material& a, const dem::Material& b) {
  const auto c = [](const dem::Material& m) { return 2.0 * (2.0 - m.poisson) * (1.0 + m.poisson) / m.youngs; };
  return 1.0 / (c(a) + c(b));
}
inline double beta_of(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}
inline double sphere_mass(double r, double rho) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * rho; }

// A wall material 1000x stiffer than the sphere, same Poisson ratio: the "rigid plane" of the Yade
// Chung-Ooi scripts (science.md §4.2). Its density is irrelevant (walls have no mass).
inline dem::Material rigid_wall_for(const dem::Material& sphere) {
  return {sphere.name + "_rigid_wall", 1000.0 * sphere.youngs, sphere.poisson, 0.0};
}

// ---------------------------------------------------------------------------------------------
// Elastic Hertz impact at relative normal speed v (science.md §4.1). The duration uses the exact
// constant t_c = 2 delta_max/v * int_0^1 (1 - x^{5/2})^{-1/2} dx = 2.94332 delta_max/v, which equals the
// quoted 2.868 (m*^2/(R* E*^2 v))^{1/5} to 1e-4.
struct HertzImpact {
  double delta_max;  // peak overlap [m]
  double f_max;      // peak force [N]
  double t_c;        // contact duration [s]
};
inline HertzImpact hertz_impact(double y_eff, double r_eff, double m_eff, double v) {
  HertzImpact h;
  h.delta_max = std::pow(15.0 * m_eff * v * v / (16.0 * y_eff * std::sqrt(r_eff)), 0.4);
  h.f_max = 4.0 / 3.0 * y_eff * std::sqrt(r_eff) * std::pow(h.delta_max, 1.5);
  const double a = 2.5;  // int_0^1 (1 - x^a)^{-1/2} dx = Gamma(1/a) Gamma(1/2) / (a Gamma(1/a + 1/2))
  const double integral = std::tgamma(1.0 / a) * std::sqrt(std::numbers::pi) / (a * std::tgamma(1.0 / a + 0.5));
  h.t_c = 2.0 * integral * h.delta_max / v;
  return h;
}

// Force-weighted mean overlap of an elastic Hertz impact, as a fraction of delta_max:
//   <delta>_F / delta_max = int x^{5/2} dt / int x^{3/2} dt = B(7/5, 1/2) / B(1, 1/2) = 0.81757
// (x = delta/delta_max, dt ~ dx / sqrt(1 - x^{5/2}) from energy conservation). The LIGGGHTS lever arm
// of the tangential force is R - delta/2, so a sliding contact's angular impulse is mu N (R - 0.409 delta_max).
inline double hertz_mean_overlap_fraction() {
  const double b = std::tgamma(1.4) * std::tgamma(0.5) / std::tgamma(1.9);  // B(7/5, 1/2)
  return b / 2.0;                                                            // B(1, 1/2) = 2
}

// ---------------------------------------------------------------------------------------------
// Independent reference for the normal restitution the LIGGGHTS law really gives: the 1-DOF ODE
//   m* d'' = -(k_n d + gamma_n d'),  k_n d = 4/3 Y* sqrt(R*) d^{3/2},
//   gamma_n = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R* d) m*)
// (d = overlap, d' = -v_n), integrated with classical RK4 from d = 0, d' = v until the surfaces
// separate (d back to 0). With clamp = false (limitForce off, the LIGGGHTS default) the attractive
// tail near the end of the contact is included; clamp = true is `limitForce on` (F_n >= 0).
// Returns e = -d'_end / v.
struct RestitutionReference {
  double e;        // rebound ratio [-]
  double t_c;      // contact duration [s]
  double f_min;    // most attractive normal force seen (<= 0 if the tail is attractive) [N]
};
inline RestitutionReference rk4_restitution(double y_eff, double r_eff, double m_eff, double beta,
                                            double v, double h, bool clamp = false) {
  const double kel = 4.0 / 3.0 * y_eff * std::sqrt(r_eff);
  const double kd = -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2.0 * y_eff * std::sqrt(r_eff) * m_eff);
  auto force = [&](double d, double dd) {  // normal force on the sphere along n (repulsive > 0)
    if (d <= 0.0) return 0.0;
    const double f = kel * std::pow(d, 1.5) + kd * std::pow(d, 0.25) * dd;
    return clamp ? std::max(f, 0.0) : f;
  };
  double d = 0.0, dd = v, t = 0.0, fmin = 0.0;
  for (long k = 0; k < 100000000L; ++k) {
    const double k1d = dd, k1v = -force(d, dd) / m_eff;
    const double k2d = dd + 0.5 * h * k1v, k2v = -force(d + 0.5 * h * k1d, dd + 0.5 * h * k1v) / m_eff;
    const double k3d = dd + 0.5 * h * k2v, k3v = -force(d + 0.5 * h * k2d, dd + 0.5 * h * k2v) / m_eff;
    const double k4d = dd + h * k3v, k4v = -force(d + h * k3d, dd + h * k3v) / m_eff;
    const double dn = d + h / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d);
    const double ddn = dd + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (dn <= 0.0 && k > 0) {
      // separation inside this step: the force vanishes at d = 0 (both terms ~ d^{1/4} or faster), so
      // the velocity is interpolated linearly to the crossing.
      const double s = d / (d - dn);
      return {-(dd + s * (ddn - dd)) / v, t + s * h, fmin};
    }
    d = dn;
    dd = ddn;
    t += h;
    fmin = std::min(fmin, force(d, dd));
  }
  return {std::nan(""), t, fmin};
}

// ---------------------------------------------------------------------------------------------
// Single-impact drivers.

// Time series bookkeeping of one contact, with the contact start/end found by linear interpolation of
// the overlap between steps (so the duration error is O(dt^2), not O(dt)).
struct ImpactRecord {
  double peak_force = 0.0;     // max |F| on particle 0 during contact [N]
  double peak_overlap = 0.0;   // max overlap [m]
  double t_start = -1.0;       // interpolated time the overlap became > 0 [s]
  double t_end = -1.0;         // interpolated time the overlap returned to 0 [s]
  double max_hertz_misfit = 0.0;  // max | |F| - 4/3 Y* sqrt(R*) d^{3/2} | / F_peak, only if y_eff given
  double min_normal_force = 0.0;  // most negative normal force seen [N]
  long steps = 0;
  bool ended = false;
  double duration() const { return t_end - t_start; }
};

// Advances until the overlap, computed by `overlap(s)`, has been positive and returned to <= 0, or
// max_steps. normal_force(s) is the signed normal contact force on particle 0 (repulsive > 0).
inline ImpactRecord run_impact(const dem::Model& m, dem::State& s, dem::Workspace& ws,
                               const std::function<double(const dem::State&)>& overlap,
                               const std::function<double(const dem::State&)>& normal_force,
                               long max_steps, double hertz_coeff = 0.0) {
  ImpactRecord r;
  dem::prepare(m, s, ws);
  double prev = overlap(s), prev_t = s.time;
  bool in_contact = prev > 0.0;
  for (long k = 0; k < max_steps; ++k) {
    dem::step(m, s, ws);
    ++r.steps;
    const double d = overlap(s);
    if (!in_contact && d > 0.0) {
      in_contact = true;
      r.t_start = prev_t + (s.time - prev_t) * (-prev) / (d - prev);
    }
    if (in_contact) {
      const double f = s.force.col(0).norm();
      r.peak_force = std::max(r.peak_force, f);
      r.peak_overlap = std::max(r.peak_overlap, d);
      r.min_normal_force = std::min(r.min_normal_force, normal_force(s));
      if (hertz_coeff > 0.0 && d > 0.0)
        r.max_hertz_misfit = std::max(r.max_hertz_misfit, std::fabs(f - hertz_coeff * std::pow(d, 1.5)));
      if (d <= 0.0) {
        r.t_end = prev_t + (s.time - prev_t) * prev / (prev - d);
        r.ended = true;
        break;
      }
    }
    prev = d;
    prev_t = s.time;
  }
  if (r.peak_force > 0.0) r.max_hertz_misfit /= r.peak_force;
  return r;
}

// A sphere of material `mat_sphere` against the plane z = 0 (normal +z) of material `mat_wall`,
// starting a distance `gap` above contact with velocity v0 and spin w0. Gravity is whatever m has.
struct SpherePlaneCase {
  dem::Model model;
  dem::State state;
  dem::Workspace ws;
  double radius = 0.0;
};
inline void setup_sphere_plane(SpherePlaneCase& c, const dem::Material& sphere, const dem::Material& wall,
                               const dem::PairCoefficients& coeff, double radius, double dt, double skin,
                               const Vec3& v0, const Vec3& w0, double gap,
                               dem::RollingModelKind rolling = dem::RollingModelKind::kNone) {
  c.model = make_model({sphere, wall}, coeff, dt, skin);
  c.model.walls.push_back({"bottom", Vec3(0, 0, 1), 0.0, 1});
  c.model.rolling = rolling;
  c.model.validate();
  c.radius = radius;
  dem::resize_state(c.state, 1);
  dem::set_particle(c.model, c.state, 0, 0, 0, radius, Vec3(0, 0, radius + gap));
  dem::update_derived(c.state);
  c.state.v.col(0) = v0;
  c.state.omega.col(0) = w0;
}
inline double plane_overlap(const dem::State& s) { return s.radius[0] - s.x(2, 0); }
inline double plane_normal_force(const dem::State& s) { return s.force(2, 0); }

// ---------------------------------------------------------------------------------------------
// Bookkeeping.

// Elastic energy stored in a Hertz contact of overlap d: int_0^d 4/3 Y* sqrt(R*) x^{3/2} dx.
inline double hertz_energy(double y_eff, double r_eff, double d) {
  return d > 0.0 ? 8.0 / 15.0 * y_eff * std::sqrt(r_eff) * std::pow(d, 2.5) : 0.0;
}

inline double kinetic_energy(const dem::State& s) {
  double e = 0.0;
  for (int i = 0; i < s.n; ++i) {
    e += 0.5 * s.mass[i] * s.v.col(i).squaredNorm();
    e += 0.5 * 0.4 * s.mass[i] * s.radius[i] * s.radius[i] * s.omega.col(i).squaredNorm();
  }
  return e;
}

// FNV-1a, 64 bit, over raw bytes.
inline std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 14695981039346656037ull) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < n; ++k) {
    h ^= p[k];
    h *= 1099511628211ull;
  }
  return h;
}
inline std::uint64_t state_hash(const dem::State& s) {
  std::uint64_t h = fnv1a(s.x.data(), sizeof(double) * s.x.size());
  h = fnv1a(s.v.data(), sizeof(double) * s.v.size(), h);
  return fnv1a(s.omega.data(), sizeof(double) * s.omega.size(), h);
}

inline double rel_err(double value, double reference) { return std::fabs(value / reference - 1.0); }

// Records a value as a gtest property (shows in the XML report) and prints it.
inline void record(const std::string& key, double value) {
  ::testing::Test::RecordProperty(key, std::to_string(value));
}

}  // namespace demlab::test::phys
