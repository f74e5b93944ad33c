// AccessPolicy and the token file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "dashboard/access.hpp"
#include "util/errors.hpp"

namespace {

namespace fs = std::filesystem;
using demlab::dash::AccessPolicy;

TEST(Access, LoopbackNeedsNoTokenOtherAddressesDo) {
  EXPECT_TRUE(demlab::dash::is_loopback_default("127.0.0.1"));
  EXPECT_TRUE(demlab::dash::is_loopback_default("::1"));
  EXPECT_FALSE(demlab::dash::is_loopback_default("0.0.0.0"));
  EXPECT_FALSE(demlab::dash::is_loopback_default("127.0.0.2"));
  EXPECT_EQ(AccessPolicy().check("", ""), 0);
  const AccessPolicy p("0123456789abcdef0123456789abcdef");
  EXPECT_EQ(p.check("", ""), 401);
  EXPECT_EQ(p.check("", "0123456789abcdef0123456789abcdee"), 403);
  EXPECT_EQ(p.check("", "0123456789abcdef"), 403) << "a prefix is not the token";
  EXPECT_EQ(p.check("", "0123456789abcdef0123456789abcdef"), 0);
  EXPECT_EQ(p.check("Bearer 0123456789abcdef0123456789abcdef", ""), 0);
  EXPECT_EQ(p.check("Basic abc", ""), 401);
}

TEST(Access, TokenFileIsCreatedPrivateAndReadBack) {
  const fs::path d = fs::temp_directory_path() / ("demlab-token-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string t = demlab::dash::load_or_create_token((d / "t").string());
  EXPECT_EQ(t.size(), 32u);
  EXPECT_EQ(fs::status(d / "t").permissions() & (fs::perms::group_all | fs::perms::others_all), fs::perms::none);
  EXPECT_EQ(demlab::dash::load_or_create_token((d / "t").string()), t);
  EXPECT_NE(demlab::dash::generate_token(), t);
  std::ofstream(d / "bad") << "not a token!\n";
  EXPECT_THROW(demlab::dash::load_or_create_token((d / "bad").string()), demlab::InputError);
  EXPECT_THROW(demlab::dash::load_or_create_token((d / "no-such-dir" / "t").string()), demlab::InputError);
  fs::remove_all(d);
}

}  // namespace
