// Neighbour search: a cell list bins the particles, a half Verlet list with a skin keeps the candidate
// pairs, and the contact history of every pair that stays listed survives the rebuild (two-pointer
// merge of the old and new sorted rows).
#pragma once

#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::dem {

// True if some particle moved more than skin/2 since the last build (or the foundation and a particle
// together moved more than a skin), so that a pair or surface contact could be missed.
bool lists_need_rebuild(const Model& m, const State& s);
// Same, given the largest squared displacement since the last build (computed by the integrator).
bool lists_need_rebuild(const Model& m, const State& s, double max_displacement2);

// Rebuilds the pair list, every wall list and the foundation list, carrying the history over.
void build_lists(const Model& m, State& s, Workspace& ws);

// Rebuilds the workspace views of the current lists (transpose, buffer sizes) without changing the
// lists: used after restoring a checkpoint, so the restarted run sees exactly the same lists.
void sync_workspace(const State& s, Workspace& ws);

// Distance from a point to the foundation block and the outward unit normal at the closest point.
// Returns the signed distance (negative inside the block, then the normal is that of the nearest face).
double foundation_distance(const FoundationSpec& f, double z_base, const Vec3& x, Vec3& normal);

}  // namespace demlab::dem
