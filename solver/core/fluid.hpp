// Forces of an immersion liquid on the grains (science.md 7): buoyancy, Stokes drag on every grain and
// lubrication between close grains. Not contact forces: they act whether or not grains touch, so they
// are kept apart from the contact law, with their own neighbour reach.
#pragma once

#include <algorithm>

#include "core/contact/geometry.hpp"
#include "core/model.hpp"

namespace demlab::dem {

inline constexpr double kFluidPi = 3.14159265358979323846;

// How far beyond touching a pair must be listed for the liquid's forces: lubrication acts on open
// pairs with a gap below lubrication_max_gap, so the pair list's cutoff R_i + R_j + skin grows by it
// and every pair that comes that close before the next build is listed [m].
inline double fluid_reach(const EffectsSpec& fx) { return fx.drag() ? fx.lubrication_max_gap : 0.0; }

// The lubrication coefficient 6 pi eta R*^2 / max(h, min_gap) is capped at m* / (2 dt), the stable limit
// of an explicit step. This is the coefficient between grains of masses mi, mj at step dt.
inline double lubrication_cap(double mi, double mj, double dt) { return 0.5 * mi * mj / (mi + mj) / dt; }

// The viscosity at which two equal grains of radius r and density rho, at the gap min_gap or closer,
// reach that cap. Above it their lubrication no longer grows with eta, so the drag saturates and
// depends on the step [Pa s].
inline double lubrication_cap_viscosity(double r, double rho, double dt, double min_gap) {
  const double mass = rho * 4.0 / 3.0 * kFluidPi * r * r * r, re = 0.5 * r;
  return lubrication_cap(mass, mass, dt) * min_gap / (6.0 * kFluidPi * re * re);
}

// Weight less buoyancy, the applied force, and Stokes drag -6 pi eta r v, -8 pi eta r^3 w on a grain of
// radius r and mass `mass` (f: force [N], t: torque [N m]).
inline void fluid_body_forces(const EffectsSpec& fx, const Vec3& g, double mass, double r, const double* ext,
                              const V3& v, const V3& w, V3& f, V3& t) {
  const double wgt = mass - fx.fluid_density * (4.0 / 3.0 * kFluidPi * r * r * r);
  const double cd = 6.0 * kFluidPi * fx.fluid_viscosity * r, cr = 8.0 * kFluidPi * fx.fluid_viscosity * r * r * r;
  f = V3(ext[0] + wgt * g.x(), ext[1] + wgt * g.y(), ext[2] + wgt * g.z()) - cd * v;
  t = -cr * w;
}

// Lubrication on an open pair at surface gap h (0 <= h < lubrication_max_gap): F = -c v_n along the line
// of centres n (from j to i), c = 6 pi eta R*^2 / max(h, min_gap) capped at m*/(2 dt) (an explicit step
// of a dashpot c is stable for c dt / m* < 2). Returns the force on i [N].
inline V3 lubrication_force(const EffectsSpec& fx, const V3& n, double h, double vn, double r_eff, double mi,
                            double mj, double dt) {
  const double c = std::min(6.0 * kFluidPi * fx.fluid_viscosity * r_eff * r_eff / std::max(h, fx.lubrication_min_gap),
                            lubrication_cap(mi, mj, dt));
  return (-c * vn) * n;
}

}  // namespace demlab::dem
