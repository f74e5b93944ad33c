// The selftest's draws: off the library's grid, on seeds the library never used, the same for the same seed.
#include <gtest/gtest.h>

#include "library/selftest.hpp"

namespace demlab::gap::library {

TEST(LibrarySelftest, DrawsOffGridOnSeedsTheLibraryNeverUsesAndRepeatsItsDraws) {
  const std::vector<std::string> names = {"friction", "fluid_drag"};
  const std::vector<std::pair<double, double>> ranges = {{0.34, 0.49}, {0.3, 1.0}};
  const auto a = draw_trials(names, ranges, 2, 40), b = draw_trials(names, ranges, 2, 40), c = draw_trials(names, ranges, 3, 40);
  int none = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].truth, b[k].truth);
    EXPECT_EQ(a[k].magnitude, b[k].magnitude);
    EXPECT_GE(a[k].seed_index, 1000);   // the library's seeds are 0..K-1
    EXPECT_NE(a[k].seed_index, c[k].seed_index);
    none += a[k].truth == "none";
    if (a[k].truth == "friction") {
      EXPECT_TRUE(a[k].magnitude >= 0.34 && a[k].magnitude <= 0.49);
    }
    if (a[k].truth == "fluid_drag") {
      EXPECT_TRUE(a[k].magnitude >= 0.3 && a[k].magnitude <= 1.0);
    }
  }
  EXPECT_GT(none, 3);    // about a third of 40
  EXPECT_LT(none, 25);
}

}  // namespace demlab::gap::library
