// The decoder's defences: garbage, truncated, oversized and wrong-version frames and semantically
// inconsistent messages are rejected with a message naming the field, never crash; valid frames pass.
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <string>

#include "bus/protocol.hpp"

namespace {

namespace pb = demlab::bus::pb;
using demlab::bus::decode;
using demlab::bus::encode;
using demlab::bus::Stamper;

pb::Envelope frame(int n) {
  pb::Envelope e;
  Stamper s("dem-solver", "run1");
  auto* p = e.mutable_particles();
  p->set_n(n);
  p->add_material_names("pdms");
  for (int k = 0; k < n; ++k) {
    p->add_id(k + 1);
    p->add_material(0);
    p->add_radius(1e-3);
    for (int c = 0; c < 3; ++c) p->add_position(0.01 * k + c);
  }
  s.stamp(e, 5, 0.1);
  return e;
}

TEST(Protocol, ValidFrameRoundTrips) {
  const std::string w = encode(frame(10));
  pb::Envelope e;
  const auto r = decode(w.data(), w.size(), e);
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_EQ(e.particles().n(), 10);
  EXPECT_EQ(e.seq(), 1u);
  EXPECT_EQ(e.step(), 5u);
  EXPECT_EQ(e.sender(), "dem-solver");
  // the payload comes back as it was sent, value for value
  const pb::Envelope sent = frame(10);
  EXPECT_EQ(e.particles().SerializeAsString(), sent.particles().SerializeAsString());
  ASSERT_EQ(e.particles().position_size(), 30);
  EXPECT_EQ(e.particles().position(29), sent.particles().position(29));
}

TEST(Protocol, GarbageAndTruncatedFramesAreRejected) {
  std::mt19937 rng(7);
  pb::Envelope e;
  for (int k = 0; k < 2000; ++k) {
    std::string g(rng() % 300, '\0');
    for (char& c : g) c = static_cast<char>(rng());
    const auto r = decode(g.data(), g.size(), e);
    // a valid frame needs schema 1, a sequence number and a body: noise does not make one
    EXPECT_FALSE(r.ok) << "garbage frame " << k << " of " << g.size() << " bytes accepted";
    if (!r.ok) {
      EXPECT_FALSE(r.error.empty());
    }
  }
  // the body is the envelope's last field, so every cut short of the end either ends inside the body
  // (a parse error) or before it (no body): all are refused
  const std::string w = encode(frame(50));
  int rejected = 0, cuts = 0;
  for (std::size_t cut = 1; cut < w.size(); cut += 7, ++cuts) rejected += decode(w.data(), cut, e).ok ? 0 : 1;
  EXPECT_EQ(rejected, cuts);
  EXPECT_FALSE(decode(w.data(), 0, e).ok);  // empty: no body
}

TEST(Protocol, WrongVersionNamesBothVersions) {
  pb::Envelope f = frame(2);
  f.set_schema_version(99);
  const std::string w = f.SerializeAsString();
  pb::Envelope e;
  const auto r = decode(w.data(), w.size(), e);
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.error.find("99"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("speaks 1"), std::string::npos) << r.error;
}

TEST(Protocol, OversizedFrameIsRejectedBeforeParsing) {
  pb::Envelope e;
  const auto r = decode("x", static_cast<std::size_t>(demlab::bus::kMaxMessageBytes) + 1, e);
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.error.find("exceeds"), std::string::npos);
}

TEST(Protocol, InconsistentArraysAreNamed) {
  pb::Envelope f = frame(4);
  f.mutable_particles()->mutable_position()->RemoveLast();
  EXPECT_NE(demlab::bus::validate(f).find("position"), std::string::npos);
  f = frame(4);
  f.mutable_particles()->set_radius(2, -1.0);
  EXPECT_NE(demlab::bus::validate(f).find("radius"), std::string::npos);
  f = frame(4);
  f.mutable_particles()->set_position(0, std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(demlab::bus::validate(f).find("finite"), std::string::npos);

  pb::Envelope c;
  Stamper s("dem-solver", "r");
  auto* ch = c.mutable_contacts();
  ch->set_chunk_index(3);
  ch->set_chunk_count(2);
  s.stamp(c);
  EXPECT_NE(demlab::bus::validate(c).find("chunk_index"), std::string::npos);
  ch->set_chunk_index(0);
  ch->add_i(0);
  EXPECT_NE(demlab::bus::validate(c).find("j has"), std::string::npos);

  pb::Envelope cmd;
  cmd.mutable_command()->mutable_apply_load()->set_load_kpa(-5);
  s.stamp(cmd);
  EXPECT_NE(demlab::bus::validate(cmd).find("load_kpa"), std::string::npos);
}

TEST(Protocol, GapCounterCountsMissedSequenceNumbers) {
  demlab::bus::GapCounter g;
  pb::Envelope e = frame(1);
  for (std::uint64_t s : {1, 2, 5, 6, 9}) {
    e.set_seq(s);
    g.observe(e);
  }
  EXPECT_EQ(g.missed(), 4u);
  e.set_run_id("run2");  // a new run starts over
  e.set_seq(1);
  EXPECT_EQ(g.observe(e), 0u);
}

}  // namespace
