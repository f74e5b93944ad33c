// The wire protocol: envelopes in, envelopes out, and the checks every received message passes
// before anyone looks at it. No ZeroMQ here (see socket.hpp), so the fuzzer and unit tests reach the
// decoder without a socket.
#pragma once

#include <cstdint>
#include <string>

#include "demlab/v1/demlab.pb.h"

namespace demlab::bus {

namespace pb = ::demlab::v1;

// Bumped on any change that an older peer cannot read. Peers exchange it first (Hello) and refuse a
// mismatch with a message naming both versions.
inline constexpr std::uint32_t kSchemaVersion = 1;
// Largest frame accepted on any socket (ZMQ_MAXMSGSIZE) and by the decoder [bytes].
inline constexpr std::int64_t kMaxMessageBytes = 64ll << 20;
// Contacts per ContactChunk.
inline constexpr int kContactChunk = 16384;
// Boundary codes of ContactChunk.j: -1 - w for wall w, kFoundationCode for the foundation.
inline constexpr int kFoundationCode = -6;

// Stamps the header fields of outgoing envelopes: run id, sender, per-stream sequence numbers.
class Stamper {
 public:
  Stamper(std::string sender, std::string run_id) : sender_(std::move(sender)), run_id_(std::move(run_id)) {}
  void set_run_id(const std::string& r) { run_id_ = r; }
  const std::string& run_id() const { return run_id_; }
  const std::string& sender() const { return sender_; }
  // Fills schema_version, run_id, sender and the next seq; step and time as given.
  void stamp(pb::Envelope& e, std::uint64_t step = 0, double sim_time = 0.0);

 private:
  std::string sender_, run_id_;
  std::uint64_t seq_ = 0;
};

struct DecodeResult {
  bool ok = false;
  std::string error;   // why the frame was rejected: names the message kind and the field at fault
};

// Parses one frame into e and validates it: size cap, Protobuf parse, schema version, a body present,
// and the semantic checks of validate(). Never throws.
DecodeResult decode(const void* data, std::size_t size, pb::Envelope& e);

// Semantic checks of a parsed envelope: array lengths (3n positions, equal contact columns), index
// ranges, finite numbers, chunk_index < chunk_count, known enum-like strings. Empty string = valid.
std::string validate(const pb::Envelope& e);

// Serializes e; throws std::runtime_error if it exceeds kMaxMessageBytes.
std::string encode(const pb::Envelope& e);

// Name of the body case, for messages ("command", "particles", ...).
std::string body_name(const pb::Envelope& e);

// Counts gaps in one sender's seq stream (a new run id restarts the count).
class GapCounter {
 public:
  // Returns the number of messages missed just before this one (0 if in order).
  std::uint64_t observe(const pb::Envelope& e);
  std::uint64_t missed() const { return missed_; }
  std::uint64_t received() const { return received_; }

 private:
  std::string run_id_;
  std::uint64_t last_ = 0, missed_ = 0, received_ = 0;
};

}  // namespace demlab::bus
