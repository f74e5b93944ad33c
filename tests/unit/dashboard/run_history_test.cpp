// RunHistory from made-up envelopes: the curve's points, when a step closes, the hold's drop, the
// chain statistics, liveness, and a state that is valid JSON holding all of it.
#include <gtest/gtest.h>

#include "dashboard/run_history.hpp"
#include "util/json_read.hpp"

namespace {

namespace pb = demlab::bus::pb;
using demlab::dash::RunHistory;

pb::Envelope progress(int index, double kpa, double settlement_m, unsigned chunk) {
  pb::Envelope e;
  e.set_run_id("r1");
  auto* p = e.mutable_progress();
  p->set_phase("holding");
  p->set_load_index(index);
  p->set_load_kpa(kpa);
  p->set_settlement_m(settlement_m);
  p->set_chunk(chunk);
  p->set_max_chunks(30);
  return e;
}

pb::Envelope frame(int index, double kpa, double settlement_m) {
  pb::Envelope e;
  e.set_run_id("r1");
  auto* f = e.mutable_particles();
  f->set_frame_id(7);
  f->set_load_index(index);
  f->set_load_kpa(kpa);
  f->set_tag("load_step");
  f->set_settlement_m(settlement_m);
  f->set_n(2);
  for (int k = 0; k < 2; ++k) {
    f->add_id(10 + k);
    f->add_radius(1.7e-3);
    for (double x : {0.01 * (k + 1), 0.0, 0.02}) f->add_position(x);
  }
  return e;
}

TEST(RunHistory, StepsCloseOnTheirFrameOrOnALaterStep) {
  RunHistory h;
  EXPECT_EQ(h.run_state(1000), "waiting");
  h.observe_progress(progress(0, 5.886, 0.002, 1), 1000);
  h.observe_progress(progress(0, 5.886, 0.0021, 2), 1100);
  ASSERT_EQ(h.steps().size(), 1u);
  EXPECT_FALSE(h.steps().at(0).closed);
  const std::string u = h.observe_frame(frame(0, 5.886, 0.00212), 1200);
  EXPECT_NE(u.find("\"closed\":{\"index\":0"), std::string::npos) << u;
  EXPECT_TRUE(h.steps().at(0).closed);
  EXPECT_DOUBLE_EQ(h.steps().at(0).settlement_m, 0.00212) << "the frame's settlement is the step's end";
  EXPECT_EQ(h.steps().at(0).closed_ms, 1200);
  // step 1's frame is lost (PUB dropped it): step 2's first progress closes step 1
  h.observe_progress(progress(1, 10.886, 0.0025, 1), 1300);
  const std::string u2 = h.observe_progress(progress(2, 15.886, 0.0030, 1), 1400);
  EXPECT_TRUE(h.steps().at(1).closed);
  EXPECT_NE(u2.find("\"closed\":{\"index\":1"), std::string::npos) << u2;
  EXPECT_FALSE(h.steps().at(2).closed);
  EXPECT_EQ(h.run_state(1500), "running");
  EXPECT_EQ(h.run_state(1400 + RunHistory::kGoneMs + 1), "gone");
}

TEST(RunHistory, SettlementIsRelativeToStepZeroAndTheHoldDropToTheStepBefore) {
  RunHistory h;
  h.observe_frame(frame(0, 5.886, 0.002), 100);
  const std::string u = h.observe_progress(progress(1, 10.886, 0.0025, 1), 200);
  // as load_settlement.csv: 2.5 mm - 2.0 mm; the hold's first chunk dropped 0.5 mm from step 0's end
  EXPECT_NE(u.find("\"settlement_mm\":0.50000"), std::string::npos) << u;
  EXPECT_NE(u.find("\"drop_mm\":0.50000"), std::string::npos) << u;
  h.observe_progress(progress(1, 10.886, 0.0027, 2), 300);
  const demlab::JsonValue s = demlab::parse_json(h.state_json(400, 9), "state");
  EXPECT_EQ(s.number_or("seq", -1), 9);
  ASSERT_EQ(s.find("steps")->items.size(), 2u);
  EXPECT_NEAR(s.find("steps")->items[1].number_or("settlement_mm", -1), 0.7, 1e-9);
  EXPECT_EQ(s.find("hold")->find("drop_mm")->items.size(), 2u);
  EXPECT_EQ(s.find("frame")->find("id")->items.size(), 2u);
  EXPECT_NEAR(s.find("frame")->find("x_mm")->items[1].number, 20.0, 1e-9);
}

TEST(RunHistory, ChainsLivenessEventsAndVerdict) {
  RunHistory h;
  pb::Envelope c;
  auto* r = c.mutable_chains();
  r->set_frame_id(7);
  r->set_load_index(3);
  r->set_chains(12);
  r->set_load_share(0.31);
  for (int k : {0, 3, 5}) r->add_chain_offsets(k);
  for (int id : {1, 2, 3, 4, 5}) r->add_chain_ids(id);
  const std::string u = h.observe_chains(c, 500);
  EXPECT_EQ(u.find('\n'), std::string::npos);
  EXPECT_NE(u.find("\"offsets\":[0,3,5]"), std::string::npos) << u;
  pb::Envelope ev;
  ev.mutable_event()->set_level("warning");
  ev.mutable_event()->set_text("load-controller lost");
  h.observe_event(ev, 600);
  demlab::dash::Verdict v;
  v.known = v.complete = v.failure = true;
  v.load_before_kpa = 40;
  v.load_after_kpa = 45;
  const std::string vu = h.observe_verdict(v);
  EXPECT_NE(vu, "");
  EXPECT_EQ(vu.find('\n'), std::string::npos) << "an SSE data field is one line";
  EXPECT_EQ(h.observe_verdict(v), "") << "an unchanged verdict is not streamed again";
  EXPECT_EQ(h.run_state(700), "finished");
  const demlab::JsonValue s = demlab::parse_json(h.state_json(700, 1), "state");
  EXPECT_EQ(s.find("chain_stats")->items.size(), 1u);
  EXPECT_EQ(s.find("events")->items.size(), 1u);
  EXPECT_TRUE(s.bool_or("verdict.failure", false));
  EXPECT_EQ(s.string_or("status.controller", ""), "done");
  EXPECT_EQ(s.number_or("status.analyzer_age_ms", -1), 200);
}

}  // namespace
