// The mutable state of a DEM run: the only thing a step changes (see model.hpp).
// Hot per-particle arrays are struct-of-arrays, 3 x n column-major Eigen matrices; bookkeeping
// (ids, contact lists, counters) is kept apart.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/model.hpp"

namespace demlab::dem {

// Half Verlet list in CSR form, with the contact history of every listed pair. Row i holds the
// neighbours j > i within R_i + R_j + skin at the last build, ascending in j. History is zero for pairs
// that are not touching (LIGGGHTS surfacesClose), and survives rebuilds for pairs that stay listed.
struct PairList {
  std::vector<int> row;          // row offsets (n + 1)
  std::vector<int> col;          // neighbour index j per pair (npairs)
  std::vector<double> shear;     // tangential displacement xi per pair [m] (3 x npairs)
  std::vector<double> roll;      // EPSD2 spring torque per pair [N m] (3 x npairs, or empty)
  std::vector<double> creep;     // relaxed part q of u = delta^1.5 per pair [m^1.5] (npairs, or empty)
  int size() const { return static_cast<int>(col.size()); }
};

// Candidate particles of one rigid surface (a wall or the foundation), with their contact history.
struct SurfaceList {
  std::vector<int> idx;          // particle indices, ascending
  std::vector<double> shear;     // [m] (3 x entries)
  std::vector<double> roll;      // [N m] (3 x entries, or empty)
  std::vector<double> creep;     // [m^1.5] (entries, or empty)
  int size() const { return static_cast<int>(idx.size()); }
};

// Numerical trouble counted in the step loop, never thrown (MuJoCo mj_warning).
struct Warnings {
  std::int64_t excess_overlap = 0;   // contacts with overlap/R above Model::overlap_warn_fraction
  int excess_overlap_first = -1;     // particle id of the first such contact
  double max_overlap_ratio = 0.0;    // largest overlap/R seen since the last reset [-]
  std::int64_t left_box = 0;         // particle-steps outside the domain bounds
  int left_box_first = -1;           // particle id
  std::int64_t non_finite = 0;       // particles whose position or velocity became NaN/inf
  int non_finite_first = -1;         // particle id
  std::int64_t inside_foundation = 0;// particles whose centre entered the foundation block
  int inside_foundation_first = -1;  // particle id
  bool any() const { return excess_overlap || left_box || non_finite || inside_foundation; }
};

struct FoundationState {
  double z = 0.0;              // base height [m]
  double vz = 0.0;             // vertical velocity [m/s]
  double target_force = 0.0;   // applied downward load p*A (own weight added on top) [N]
  Vec3 grain_force{0, 0, 0};   // total force of the grains on the foundation [N]
  double base_force = 0.0;     // upward force of the grains on the base face [N]
  double side_force = 0.0;     // vertical force of the grains on the side faces [N]
  double z_at_build = 0.0;     // z at the last neighbour build [m]
};

struct State {
  int n = 0;                       // number of particles
  Eigen::Matrix3Xd x;              // position [m] (3 x n)
  Eigen::Matrix3Xd v;              // velocity [m/s] (3 x n)
  Eigen::Matrix3Xd omega;          // angular velocity [rad/s] (3 x n)
  Eigen::Matrix3Xd force;          // total force of the last evaluation [N] (3 x n)
  Eigen::Matrix3Xd torque;         // total torque of the last evaluation [N m] (3 x n)
  Eigen::Matrix3Xd external_force; // constant applied force, e.g. a surcharge dead load [N] (3 x n)
  Eigen::VectorXd radius;          // [m] (n)
  Eigen::VectorXd mass;            // [kg] (n)
  Eigen::VectorXd inv_mass;        // 1/m [1/kg] (n)
  Eigen::VectorXd inv_inertia;     // 1/(2/5 m R^2) [1/(kg m^2)] (n)
  std::vector<int> material;       // material id (n)
  std::vector<int> id;             // stable particle id (n), as in imported dumps

  Eigen::Matrix3Xd x_at_build;     // positions at the last neighbour build [m] (3 x n)
  PairList pairs;                  // particle-particle candidates and history
  std::vector<SurfaceList> walls;  // one list per Model::walls entry
  SurfaceList foundation_contacts; // foundation candidates and history
  FoundationState foundation;

  double time = 0.0;               // simulated time [s]
  std::int64_t step = 0;           // steps taken
  std::int64_t neighbor_builds = 0;// neighbour list builds
  bool lists_valid = false;        // false until the first build, and after particles change
  Warnings warnings;
};

// Adds particles. Radius, mass and material are taken as given (mass typically 4/3 pi R^3 rho).
// Invalidates the neighbour lists.
void resize_state(State& s, int n);
void set_particle(const Model& m, State& s, int i, int id, int material, double radius, const Vec3& x);
// Recomputes inv_mass and inv_inertia from mass and radius.
void update_derived(State& s);
// Grows the state to n particles, keeping the first s.n as they are (new ones zeroed).
void grow_state(State& s, int n);

}  // namespace demlab::dem
