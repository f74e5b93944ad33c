// Leave-one-seed-out and leave-one-candidate-out on a made-up library: every run is judged against the
// library without its seed; without its candidate too, no run is given another candidate's name with
// the confidence of a named verdict but rarely (a candidate whose response contains another's can stand
// in for it: the made-up rolling resistance softens the bed as a lower friction does).
#include <gtest/gtest.h>

#include "fake_library.hpp"
#include "library/validate.hpp"
#include "support/input_errors.hpp"
#include "util/files.hpp"
#include "util/json_read.hpp"

namespace demlab::gap::library {

TEST(LibraryValidation, JudgesEveryRunWithoutItsSeedAndWithoutItsCandidate) {
  const auto f = test::fake_library(5);
  const Validation v = validate(f.lib, Holdout{});
  ASSERT_EQ(v.seed_out.size(), f.lib.runs.size());
  EXPECT_EQ(v.candidate_out.size(), f.lib.runs.size() - 5);   // every candidate run, not the 5 baseline runs
  int base_none = 0, det = 0, det_right = 0;
  for (const auto& c : v.seed_out) {
    if (c.truth == "none") base_none += c.verdict == "none";
    else if (c.detectable && !c.at_range_end) ++det, det_right += c.verdict == c.truth;
  }
  EXPECT_GE(base_none, 4);
  ASSERT_GT(det, 20);
  EXPECT_GE(det_right, det * 7 / 10);
  // without its candidate, a run is rarely named as another
  int wrong = 0;
  for (const auto& c : v.candidate_out) {
    EXPECT_NE(c.verdict, c.truth);
    wrong += c.verdict != "none" && c.verdict != "unexplained" && c.verdict != "ambiguous";
  }
  EXPECT_LE(wrong, 3);
  const auto d = demlab::test::fresh_dir("library", "validation");
  write_validation_json(d / "validation.json", f.lib, v);
  const JsonValue j = read_json_file((d / "validation.json").string());
  EXPECT_EQ(j.number_or("summary.seed_out_detectable", -1), det);
  EXPECT_EQ(j.number_or("summary.seed_out_baseline_none", -1), base_none);
}

}  // namespace demlab::gap::library
