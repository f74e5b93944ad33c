// The kinematics of one contact, computed once and handed to every sub-model of the contact law.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

#include <cmath>

namespace demlab::dem {

using Vec3 = Eigen::Vector3d;

// A plain 3-vector for the per-contact arithmetic. Eigen's fixed-size Vector3d spends about a tenth
// of the force pass in SSE shuffles for 3-element operations (callgrind); scalar code is shorter.
// Converts to and from Vec3, so callers keep using Eigen.
struct V3 {
  double x = 0, y = 0, z = 0;
  V3() = default;
  constexpr V3(double a, double b, double c) : x(a), y(b), z(c) {}
  V3(const Vec3& v) : x(v.x()), y(v.y()), z(v.z()) {}  // NOLINT: implicit by design
  template <class Derived>
  V3(const Eigen::MatrixBase<Derived>& v) : x(v(0)), y(v(1)), z(v(2)) {}  // NOLINT: columns of Matrix3Xd
  operator Vec3() const { return Vec3(x, y, z); }  // NOLINT
  double operator[](int c) const { return c == 0 ? x : (c == 1 ? y : z); }
  V3& operator+=(const V3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  V3& operator-=(const V3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  V3& operator*=(double k) { x *= k; y *= k; z *= k; return *this; }
  double dot(const V3& o) const { return x * o.x + y * o.y + z * o.z; }
  V3 cross(const V3& o) const { return {y * o.z - z * o.y, z * o.x - x * o.z, x * o.y - y * o.x}; }
  double squaredNorm() const { return x * x + y * y + z * z; }
  double norm() const { return std::sqrt(squaredNorm()); }
  static V3 Zero() { return {0, 0, 0}; }
};
inline V3 operator+(V3 a, const V3& b) { return a += b; }
inline V3 operator-(V3 a, const V3& b) { return a -= b; }
inline V3 operator-(const V3& a) { return {-a.x, -a.y, -a.z}; }
inline V3 operator*(double k, const V3& a) { return {k * a.x, k * a.y, k * a.z}; }
inline V3 operator*(const V3& a, double k) { return {a.x * k, a.y * k, a.z * k}; }
inline V3 operator/(const V3& a, double k) { return {a.x / k, a.y / k, a.z / k}; }

// Geometry and relative motion of a contact between body i (always a sphere) and body j (a sphere, or
// a wall/foundation taken as a sphere of infinite radius and mass). contact-model.md §0 and §4.
struct PairGeometry {
  V3 n;                // unit normal, from j towards i [-]
  double delta;        // overlap R_i + R_j - r (> 0 in contact) [m]
  double r_eff;        // effective radius R* (R_i for walls) [m]
  double m_eff;        // effective mass m* (m_i for walls) [kg]
  double c_i;          // lever arm R_i - delta/2 [m]
  double c_j;          // lever arm R_j - delta/2 (0 for walls) [m]
  double vn;           // normal relative velocity (v_i - v_j).n, < 0 while approaching [m/s]
  V3 v_tr;             // relative tangential velocity at the contact point [m/s]
  V3 w_roll;           // relative angular velocity used by rolling models [rad/s]
};

// Effective radius and mass of a pair: R* = R_i R_j/(R_i + R_j), m* = m_i m_j/(m_i + m_j).
inline double effective_radius(double ri, double rj) { return ri * rj / (ri + rj); }
inline double effective_mass(double mi, double mj) { return mi * mj / (mi + mj); }

// Builds the geometry of a sphere-sphere contact. d = x_i - x_j, r = |d| (> 0), overlap > 0;
// r_eff and m_eff as effective_radius/effective_mass (precomputed per listed pair by the caller).
inline PairGeometry sphere_sphere_geometry(const V3& d, double r, double ri, double rj, double r_eff,
                                           double m_eff, const V3& vi, const V3& vj, const V3& wi,
                                           const V3& wj) {
  PairGeometry g;
  const double rinv = 1.0 / r;
  g.n = d * rinv;
  g.delta = ri + rj - r;
  g.r_eff = r_eff;
  g.m_eff = m_eff;
  g.c_i = ri - 0.5 * g.delta;
  g.c_j = rj - 0.5 * g.delta;
  const V3 vr = vi - vj;
  g.vn = vr.dot(g.n);
  const V3 vt = vr - g.vn * g.n;
  // contact-point velocity: v_t + n x (c_i w_i + c_j w_j)  (LIGGGHTS surface_model_default.h)
  g.v_tr = vt + g.n.cross(g.c_i * wi + g.c_j * wj);
  g.w_roll = wi - wj;
  return g;
}

// Builds the geometry of a sphere against a rigid surface (plane, box face, edge or corner).
// n points from the surface towards the sphere centre, dist = centre-to-surface distance (< R).
// v_wall is the surface velocity at the contact (0 for fixed walls).
inline PairGeometry sphere_wall_geometry(const V3& n, double dist, double ri, double mi,
                                         const V3& vi, const V3& wi, const V3& v_wall) {
  PairGeometry g;
  g.n = n;
  g.delta = ri - dist;
  g.r_eff = ri;
  g.m_eff = mi;
  g.c_i = ri - 0.5 * g.delta;
  g.c_j = 0.0;
  const V3 vr = vi - v_wall;
  g.vn = vr.dot(n);
  const V3 vt = vr - g.vn * n;
  g.v_tr = vt + n.cross(g.c_i * wi);
  // LIGGGHTS wall rolling uses w = (R - delta/2)/(R - delta) * omega_i (contact-model.md §3).
  g.w_roll = (g.c_i / dist) * wi;
  return g;
}

}  // namespace demlab::dem
