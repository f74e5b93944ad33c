// Packing generation and exchange: grains inserted on a jittered staggered lattice above the box floor
// and settled under gravity until quiet (the LIGGGHTS reference's protocol,
// tests/data/liggghts/gen_bed.py + in.settle), or imported from a LIGGGHTS dump.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "core/measures.hpp"
#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::dem {

struct LatticeSpec {
  int count = 0;                  // number of grains
  double d_min = 0.0;             // smallest diameter [m]
  double d_max = 0.0;             // largest diameter [m] (diameters uniform in [d_min, d_max])
  int material = 0;               // grain material id
  double width = 0.0;             // box inner width W (x) [m]
  double thickness = 0.0;         // box inner thickness T (y) [m]
  double spacing_x = 3.75e-3;     // target in-layer lattice spacing in x [m]
  double velocity_jitter = 0.02;  // initial horizontal speed drawn in [-a, a] [m/s]
  std::uint64_t seed = 12345;     // generator seed
};

// Fills s with lattice.count grains (ids 1..count). Throws InputError if the grains cannot fit
// (lattice spacing below d_max), naming the key.
void generate_lattice(const Model& m, State& s, const LatticeSpec& spec);

// The highest point any grain of that lattice can reach [m] (its top layer, the vertical jitter and the
// largest radius), without generating it: what insertion_height must clear. Same errors as above.
double lattice_top(const LatticeSpec& spec);

struct SettleSpec {
  bool enabled = true;         // false: take the bed as given (an imported, settled dump)
  double v_rms_quiet = 2e-3;   // settled when the rms translational speed falls below this [m/s]
  long chunk_steps = 2000;     // steps between checks
  int max_chunks = 60;         // give up after this many chunks (reported, not thrown)
};

struct SettleReport {
  bool settled = false;
  long steps = 0;
  double v_rms = 0.0;       // at the end [m/s]
  double wall_seconds = 0.0;
};

// Integrates until quiet. progress(step, quietness) is called after every chunk, if given.
SettleReport settle(const Model& m, State& s, Workspace& ws, const SettleSpec& spec,
                    const std::function<void(long, const Quietness&)>& progress = {});

// Reads a LIGGGHTS text dump with at least the columns id type radius x y z (the last snapshot in
// the file). type_to_material maps LIGGGHTS atom types (1-based) to material ids. Velocities are
// read when vx vy vz (and omegax ...) are present, zero otherwise. InputError names the file and line.
void import_liggghts_dump(const Model& m, State& s, const std::string& path,
                          const std::vector<int>& type_to_material);

// Writes a LIGGGHTS data file (atom_style granular: id type diameter density x y z, plus Velocities),
// so LIGGGHTS can integrate exactly demlab's grains. material_to_type maps material ids to types.
void export_liggghts_data(const Model& m, const State& s, const std::string& path,
                          const std::vector<int>& material_to_type, int n_types, const Vec3& box_hi);

// Writes a LIGGGHTS-style text dump (id type radius x y z vx vy vz).
void export_liggghts_dump(const State& s, const std::string& path, const std::vector<int>& material_to_type);

}  // namespace demlab::dem
