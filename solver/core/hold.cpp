#include "core/hold.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "util/errors.hpp"

namespace demlab::dem {

double half_time_chunks(const std::vector<double>& drop) {
  if (drop.empty() || !(drop.back() > 0)) return 0.0;
  const double half = 0.5 * drop.back();
  double prev = 0.0;   // the drop at the start of the hold
  for (std::size_t c = 0; c < drop.size(); ++c) {
    if (drop[c] >= half) {
      const double f = drop[c] > prev ? (half - prev) / (drop[c] - prev) : 1.0;
      return static_cast<double>(c) + f;
    }
    prev = drop[c];
  }
  return static_cast<double>(drop.size());
}

HoldOutcome hold_load(const Model& m, State& s, Workspace& ws, double target_force, const HoldSpec& spec,
                      const std::function<bool(int, const HoldOutcome&)>& on_chunk) {
  if (!m.foundation.enabled) throw InputError("hold_load: the scenario has no foundation to load");
  if (spec.chunk_steps < 1 || spec.max_chunks < 1 || spec.min_chunks > spec.max_chunks || !(spec.tolerance > 0))
    throw InputError("hold_load: the hold rule needs chunk_steps >= 1, 1 <= min_chunks <= max_chunks and tolerance > 0");
  if (spec.ramp_steps < 0) throw InputError("hold_load: ramp_steps must be >= 0");
  HoldOutcome out;
  // the ramp: the target moves linearly, step by step, from the load held before to the new one
  const double from = s.foundation.target_force;
  for (long k = 1; k <= spec.ramp_steps; ++k) {
    s.foundation.target_force = from + (target_force - from) * (static_cast<double>(k) / static_cast<double>(spec.ramp_steps));
    step(m, s, ws);
    ++out.steps;
    ++out.ramp_steps;
    if (k % spec.chunk_steps == 0 && on_chunk && !on_chunk(0, out)) return out;
    if (spec.stop_settlement > 0 && spec.reference_z - s.foundation.z > spec.stop_settlement) {
      out.stopped = true;
      if (on_chunk) on_chunk(0, out);
      return out;
    }
  }
  s.foundation.target_force = target_force;
  const double down = target_force - m.foundation.mass * m.gravity.z();
  const double z_start = s.foundation.z;
  // the drop after each chunk (one allocation per hold, none per step)
  std::vector<double>& drop = out.drop;
  drop.reserve(static_cast<std::size_t>(std::min(spec.max_chunks, 4096)));
  for (int c = 1; c <= spec.max_chunks; ++c) {
    const double z0 = s.foundation.z;
    double fsum = 0.0;
    for (long k = 0; k < spec.chunk_steps; ++k) {
      step(m, s, ws);
      fsum += s.foundation.grain_force.z();
    }
    out.chunks = c;
    out.steps += spec.chunk_steps;
    out.last_move = std::fabs(s.foundation.z - z0);
    drop.push_back(z_start - s.foundation.z);
    if (c == 1) out.first_move = drop.back();
    out.force_ratio = down > 0 ? fsum / static_cast<double>(spec.chunk_steps) / down : 0.0;
    if (spec.stop_settlement > 0 && spec.reference_z - s.foundation.z > spec.stop_settlement) {
      out.stopped = true;
      break;
    }
    const double quiet = std::max(spec.tolerance, spec.relative_tolerance * std::fabs(z_start - s.foundation.z));
    if (c >= spec.min_chunks && out.last_move < quiet) {
      out.converged = true;
      break;
    }
    if (on_chunk && !on_chunk(c, out)) break;
  }
  out.half_chunks = half_time_chunks(drop);
  if (on_chunk && (out.converged || out.stopped)) on_chunk(out.chunks, out);
  return out;
}

}  // namespace demlab::dem
