// Args: a mistyped option is named as unknown wherever it stands on the line; a known option with no
// value is named as needing one.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "util/args.hpp"
#include "util/errors.hpp"

namespace {

// what the command would say, or "" when it accepts the line
std::string complaint(std::vector<std::string> line) {
  std::vector<char*> argv;
  for (auto& s : line) argv.push_back(s.data());
  try {
    const demlab::Args a("demlab gap", static_cast<int>(argv.size()), argv.data(), {"--quiet"});
    (void)a.option("--out", "");
    (void)a.integer("--jobs", 1);
    (void)a.flag("--quiet");
    a.reject_unknown();
  } catch (const demlab::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Args, AMistypedOptionIsUnknownEvenWhenItIsLastOnTheLine) {
  EXPECT_EQ(complaint({"--out", "d", "--overwrite"}), "demlab gap: unknown option --overwrite");
  EXPECT_EQ(complaint({"--overwrite", "x", "--out", "d"}), "demlab gap: unknown option --overwrite");
}

TEST(Args, AKnownOptionLastOnTheLineNeedsAValue) {
  EXPECT_EQ(complaint({"--quiet", "--out"}), "demlab gap: option --out needs a value");
  EXPECT_EQ(complaint({"--out", "d", "--jobs"}), "demlab gap: option --jobs needs a value");
  EXPECT_EQ(complaint({"--out", "d", "--quiet"}), "");
  EXPECT_EQ(complaint({"--out=d", "--jobs", "2"}), "");
}

}  // namespace
