// Cohesion sub-model: simplified JKR (LIGGGHTS `cohesion sjkr`, cohesion_model_sjkr.h; science.md 7).
//
// An attraction F = -k A along the normal of a touching contact, A the area where the undeformed
// spheres overlap: k [J/m^3] is the cohesion energy density. LIGGGHTS evaluates it after the normal
// model and before the tangential one; with its default `tangential_reduce off` the attraction is not
// added to the normal force that the Coulomb cap and the rolling models see (checked against LIGGGHTS
// by the golden cases h_pair_sjkr and i_wall_sjkr_cdt). The area is a property of the surfaces, so the
// caller computes it once (pair_area, plane_area) and hands it over.
#pragma once

#include <algorithm>

namespace demlab::dem {

struct NoCohesion {
  static constexpr bool kActive = false;
  static double force(double /*energy_density*/, double /*area*/) { return 0.0; }
};

struct SjkrCohesion {
  static constexpr bool kActive = true;
  static constexpr double kPi = 3.14159265358979323846;
  // signed normal force (negative = attractive) [N]
  static double force(double energy_density, double area) { return -energy_density * area; }
  // lens between spheres of radii ri, rj at centre distance r < ri + rj: the disk where their
  // undeformed surfaces intersect (cohesion_model_sjkr.h) [m^2]
  static double pair_area(double r, double ri, double rj) {
    return -kPi / 4.0 * ((r - ri - rj) * (r + ri - rj) * (r - ri + rj) * (r + ri + rj)) / (r * r);
  }
  // a sphere of radius ri whose centre is at distance d < ri from a plane: pi (ri^2 - d^2) [m^2]
  static double plane_area(double d, double ri) { return kPi * std::max(ri * ri - d * d, 0.0); }
};

}  // namespace demlab::dem
