// The physics fingerprint: the version of what the engine computes. Anything cached from a run (a
// diagnosis's runs, a sweep's cases, a response library, a checkpoint) is keyed on it together with the
// scenario, so a cached result never outlives a change of the model.
//
// Raise kPhysicsVersion with every change of what is computed (the contact law and its slots, the
// optional effects, the integrator, the neighbour-list rules, the foundation's control, the loading
// program), not with changes of how it is rounded. tests/unit/dem_core/physics_version_test.cpp holds
// the values a set of small probe runs gave at this version: when they move beyond rounding without a
// new version, that test fails.
//
// Versions: 1  the engine up to the second pass (the LIGGGHTS law, CDT/EPSD2, the seven effects as
//              bolted on after the law);
//           2  creep inside the law (the Coulomb cap and CDT see the relaxed force), EPSD2 keeps its
//              history through setup, lubrication's pairs listed out to its range, the load ramped.
#pragma once

#include <string>

namespace demlab::dem {

inline constexpr int kPhysicsVersion = 2;

// "dem-physics-<version>", the text every cache key starts with.
inline std::string physics_fingerprint() { return "dem-physics-" + std::to_string(kPhysicsVersion); }

}  // namespace demlab::dem
