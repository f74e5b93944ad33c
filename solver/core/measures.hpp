// Quietness and packing measures: what the equilibrium criteria and the packing report read.
#pragma once

#include "core/model.hpp"
#include "core/state.hpp"

namespace demlab::dem {

struct Quietness {
  double kinetic_energy = 0.0;     // translational + rotational [J]
  double v_rms = 0.0;              // sqrt(2 KE_trans / M) [m/s]
  double v_max = 0.0;              // largest particle speed [m/s]
  double unbalanced_ratio = 0.0;   // mean |net force| / mean |contact force| (Yade unbalancedForce) [-]
  int contacts = 0;                // touching grain-grain contacts
  int wall_contacts = 0;           // touching grain-wall and grain-foundation contacts
};

// Reads the state after a step (forces are those of the last evaluation).
Quietness quietness(const Model& m, const State& s);

struct BedReport {
  int grains = 0;
  double surface_height = 0.0;     // mean over x-columns (width ~d) of max(z + R) [m]
  double surface_min = 0.0;        // lowest column top [m]
  double surface_max = 0.0;        // highest column top [m]
  double porosity_bulk = 0.0;      // 1 - V_solid / (W T H) [-]
  double porosity_interior = 0.0;  // same in the slab 0.2 H <= z < 0.8 H (volume by centre) [-]
  double coordination = 0.0;       // mean grain-grain contacts per grain [-]
  double coordination_mech = 0.0;  // same excluding rattlers (< 2 contacts incl. walls) [-]
  double mean_diameter = 0.0;      // [m]
};

// Packing report of grains of material `grain_material` (-1 = all) in the box [0, W] x [0, T].
BedReport analyze_bed(const Model& m, const State& s, double width, double thickness, int grain_material = -1);

// Number of touching contacts of each particle (grain-grain + surfaces), from the current positions.
void contact_counts(const Model& m, const State& s, std::vector<int>& grain_grain, std::vector<int>& surface);

}  // namespace demlab::dem
