// The immutable model of a DEM run: materials, pair table, walls, foundation, time step, options.
// A Model does not change during a step; State (state.hpp) is the only thing that does (MuJoCo's
// mjModel/mjData split). Build one with ModelBuilder-style code (scenario loader) and validate().
#pragma once

#include <string>
#include <vector>

#include "core/contact/contact_law.hpp"
#include "core/materials.hpp"

namespace demlab::dem {

enum class RollingModelKind { kNone, kCdt, kEpsd2 };
// Keyword <-> kind, the single registration table (contact/registry.cpp). Throws InputError on an
// unknown keyword, listing the known ones.
RollingModelKind rolling_model_from_name(const std::string& name, const std::string& where);
const char* rolling_model_name(RollingModelKind k);

// An infinite fixed plane: points x with normal.dot(x) = offset; the normal points into the domain.
struct PlaneWall {
  std::string name;   // e.g. "bottom", "left", "front"
  Vec3 normal;        // unit normal into the granular domain [-]
  double offset = 0;  // plane position normal.dot(x) [m]
  int material = -1;  // material id in Model::materials
};

enum class FoundationControl {
  kDeadLoad,   // dynamic rigid body: m a = F_grains,z - (F_target + m g)
  kServo,      // velocity servo to a force target, as LIGGGHTS mesh/surface/stress/servo
  kFixed,      // held in place (while the surcharge beads are poured beside it)
};

// The rigid strip foundation: an axis-aligned box, vertical translation only (rotation locked).
struct FoundationSpec {
  bool enabled = false;
  double x_center = 0.0;     // centre of the base in x [m]
  double width = 0.0;        // B, extent in x [m]
  double y_min = 0.0;        // extent in y [m]
  double y_max = 0.0;        // [m]
  double height = 0.0;       // extent in z above the base [m]
  int material = -1;         // material id
  double mass = 0.0;         // mass of the foundation [kg] (dead-load dynamics; own weight m g)
  FoundationControl control = FoundationControl::kDeadLoad;
  double servo_gain = 0.0;   // servo: v = G (F_target - F) [m/(s N)]
  double servo_vmax = 0.0;   // servo: |v| cap [m/s]
  double load_area = 0.0;    // area a foundation pressure acts on: B x T, the footprint across the box [m^2]
  double base_area() const { return width * (y_max - y_min); }  // the block's base (T less two margins) [m^2]
  // target force of a pressure p [Pa]: p x load_area (LIGGGHTS reference: F = p B T), base area if unset
  double force_of_pressure(double p) const { return p * (load_area > 0 ? load_area : base_area()); }
};

// Physics beyond dry Hertz-Mindlin grains, each off at its zero default (science.md 7; the gap
// diagnosis switches them on one at a time). Units as written; ranges are checked by the scenario.
struct EffectsSpec {
  double fluid_density = 0.0;           // buoyancy: immersion liquid density rho_f, F_b = -rho_f V g [kg/m^3]
  double fluid_viscosity = 0.0;         // fluid_drag: eta_f; Stokes drag -3 pi eta d v and -pi eta d^3 w on
                                        // every grain, lubrication -6 pi eta R*^2 v_n / h on open pairs [Pa s]
  double lubrication_min_gap = 4e-5;    // h is clipped to at least this (surface roughness) [m]
  double lubrication_max_gap = 1e-4;    // lubrication acts on open pairs with gap below this [m] (0 = none);
                                        // the pair list reaches this far beyond touching (core/fluid.hpp); its
                                        // coefficient is capped at m* / (2 dt) for a stable explicit step
  double cohesion_energy_density = 0.0; // adhesion: SJKR, an attractive -k A on touching contacts [J/m^3]
  double creep_fraction = 0.0;          // viscoelastic_creep: c = 1 - E_inf/E_0 of a standard linear
                                        // solid on the Hertz force (Lee-Radok in u = delta^1.5) [-]
  double creep_time = 0.05;             // its relaxation time tau [s]
  bool drag() const { return fluid_viscosity > 0.0; }
  bool creep() const { return creep_fraction > 0.0; }
  bool any() const { return fluid_density > 0.0 || drag() || cohesion_energy_density > 0.0 || creep(); }
};

struct Model {
  MaterialTable materials;            // materials and mixed pair parameters (finalized)
  std::vector<PlaneWall> walls;       // fixed planar walls
  FoundationSpec foundation;          // optional moving foundation
  Vec3 gravity{0.0, 0.0, -9.81};      // gravitational acceleration [m/s^2]
  double dt = 0.0;                    // time step [s]
  double skin = 0.0;                  // Verlet skin [m]
  RollingModelKind rolling = RollingModelKind::kNone;
  LawOptions law;                     // contact-law switches
  EffectsSpec effects;                // optional physics (all off by default)
  Vec3 box_lo{0, 0, 0};               // domain bounds for the "left the box" check [m]
  Vec3 box_hi{0, 0, 0};               // [m]
  double overlap_warn_fraction = 0.1; // overlap/R above which a contact is counted as excessive [-]

  // Checks internal consistency (materials finalized, dt and skin > 0, ids valid). InputError otherwise.
  void validate() const;
};

}  // namespace demlab::dem
