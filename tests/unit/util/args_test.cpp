// Args (CLI11 against a CommandSpec): a mistyped option is named as unknown wherever it stands on the
// line; a known option with no value is named as needing one; a declared option this use of the
// command does not read is refused; --help prints the declaration and checks nothing else.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "util/args.hpp"
#include "util/errors.hpp"

namespace {

const demlab::CommandSpec kSpec{"demlab gap", "demlab gap [--out DIR] [-j N] [--quiet]", "a command for the tests",
                                {{"--out", "DIR", "the folder"}, {"-j,--jobs", "N", "runs at a time"}, {"--quiet", "", "say nothing"},
                                 {"--cache", "DIR", "declared, and not read by this use"}}};

// what the command would say, or "" when it accepts the line
std::string complaint(std::vector<std::string> line) {
  std::vector<char*> argv;
  for (auto& s : line) argv.push_back(s.data());
  try {
    const demlab::Args a(kSpec, static_cast<int>(argv.size()), argv.data());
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
  EXPECT_EQ(complaint({"--out", "d", "--overwrite"}), "demlab gap: unknown option --overwrite (demlab gap --help lists the options)");
  EXPECT_EQ(complaint({"--overwrite", "x", "--out", "d"}), "demlab gap: unknown option --overwrite (demlab gap --help lists the options)");
}

TEST(Args, AKnownOptionLastOnTheLineNeedsAValue) {
  EXPECT_EQ(complaint({"--quiet", "--out"}), "demlab gap: option --out needs a value");
  EXPECT_EQ(complaint({"--out", "d", "--jobs"}), "demlab gap: option --jobs needs a value");
  EXPECT_EQ(complaint({"--out", "d", "--quiet"}), "");
  EXPECT_EQ(complaint({"--out=d", "--jobs", "2"}), "");
  EXPECT_EQ(complaint({"--out", "d", "-j", "x"}), "demlab gap: --jobs = 'x' is not an integer");
}

TEST(Args, ADeclaredOptionThatIsNotReadIsRefused) {
  EXPECT_EQ(complaint({"--out", "d", "--cache", "c"}), "demlab gap: unknown option --cache");
}

TEST(Args, NegativeNumbersAreValuesAndPositionalsKeepTheirOrder) {
  std::vector<std::string> line{"selftest", "--out", "-3", "x", "--jobs=-2"};
  std::vector<char*> argv;
  for (auto& s : line) argv.push_back(s.data());
  const demlab::Args a(kSpec, static_cast<int>(argv.size()), argv.data());
  EXPECT_EQ(a.option("--out", ""), "-3");
  EXPECT_EQ(a.integer("--jobs", 1), -2);
  ASSERT_EQ(a.positional_count(), 2u);
  EXPECT_EQ(a.positional(0, "SUB"), "selftest");
  EXPECT_EQ(a.positional(1, "DIR"), "x");
}

TEST(Args, HelpPrintsTheSynopsisAndEveryOptionAndChecksNothingElse) {
  std::vector<std::string> line{"--nonsense", "--help"};
  std::vector<char*> argv;
  for (auto& s : line) argv.push_back(s.data());
  const demlab::Args a(kSpec, static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(a.help());
  EXPECT_EQ(a.help_text().rfind("usage: demlab gap [--out DIR] [-j N] [--quiet]\n  a command for the tests\n", 0), 0u) << a.help_text();
  for (const char* o : {"--out DIR", "-j,--jobs N", "--quiet", "runs at a time"})
    EXPECT_NE(a.help_text().find(o), std::string::npos) << o << " in " << a.help_text();
}

TEST(Args, ReadingAnUndeclaredOptionIsAProgrammerError) {
  std::vector<char*> argv;
  const demlab::Args a(kSpec, 0, argv.data());
  EXPECT_THROW((void)a.option("--typo", ""), std::logic_error);
}

}  // namespace
