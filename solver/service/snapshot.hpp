// Snapshots of the engine's state as protocol messages: the particle frame and its contact chunks.
#pragma once

#include <string>
#include <vector>

#include "bus/protocol.hpp"
#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::solver {

struct FrameInfo {
  std::uint64_t frame_id = 0;
  int load_index = -1;
  double load_kPa = 0;
  std::string tag;
  double settlement_m = 0;
  double box_width = 0, box_thickness = 0;
  const std::vector<double>* reference_position = nullptr;  // by particle index, 3n (may be empty)
  std::vector<std::string> material_names;
};

// Fills the particle frame and the contact chunks (grain-grain from the last force evaluation,
// walls and foundation re-evaluated without advancing their history). Bodies only: the caller stamps
// the envelopes.
void build_snapshot(const dem::Model& m, const dem::State& s, const dem::Workspace& ws, const FrameInfo& info,
                    bus::pb::ParticleFrame& frame, std::vector<bus::pb::ContactChunk>& chunks);

}  // namespace demlab::solver
