// A scenario: every parameter of one run, read from one TOML file, in SI units.
// Every key is documented in docs/scenario.md; unknown keys, wrong types and out-of-range values are
// InputErrors that name the file, the line, the key, the value and the allowed range.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/packing.hpp"

namespace demlab::scn {

struct MaterialEntry {
  std::string name;
  double youngs_modulus = 0;   // [Pa]
  double poisson_ratio = 0;    // [-]
  double density = 0;          // [kg/m^3]
};

struct InteractionEntry {
  std::string a, b;            // material names
  double friction = 0;         // [-]
  double restitution = 0;      // [-]
  double rolling_friction = 0; // [-]
};

struct BoxSpec {
  double width = 0;        // W, inner width in x [m]
  double thickness = 0;    // T, inner thickness in y [m]
  double height = 0;       // domain top for the "left the box" check [m]
  std::string bottom, left, right, front, back;  // wall material names
};

struct GrainsSpec {
  std::string material;
  std::string source = "lattice";     // "lattice" | "liggghts_dump"
  int count = 0;
  double diameter_min = 0, diameter_max = 0;   // [m]
  double lattice_spacing = 3.75e-3;   // [m]
  double insertion_height = 0;        // top of the insertion region [m]
  double velocity_jitter = 0.02;      // [m/s]
  std::string dump;                   // LIGGGHTS dump path (resolved against the scenario's folder)
  std::vector<std::string> dump_types;// material name of LIGGGHTS atom type 1, 2, ...
};

struct TimeSpec {
  double step = 0;                 // given time step [s] (0 = derive from rayleigh_fraction)
  double rayleigh_fraction = 0.2;  // derived step = fraction x Rayleigh time of the smallest grain [-]
  double warn_fraction = 0.2;      // warn when a given step exceeds this fraction of T_R [-]
};

struct FoundationScn {
  bool enabled = true;
  std::string material;
  double width = 0, height = 0;    // B and block height [m]
  double y_margin = 5e-5;          // gap to the front/back walls [m]
  double mass = 0;                 // [kg]
  std::string control = "servo";   // "servo" | "dead_load"
  double servo_gain = 0;           // [m/(s N)]
  double servo_vmax = 0.05;        // [m/s]
  double gap = 0.5e-3;             // start height above the highest grain under it [m]
};

struct SurchargeScn {
  std::string mode = "dead_load";  // "dead_load" | "beads" | "none"
  double pressure = 0;             // [Pa] on each side of the foundation
  std::string bead_material;       // beads: material of the surcharge beads
  double bead_diameter = 2e-3;     // beads: diameter [m]
  double relax_steps = 3000;       // steps with the surcharge alone before the foundation is placed
};

struct LoadingScn {
  std::vector<double> steps_kPa;   // explicit load ladder [kPa]; generated when empty
  double start_kPa = 5.886, fine_step_kPa = 0.981, fine_until_kPa = 14.715;
  double coarse_step_kPa = 1.962, max_kPa = 400.0;
  std::vector<double> surcharge_kPa;  // rapid steps appended after max_kPa (experiment schedule)
  double rate_kPa_per_s = 0;       // loading_rate: hold each step for (its increment / rate) of simulated
                                   // time instead of to equilibrium (0 = quasi-static) [kPa/s]
};

struct HoldScn {
  long chunk_steps = 250;          // steps per hold check
  int min_chunks = 3;
  int max_chunks = 60;
  double tolerance = 1e-6;         // quiet when the foundation moved less than this in a chunk [m]
  double relative_tolerance = 0;   // ... or less than this share of its drop under the step's load [-]
  double stop_settlement = 0;      // stop the run beyond this settlement [m] (0 = B/2)
};

struct FailureScn {               // the load-controller's failure criterion (controller/core/loading.hpp)
  double increment_factor = 5.0;   // settlement per kPa against the elastic trend [-]
  int min_trend_steps = 3;         // converged steps that define the trend
  double force_ratio_min = 0.7;    // a capped step carrying less than this share of the target is a plunge [-]
  int post_failure_steps = 0;      // load steps still applied after the failure
};

struct Scenario {
  std::string path;                // file it was read from
  std::string text;                // full TOML text (stored with results for provenance)
  std::string name;
  std::uint64_t seed = 12345;
  int threads = 0;
  std::vector<MaterialEntry> materials;
  std::vector<InteractionEntry> interactions;
  std::string rolling_model = "none";
  bool limit_force = false;
  double gravity = 9.81;           // [m/s^2], acting in -z
  double skin = 1e-3;              // [m]
  double overlap_warn_fraction = 0.1;
  BoxSpec box;
  GrainsSpec grains;
  TimeSpec time;
  dem::SettleSpec settle;
  FoundationScn foundation;
  SurchargeScn surcharge;
  LoadingScn loading;
  HoldScn hold;
  FailureScn failure;
  dem::EffectsSpec effects;        // [effects]: optional physics, all off by default
  std::string output_dir;
};

// Reads and validates a scenario file. InputError on any problem, before anything runs.
Scenario load_scenario(const std::string& path);
// Same, from text (path is used in messages and to resolve relative paths).
Scenario parse_scenario(const std::string& text, const std::string& path);

// Builds the immutable model. The foundation is described but not enabled until it is placed
// (see place_foundation). warnings receives non-fatal notes (e.g. a large time step). For grains
// imported from a dump the time step is 0 until create_grains has read the radii.
dem::Model build_model(const Scenario& sc, std::vector<std::string>* warnings = nullptr);
// The viscosity above which the lubrication of the smallest grains at lubrication_min_gap reaches the
// stable limit m*/(2 dt) of the scenario's step, so that the drag stops following eta (core/fluid.hpp).
double lubrication_cap_viscosity(const Scenario& sc);

// The load ladder in kPa (explicit or generated).
std::vector<double> load_ladder(const Scenario& sc);

// The insertion lattice of a scenario with lattice grains ([grains] and [box]; material id 0 here,
// create_grains sets the real one).
dem::LatticeSpec lattice_spec(const Scenario& sc);

// Creates the grains (lattice or imported dump).
// Sets the time step from the grains (given, or a fraction of the smallest grain's Rayleigh time).
void create_grains(const Scenario& sc, dem::Model& m, dem::State& s, std::vector<std::string>* warnings = nullptr);

// Puts the foundation on the bed surface (gap above the highest grain under its footprint) and
// enables it in the model; sets the initial target force to 0.
void place_foundation(const Scenario& sc, dem::Model& m, dem::State& s);
// The model side of place_foundation (geometry, material, control; enabled), for a state restored
// from a checkpoint, which carries the foundation's position itself.
void configure_foundation(const Scenario& sc, dem::Model& m);

struct SurchargeReport {
  int left = 0, right = 0;         // loaded grains (dead_load) or beads (beads) per side
  double force_per_grain_left = 0, force_per_grain_right = 0;  // [N]
};
// mode "dead_load": a dead load on the top grain of every d x d column beside the footprint (the
// LIGGGHTS reference protocol). mode "beads": beads of the surcharge pressure's weight are added on a
// lattice above the bed on both sides of the (placed, held) foundation; the caller settles them.
SurchargeReport apply_surcharge(const Scenario& sc, const dem::Model& m, dem::State& s);

}  // namespace demlab::scn
