// The kinematics of one contact, computed once and handed to every sub-model of the contact law.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace demlab::dem {

using Vec3 = Eigen::Vector3d;

// Geometry and relative motion of a contact between body i (always a sphere) and body j (a sphere, or
// a wall/foundation taken as a sphere of infinite radius and mass). contact-model.md §0 and §4.
struct PairGeometry {
  Vec3 n;              // unit normal, from j towards i [-]
  double delta;        // overlap R_i + R_j - r (> 0 in contact) [m]
  double r_eff;        // effective radius R* (R_i for walls) [m]
  double m_eff;        // effective mass m* (m_i for walls) [kg]
  double c_i;          // lever arm R_i - delta/2 [m]
  double c_j;          // lever arm R_j - delta/2 (0 for walls) [m]
  double vn;           // normal relative velocity (v_i - v_j).n, < 0 while approaching [m/s]
  Vec3 v_tr;           // relative tangential velocity at the contact point [m/s]
  Vec3 w_roll;         // relative angular velocity used by rolling models [rad/s]
};

// Builds the geometry of a sphere-sphere contact. d = x_i - x_j, r = |d| (> 0), overlap > 0.
inline PairGeometry sphere_sphere_geometry(const Vec3& d, double r, double ri, double rj, double mi,
                                           double mj, const Vec3& vi, const Vec3& vj, const Vec3& wi,
                                           const Vec3& wj) {
  PairGeometry g;
  const double rinv = 1.0 / r;
  g.n = d * rinv;
  g.delta = ri + rj - r;
  g.r_eff = ri * rj / (ri + rj);
  g.m_eff = mi * mj / (mi + mj);
  g.c_i = ri - 0.5 * g.delta;
  g.c_j = rj - 0.5 * g.delta;
  const Vec3 vr = vi - vj;
  g.vn = vr.dot(g.n);
  const Vec3 vt = vr - g.vn * g.n;
  // contact-point velocity: v_t + n x (c_i w_i + c_j w_j)  (LIGGGHTS surface_model_default.h)
  g.v_tr = vt + g.n.cross(g.c_i * wi + g.c_j * wj);
  g.w_roll = wi - wj;
  return g;
}

// Builds the geometry of a sphere against a rigid surface (plane, box face, edge or corner).
// n points from the surface towards the sphere centre, dist = centre-to-surface distance (< R).
// v_wall is the surface velocity at the contact (0 for fixed walls).
inline PairGeometry sphere_wall_geometry(const Vec3& n, double dist, double ri, double mi,
                                         const Vec3& vi, const Vec3& wi, const Vec3& v_wall) {
  PairGeometry g;
  g.n = n;
  g.delta = ri - dist;
  g.r_eff = ri;
  g.m_eff = mi;
  g.c_i = ri - 0.5 * g.delta;
  g.c_j = 0.0;
  const Vec3 vr = vi - v_wall;
  g.vn = vr.dot(n);
  const Vec3 vt = vr - g.vn * n;
  g.v_tr = vt + n.cross(g.c_i * wi);
  // LIGGGHTS wall rolling uses w = (R - delta/2)/(R - delta) * omega_i (contact-model.md §3).
  g.w_roll = (g.c_i / dist) * wi;
  return g;
}

}  // namespace demlab::dem
