// The local pool's thread share: a batch with fewer cases than free slots gives each case the slots
// that would idle; a full batch keeps the threads asked for.
#include <gtest/gtest.h>

#include "cli/executor.hpp"

namespace demlab::cli {
namespace {

TEST(Executor, ALoneCaseTakesTheSlotsThatWouldIdle) {
  EXPECT_EQ(threads_for_start(1, 2, 1), 2);    // -j 2 --threads 1, one refit left: both cores
  EXPECT_EQ(threads_for_start(1, 2, 2), 1);    // two to start: one each
  EXPECT_EQ(threads_for_start(1, 2, 9), 1);    // a long queue: as asked
  EXPECT_EQ(threads_for_start(1, 1, 1), 1);    // the other slot busy: as asked
  EXPECT_EQ(threads_for_start(2, 4, 1), 8);    // -j 4 --threads 2, one left
  EXPECT_EQ(threads_for_start(1, 5, 2), 2);    // 5 free for 2: two each, one slot idle
  EXPECT_EQ(threads_for_start(0, 2, 1), 0);    // the run's own default stays
  EXPECT_EQ(threads_for_start(1, 0, 1), 1);
}

}  // namespace
}  // namespace demlab::cli
