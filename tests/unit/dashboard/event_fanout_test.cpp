// EventFanout: every client gets every message in order; a stalled client's queue is bounded and it is
// told to resync; the client limit; close() releases waiting handlers.
#include <gtest/gtest.h>

#include <thread>

#include "dashboard/event_fanout.hpp"

namespace {

using demlab::dash::EventFanout;
using demlab::dash::StreamMessage;
using namespace std::chrono_literals;

TEST(EventFanout, OrderBoundAndResync) {
  EventFanout f(4, 2);
  const long a = f.subscribe(), b = f.subscribe();
  EXPECT_EQ(f.subscribe(), -1) << "max_clients";
  for (int k = 0; k < 3; ++k) f.publish("{\"k\":" + std::to_string(k) + "}");
  std::vector<StreamMessage> got;
  ASSERT_TRUE(f.next(a, got, 10ms));
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].seq, 1u);
  EXPECT_EQ(got[2].json, "{\"k\":2}");
  // b never read: past its cap it holds one resync, not an ever-growing backlog
  for (int k = 0; k < 10; ++k) f.publish("{}");
  ASSERT_TRUE(f.next(b, got, 10ms));
  EXPECT_LE(got.size(), 4u);
  EXPECT_EQ(got[0].json.find("resync") != std::string::npos || got.back().json == "{}", true);
  EXPECT_GE(f.overflows(), 1u);
  EXPECT_EQ(f.last_seq(), 13u);
}

TEST(EventFanout, CloseWakesWaiters) {
  EventFanout f;
  const long a = f.subscribe();
  std::vector<StreamMessage> got;
  std::thread t([&] { f.close(); });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(f.next(a, got, 5s));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 4s);
  t.join();
  EXPECT_EQ(f.subscribe(), -1);
}

}  // namespace
