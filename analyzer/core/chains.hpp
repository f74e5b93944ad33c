// Force-chain analysis of one snapshot, free of any bus (docs/reference/science.md §1):
//   particle stress    sigma_p = (1/V_p) sum_c f_c (x) l_c, V_p = 4/3 pi R^3, l_c from the centre to
//                      the contact point, compression negative (as the FCF code);
//   Peters chains      (Peters et al. 2005) particles whose most compressive principal stress is
//                      compressive, linked through contacts whose branch vectors lie within alpha of
//                      both particles' principal directions; groups of >= min_length particles. With
//                      the stress filter on, only particles with |sigma_min| > k <|sigma_min|> take part
//                      (Peters); off, the search runs over every compressive particle and chains whose
//                      mean |sigma_min| is below k <|sigma_min|> are dropped afterwards (the FCF code);
//   strong network     grain-grain contacts with f_n > <f_n> (Radjai);
//   bulb               the chains connected to a grain that touches the foundation: their deepest
//                      particle below the base and their widest lateral reach from the centre line;
//   evolution          chains matched to the previous report by particle ids (Jaccard >= 0.5):
//                      created, broken, persisting.
#pragma once

#include <cstdint>
#include <vector>

namespace demlab::ana {

struct Frame {
  int n = 0;
  std::vector<int> id;
  std::vector<double> radius;    // n
  std::vector<double> position;  // 3n
  // contacts: j >= 0 another particle, j < 0 a boundary (-1 - wall, -6 foundation)
  std::vector<int> ci, cj;
  std::vector<double> force;     // on i, 3m
  std::vector<double> point;     // 3m
  std::vector<double> normal_force;  // m
  double foundation_z = 0;       // base height [m]
  double foundation_x_center = 0;
};

struct ChainOptions {
  double alpha_deg = 45.0;
  int min_length = 3;
  double stress_factor = 1.0;    // k
  bool stress_filter = true;
  int histogram_bins = 12;       // lengths 3 .. 3 + bins - 1, the last bin collects longer chains
};

struct Chain {
  std::vector<int> members;      // particle indices, in discovery order
  double orientation_deg = 0;    // principal axis against the vertical [0, 90]
  int branch_points = 0;         // members with more than 2 chain links
  double normal_force = 0;       // sum of f_n over the chain's links [N]
};

struct ChainAnalysis {
  std::vector<double> sigma_min;       // most compressive principal stress per particle [Pa] (<= 0)
  std::vector<double> direction;       // its unit direction, 3n
  std::vector<Chain> chains;
  std::vector<int> length_histogram;
  double mean_length = 0;
  int max_length = 0;
  double mean_orientation_deg = 0;
  double branching = 0;                // mean branch points per chain
  double load_share = 0;               // chain links' share of the total grain-grain normal force
  double strong_fraction = 0;          // share of grain-grain contacts with f_n > <f_n>
  double strong_load_share = 0;
  double mean_normal_force = 0;        // over grain-grain contacts [N]
  int grain_contacts = 0;
  double bulb_depth = 0;               // [m]
  double bulb_half_width = 0;          // [m]
  int particles_in_chains = 0;
};

// Stress of every particle (3x3 row-major per particle, 9n) from the contacts.
std::vector<double> particle_stress(const Frame& f);

ChainAnalysis analyze_chains(const Frame& f, const ChainOptions& opt = {});

struct Evolution {
  int created = 0, broken = 0, persisting = 0;
};
// Matches chains given as sets of particle ids.
Evolution compare_chains(const std::vector<std::vector<int>>& previous, const std::vector<std::vector<int>>& current);

}  // namespace demlab::ana
