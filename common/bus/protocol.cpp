#include "bus/protocol.hpp"

#include <cmath>
#include <stdexcept>

namespace demlab::bus {

namespace {

template <class R>
bool all_finite(const R& r) {
  for (double v : r)
    if (!std::isfinite(v)) return false;
  return true;
}

std::string check_frame(const pb::ParticleFrame& f) {
  const auto n = static_cast<std::int64_t>(f.n());
  if (n < 0) return "particles: n = " + std::to_string(n) + " is negative";
  if (f.id_size() != n) return "particles: id has " + std::to_string(f.id_size()) + " entries, n = " + std::to_string(n);
  if (f.material_size() != n) return "particles: material has " + std::to_string(f.material_size()) + " entries, n = " + std::to_string(n);
  if (f.radius_size() != n) return "particles: radius has " + std::to_string(f.radius_size()) + " entries, n = " + std::to_string(n);
  if (f.position_size() != 3 * n) return "particles: position has " + std::to_string(f.position_size()) + " entries, 3n = " + std::to_string(3 * n);
  if (f.velocity_size() != 0 && f.velocity_size() != 3 * n)
    return "particles: velocity has " + std::to_string(f.velocity_size()) + " entries, 3n = " + std::to_string(3 * n);
  if (f.displacement_size() != 0 && f.displacement_size() != 3 * n)
    return "particles: displacement has " + std::to_string(f.displacement_size()) + " entries, 3n = " + std::to_string(3 * n);
  if (!all_finite(f.radius()) || !all_finite(f.position()) || !all_finite(f.velocity()) || !all_finite(f.displacement()))
    return "particles: a radius, position, velocity or displacement is not finite";
  for (double r : f.radius())
    if (!(r > 0)) return "particles: a radius is not positive";
  for (int m : f.material())
    if (m < 0 || m >= std::max(1, f.material_names_size())) return "particles: material index " + std::to_string(m) + " has no name";
  if (f.contacts_total() < 0) return "particles: contacts_total is negative";
  if (f.contact_chunks() > (static_cast<std::uint64_t>(f.contacts_total()) / kContactChunk) + 1)
    return "particles: contact_chunks = " + std::to_string(f.contact_chunks()) + " is more than contacts_total needs";
  if (!std::isfinite(f.foundation_z_m()) || !std::isfinite(f.settlement_m()) || !std::isfinite(f.load_kpa()))
    return "particles: foundation_z_m, settlement_m or load_kpa is not finite";
  return {};
}

std::string check_chunk(const pb::ContactChunk& c) {
  const int m = c.i_size();
  if (c.chunk_count() == 0 || c.chunk_index() >= c.chunk_count())
    return "contacts: chunk_index " + std::to_string(c.chunk_index()) + " is not below chunk_count " + std::to_string(c.chunk_count());
  if (m > kContactChunk) return "contacts: " + std::to_string(m) + " contacts in one chunk (at most " + std::to_string(kContactChunk) + ")";
  if (c.j_size() != m) return "contacts: j has " + std::to_string(c.j_size()) + " entries, i has " + std::to_string(m);
  if (c.force_size() != 3 * m) return "contacts: force has " + std::to_string(c.force_size()) + " entries, 3m = " + std::to_string(3 * m);
  if (c.point_size() != 3 * m) return "contacts: point has " + std::to_string(c.point_size()) + " entries, 3m = " + std::to_string(3 * m);
  if (c.overlap_size() != m) return "contacts: overlap has " + std::to_string(c.overlap_size()) + " entries, m = " + std::to_string(m);
  if (c.normal_force_size() != m) return "contacts: normal_force has " + std::to_string(c.normal_force_size()) + " entries, m = " + std::to_string(m);
  for (int k = 0; k < m; ++k) {
    if (c.i(k) < 0) return "contacts: i = " + std::to_string(c.i(k)) + " is negative";
    if (c.j(k) < kFoundationCode) return "contacts: j = " + std::to_string(c.j(k)) + " is below the boundary codes";
  }
  if (!all_finite(c.force()) || !all_finite(c.point()) || !all_finite(c.overlap()) || !all_finite(c.normal_force()))
    return "contacts: a force, point or overlap is not finite";
  return {};
}

std::string check_command(const pb::Command& c) {
  switch (c.kind_case()) {
    case pb::Command::kConfigure:
      if (c.configure().scenario_text().empty()) return "command configure: scenario_text is empty";
      if (c.configure().threads() < 0 || c.configure().threads() > 1024)
        return "command configure: threads = " + std::to_string(c.configure().threads()) + " (allowed 0-1024)";
      return {};
    case pb::Command::kApplyLoad: {
      const auto& a = c.apply_load();
      if (!std::isfinite(a.load_kpa()) || a.load_kpa() < 0 || a.load_kpa() > 1e6)
        return "command apply_load: load_kpa = " + std::to_string(a.load_kpa()) + " (allowed 0-1e6)";
      const auto& h = a.hold();
      if (h.chunk_steps() < 1 || h.chunk_steps() > 10'000'000) return "command apply_load: hold.chunk_steps must be 1-1e7";
      if (h.max_chunks() < 1 || h.min_chunks() > h.max_chunks()) return "command apply_load: hold needs 1 <= min_chunks <= max_chunks";
      if (!std::isfinite(h.tolerance_m()) || h.tolerance_m() <= 0) return "command apply_load: hold.tolerance_m must be > 0";
      if (!std::isfinite(h.stop_settlement_m()) || h.stop_settlement_m() < 0) return "command apply_load: hold.stop_settlement_m must be >= 0";
      if (!std::isfinite(h.relative_tolerance()) || h.relative_tolerance() < 0 || h.relative_tolerance() >= 1)
        return "command apply_load: hold.relative_tolerance must be in [0, 1)";
      return {};
    }
    case pb::Command::kCheckpoint:
      if (c.checkpoint().path().empty()) return "command checkpoint: path is empty";
      return {};
    case pb::Command::kRestore:
      if (c.restore().path().empty()) return "command restore: path is empty";
      return {};
    case pb::Command::KIND_NOT_SET:
      return "command: no command kind set";
    default:
      return {};
  }
}

}  // namespace

void Stamper::stamp(pb::Envelope& e, std::uint64_t step, double sim_time) {
  e.set_schema_version(kSchemaVersion);
  e.set_run_id(run_id_);
  e.set_sender(sender_);
  e.set_seq(++seq_);
  e.set_step(step);
  e.set_sim_time(sim_time);
}

std::string body_name(const pb::Envelope& e) {
  switch (e.body_case()) {
    case pb::Envelope::kHello: return "hello";
    case pb::Envelope::kHelloReply: return "hello_reply";
    case pb::Envelope::kCommand: return "command";
    case pb::Envelope::kReply: return "reply";
    case pb::Envelope::kProgress: return "progress";
    case pb::Envelope::kHeartbeat: return "heartbeat";
    case pb::Envelope::kParticles: return "particles";
    case pb::Envelope::kContacts: return "contacts";
    case pb::Envelope::kChains: return "chains";
    case pb::Envelope::kEvent: return "event";
    default: return "empty";
  }
}

std::string validate(const pb::Envelope& e) {
  if (e.schema_version() != kSchemaVersion)
    return "schema version " + std::to_string(e.schema_version()) + " from '" + e.sender() + "', this peer speaks " +
           std::to_string(kSchemaVersion);
  if (e.seq() == 0) return body_name(e) + ": seq is 0 (sequence numbers start at 1)";
  if (!std::isfinite(e.sim_time())) return body_name(e) + ": sim_time is not finite";
  switch (e.body_case()) {
    case pb::Envelope::BODY_NOT_SET: return "envelope has no body";
    case pb::Envelope::kParticles: return check_frame(e.particles());
    case pb::Envelope::kContacts: return check_chunk(e.contacts());
    case pb::Envelope::kCommand: return check_command(e.command());
    case pb::Envelope::kChains: {
      const auto& c = e.chains();
      if (c.chains() < 0) return "chains: negative chain count";
      if (c.chain_offsets_size() > 0) {
        if (c.chain_offsets_size() != c.chains() + 1) return "chains: chain_offsets needs chains + 1 entries";
        int prev = 0;
        for (int o : c.chain_offsets()) {
          if (o < prev || o > c.chain_ids_size()) return "chains: chain_offsets are not ascending within chain_ids";
          prev = o;
        }
      }
      return {};
    }
    default: return {};
  }
}

DecodeResult decode(const void* data, std::size_t size, pb::Envelope& e) {
  DecodeResult r;
  if (size > static_cast<std::size_t>(kMaxMessageBytes)) {
    r.error = "frame of " + std::to_string(size) + " bytes exceeds the limit of " + std::to_string(kMaxMessageBytes);
    return r;
  }
  e.Clear();
  if (!e.ParseFromArray(data, static_cast<int>(size))) {
    r.error = "frame of " + std::to_string(size) + " bytes is not a demlab.v1.Envelope";
    return r;
  }
  r.error = validate(e);
  r.ok = r.error.empty();
  return r;
}

std::string encode(const pb::Envelope& e) {
  std::string out;
  if (!e.SerializeToString(&out)) throw std::runtime_error("cannot serialize a " + body_name(e) + " envelope");
  if (out.size() > static_cast<std::size_t>(kMaxMessageBytes))
    throw std::runtime_error(body_name(e) + " envelope of " + std::to_string(out.size()) + " bytes exceeds the limit");
  return out;
}

std::uint64_t GapCounter::observe(const pb::Envelope& e) {
  ++received_;
  if (e.run_id() != run_id_) {
    run_id_ = e.run_id();
    last_ = e.seq();
    return 0;
  }
  std::uint64_t gap = 0;
  if (e.seq() > last_ + 1) gap = e.seq() - last_ - 1;
  missed_ += gap;
  if (e.seq() > last_) last_ = e.seq();
  return gap;
}

}  // namespace demlab::bus
