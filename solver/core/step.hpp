// Advancing the state: the solver pipeline of one step, in stage order.
//
//   step(model, state, ws):
//     1. kStageInitialIntegrate  half kick of v and omega, drift of x (LIGGGHTS nve/sphere initial);
//                                foundation motion (servo or dead-load half kick + drift)
//     2. kStageNeighbors         rebuild cell + Verlet lists if any particle moved > skin/2
//     3. kStagePairForces        contact law on every listed pair; row sums in registers, the j-side
//                                contribution to one slot per pair in column order
//     4. kStageGather            column sums in a fixed order (bitwise identical for any thread count)
//     5. kStageSurfaces          walls then foundation, each a parallel loop over its candidates
//     6. kStageFinalIntegrate    second half kick; warnings (NaN, left the box)
//
// Nothing is allocated inside step() once the buffers have grown to the run's size.
#pragma once

#include <functional>
#include <limits>
#include <vector>

#include "core/grain_records.hpp"
#include "core/model.hpp"
#include "core/state.hpp"

namespace demlab::dem {

// Below this many particles the step loops run serially: a parallel region costs microseconds, more
// than a whole step of a few hundred grains. Results do not depend on it (see stage 4).
inline constexpr int kParallelMin = 512;

// Per-thread counts of numerical trouble in a force pass, merged into State::warnings afterwards
// (counts, maxima and smallest ids: independent of the thread count).
struct alignas(64) WarningTally {
  long overlap = 0;
  int overlap_first = std::numeric_limits<int>::max();
  double max_ratio = 0.0;
  long inside = 0;
  int inside_first = std::numeric_limits<int>::max();
  long nonfinite = 0;
  int nonfinite_first = std::numeric_limits<int>::max();
  long outside = 0;
  int outside_first = std::numeric_limits<int>::max();
  // overlap delta of a contact whose smaller radius is r: keeps the largest ratio (dividing only when a
  // new maximum is seen) and tells whether the contact is excessive (then count it with overlap_count)
  bool overlap_over(double delta, double r, double limit) {
    if (delta > max_ratio * r) max_ratio = delta / r;
    return delta > limit * r;
  }
  // counts an excessive contact; id is the smaller particle id of the contact
  void overlap_count(int id) {
    ++overlap;
    if (id < overlap_first) overlap_first = id;
  }
  void overlap_seen(double delta, double r, double limit, int id) {
    if (overlap_over(delta, r, limit)) overlap_count(id);
  }
};

// Scratch memory reused by every step. Not part of the state: a checkpoint does not store it.
struct Workspace {
  // packed copies of the grains' positions and kinematics, read by the pair rows (grain_records.hpp)
  GrainRecords grains;
  // stage 3 writes the j-side contribution of each touching pair into column order, so stage 4 reads
  // each particle's column contiguously; the i-side sums stay in registers.
  std::vector<double> col_ft;         // per column slot: force on j [N] then torque on j [N m] (6 x npairs),
                                      // interleaved so one scattered write touches one cache line
  std::vector<unsigned char> col_touch;  // 1 if that pair touched in the last evaluation (npairs)
  // transpose of the half list: column j holds the pairs (i, j) in ascending pair index
  std::vector<int> col_row;           // column offsets (n + 1)
  std::vector<int> col_pos;           // column slot of pair k (npairs)
  // cell list
  std::vector<int> cell_start;        // (ncells + 1)
  std::vector<int> cell_particles;    // (n)
  std::vector<int> particle_cell;     // (n)
  // rebuild scratch (double buffering of the lists)
  PairList next_pairs;
  SurfaceList next_surface;
  std::vector<int> row_count;
  // per-particle view of the wall lists: particle i's entries are (wall, entry) pairs
  // wall_entry[2q], wall_entry[2q+1] for q in [wall_row[i], wall_row[i+1]), in wall order
  std::vector<int> wall_row;          // (n + 1)
  std::vector<int> wall_entry;        // (2 x wall entries)
  std::vector<int> foundation_entry;  // entry of particle i in the foundation list, or -1 (n)
  std::vector<WarningTally> tallies;  // per-thread warning tallies of the force pass
  // per-candidate foundation force (for a fixed-order reduction)
  std::vector<double> foundation_force;  // (3 x entries) [N]
  std::vector<unsigned char> foundation_on_base;  // 1 if the contact is on the base face
  int threads = 0;                    // OpenMP threads used (0 = runtime default)
  // called after every hook_interval-th step (0 = never): lets a service publish heartbeats from
  // inside long loops (settling, holds) on the stepping thread, whatever the chunk sizes
  std::function<void(long)> step_hook;
  long hook_interval = 0;
};

enum Stage {
  kStageInitialIntegrate,
  kStageNeighbors,
  kStagePairForces,
  kStageGather,
  kStageSurfaces,
  kStageFinalIntegrate,
  kStageCount
};

// Builds the lists and evaluates forces at the current state, so that the first step() starts from
// consistent forces (LIGGGHTS setup()). Call after particles were set, and after a restart.
void prepare(const Model& m, State& s, Workspace& ws);

// Continues from a restored checkpoint: the lists, forces and history come from the file, only the
// workspace is rebuilt, so the next step() is bitwise the step the uninterrupted run took.
void resume(const Model& m, State& s, Workspace& ws);

// Advances the state by one time step m.dt.
void step(const Model& m, State& s, Workspace& ws);

// Advances n steps.
void run(const Model& m, State& s, Workspace& ws, long n);

// Forces a rebuild of the neighbour lists at the next force evaluation.
void invalidate_lists(State& s);

// Sets the OpenMP thread count used by the step loop (0 = default).
void set_threads(Workspace& ws, int threads);

}  // namespace demlab::dem
