// libFuzzer target: envelope decoding and the semantic validation behind it (common/bus/protocol.cpp),
// the path every frame from every socket takes. Built with clang by scripts/fuzz.sh, which CI runs
// for a bounded time from a seed corpus of valid envelopes (make_fuzz_corpus).
#include <cstddef>
#include <cstdint>

#include <google/protobuf/stubs/logging.h>

#include "bus/protocol.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);  // invalid UTF-8 in string fields is logged by protobuf: expected here
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  demlab::bus::pb::Envelope e;
  const auto r = demlab::bus::decode(data, size, e);
  if (r.ok) {
    // a frame that passed must re-encode and decode to a valid frame again
    const std::string again = demlab::bus::encode(e);
    demlab::bus::pb::Envelope e2;
    if (!demlab::bus::decode(again.data(), again.size(), e2).ok) __builtin_trap();
  }
  return 0;
}
