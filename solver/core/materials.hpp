// Materials and the per-pair contact parameter table.
//
// Each material pair's parameters are mixed once, validated, and stored in a dense table, so the
// force loop only does a lookup. Mixing rules are LIGGGHTS 3.8.0's (global_properties.cpp), restated in
// docs/reference/contact-model.md §0.
#pragma once

#include <string>
#include <vector>

namespace demlab::dem {

// One solid material (grains, walls, foundation). Walls and the foundation use it too: only E and nu
// enter their contact stiffness, density is unused for them.
struct Material {
  std::string name;       // label used in scenarios and messages
  double youngs = 0.0;    // Young's modulus E [Pa]
  double poisson = 0.0;   // Poisson's ratio nu [-], in (-1, 0.5)
  double density = 0.0;   // mass density rho [kg/m^3] (grains only)
};

// Interaction coefficients given per pair of materials (symmetric).
struct PairCoefficients {
  double friction = 0.0;           // Coulomb sliding friction mu [-], >= 0
  double restitution = 1.0;        // normal coefficient of restitution e [-], in (0.05, 1]
  double rolling_friction = 0.0;   // rolling friction mu_r [-], >= 0 (used by CDT/EPSD2 only)
};

// Mixed parameters of a material pair, ready for the contact law.
struct PairParams {
  double y_eff = 0.0;        // effective Young's modulus Y* [Pa]
  double g_eff = 0.0;        // effective shear modulus G* [Pa]
  double beta = 0.0;         // damping factor ln(e)/sqrt(ln^2 e + pi^2) [-], <= 0
  double friction = 0.0;     // mu [-]
  double rolling = 0.0;      // mu_r [-]
  double restitution = 1.0;  // e [-] (kept for reports)
  double damping_ratio_t = 0.0;  // gamma_t / gamma_n = sqrt(k_t / S_n) = sqrt(4 G* / Y*) [-]
};

// beta(e) = ln e / sqrt(ln^2 e + pi^2): LIGGGHTS betaeff. Negative for e < 1, zero for e = 1.
double restitution_beta(double e);

// Effective moduli (LIGGGHTS Yeff, Geff).
double effective_youngs(const Material& a, const Material& b);
double effective_shear(const Material& a, const Material& b);

// Dense symmetric table of PairParams indexed by material ids.
class MaterialTable {
 public:
  MaterialTable() = default;

  // Adds a material; returns its id. Throws InputError naming the material if a value is non-physical.
  int add(const Material& m);

  // Sets the coefficients of a pair (symmetric). Throws InputError if out of range.
  void set_pair(int a, int b, const PairCoefficients& c);

  // Mixes every pair. Every pair must have been set. Throws InputError naming a missing pair.
  void finalize();

  int size() const { return static_cast<int>(materials_.size()); }
  const Material& material(int id) const { return materials_[id]; }
  int find(const std::string& name) const;  // -1 if absent
  const PairParams& pair(int a, int b) const { return table_[a * size() + b]; }
  bool finalized() const { return finalized_; }

 private:
  std::vector<Material> materials_;
  std::vector<PairCoefficients> coeffs_;
  std::vector<char> coeff_set_;
  std::vector<PairParams> table_;
  bool finalized_ = false;
};

// Rayleigh time of a sphere (LIGGGHTS fix check/timestep/gran):
// T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E/(2(1+nu)).
double rayleigh_time(double radius, const Material& m);

}  // namespace demlab::dem
