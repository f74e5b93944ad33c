// Loop 1 of the force pass for the dry law, without rolling resistance or with CDT: the pair rows with
// the law in SIMD lanes.
#pragma once

#include <type_traits>

#include "core/contact/contact_law.hpp"
#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::dem {

// Rows per block of the lanes law's row loop.
inline constexpr int kRowBlock = 16;

// The laws evaluated in SIMD lanes (hertz_mindlin_lanes.hpp); the others run the scalar law.
template <class Law>
inline constexpr bool kHasLanes =
    std::is_same_v<Law, LiggghtsHertzMindlin> || std::is_same_v<Law, LiggghtsHertzMindlinCdt>;

// Rows i0..i1 (at most kRowBlock of them): each row's body forces and listed pairs, screened by
// distance (row_screen.hpp) into a buffer shared by consecutive rows, whose near pairs the law
// evaluates four at a time (hertz_mindlin_lanes.hpp). Writes the rows' sums to s.force and s.torque,
// each contact's j-side to its column slot, and the history, as the scalar rows of forces.cpp do, with
// every sum in the same order: the result is bitwise theirs.
template <class Law>
void pair_rows_lanes(const Model& m, State& s, Workspace& ws, const LawOptions& opt, int i0, int i1,
                     WarningTally& tally);

}  // namespace demlab::dem
