// Packed per-grain records for the pair rows: what a row reads of each neighbour j, in one place.
//
// A listed neighbour is first screened by distance (position and radius: GrainPos, 32 bytes), and only a
// touching one is evaluated (velocity, spin, mass, material: GrainKin, 64 bytes). In the state's
// struct-of-arrays layout the same reads touch six to seven arrays, each a separate cache line per
// neighbour; here a screened neighbour costs one line and a touching one two. The records are copies of
// the state (State stays the only truth), refreshed by the drift of every step and before the setup
// force evaluation, so the force pass reads exactly the values it read from the state.
#pragma once

#include <vector>

#include "core/state.hpp"

namespace demlab::dem {

struct alignas(32) GrainPos {
  double x, y, z;  // centre [m]
  double r;        // radius [m]
};

struct alignas(64) GrainKin {
  double vx, vy, vz;  // velocity [m/s]
  double m;           // mass [kg]
  double wx, wy, wz;  // angular velocity [rad/s]
  int material;       // material id
  int pad_;
};

struct GrainRecords {
  std::vector<GrainPos> pos;  // (n)
  std::vector<GrainKin> kin;  // (n)
  // sizes the records for n grains (allocates only when n changes)
  void resize(int n) {
    if (static_cast<int>(pos.size()) != n) {
      pos.resize(n);
      kin.resize(n);
    }
  }
};

// Copies grain i's position and radius from the state.
inline void pack_pos(const State& s, GrainRecords& g, int i) {
  const double* x = s.x.data() + 3 * i;
  g.pos[i] = GrainPos{x[0], x[1], x[2], s.radius[i]};
}

// Copies grain i's velocity, angular velocity, mass and material from the state.
inline void pack_kin(const State& s, GrainRecords& g, int i) {
  const double* v = s.v.data() + 3 * i;
  const double* w = s.omega.data() + 3 * i;
  g.kin[i] = GrainKin{v[0], v[1], v[2], s.mass[i], w[0], w[1], w[2], s.material[i], 0};
}

// Sizes the records for s.n grains and copies every grain from the state.
inline void pack_grains(const State& s, GrainRecords& g) {
  g.resize(s.n);
  for (int i = 0; i < s.n; ++i) {
    pack_pos(s, g, i);
    pack_kin(s, g, i);
  }
}

}  // namespace demlab::dem
