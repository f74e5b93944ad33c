// Checkpoint and restart of the full state, contact history and neighbour lists included, such that a
// restarted run continues bitwise identically to the uninterrupted one.
//
// Why the lists are stored: the order in which contact forces are summed depends on the list built at
// the last rebuild; rebuilding on restart would change that order and hence the last bits. The forces
// of the last evaluation are stored too, since step() starts with a half kick that uses them.
//
// File: magic "DEMLABCK", format version, model fingerprint, then the arrays, then an FNV-1a checksum
// of everything before it. Written to PATH.tmp and renamed, so a crash never leaves a torn file.
#pragma once

#include <cstdint>
#include <string>

#include "core/model.hpp"
#include "core/state.hpp"

namespace demlab::dem {

// A hash of every model parameter that the state's meaning depends on.
std::uint64_t model_fingerprint(const Model& m);

// A hash of the dynamic state (x, v, omega, foundation): for determinism checks.
std::uint64_t state_hash(const State& s);

void write_checkpoint(const Model& m, const State& s, const std::string& path);

// Reads a checkpoint written for the same model. InputError (naming the file) if the file is missing,
// truncated, corrupted, of another format version, or written for a different model.
// After reading, call resume(m, s, ws) before step().
void read_checkpoint(const Model& m, State& s, const std::string& path);

}  // namespace demlab::dem
