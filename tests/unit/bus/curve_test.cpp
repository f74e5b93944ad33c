// CURVE key files and allow-lists: round trip, keys containing '#' (a Z85 character), clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "bus/curve.hpp"
#include "util/errors.hpp"

namespace {

namespace fs = std::filesystem;
using namespace demlab::bus;

fs::path tmp(const std::string& name) { return fs::temp_directory_path() / ("demlab-curve-" + std::to_string(getpid()) + "-" + name); }

TEST(Curve, KeyFileRoundTripAndHashInKeys) {
  KeyPair k;
  for (int tries = 0; tries < 10000; ++tries) {
    k = generate_keypair();
    if (k.public_key.find('#') != std::string::npos) break;
  }
  ASSERT_NE(k.public_key.find('#'), std::string::npos) << "no key with '#' in 10,000 tries";
  write_keypair(tmp("k").string(), k);
  const KeyPair r = read_keypair(tmp("k").string());
  EXPECT_EQ(r.public_key, k.public_key);
  EXPECT_EQ(r.secret_key, k.secret_key);
  std::ofstream(tmp("allow")) << "# comment line\n  \n" << k.public_key << "\n  # indented comment\n";
  const auto allow = read_allow_list(tmp("allow").string());
  ASSERT_EQ(allow.size(), 1u);
  EXPECT_EQ(allow[0], k.public_key);
}

TEST(Curve, MalformedFilesNameFileAndLine) {
  std::ofstream(tmp("bad")) << "public tooshort\n";
  try {
    read_keypair(tmp("bad").string());
    FAIL();
  } catch (const demlab::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(tmp("bad").string() + ":1"), std::string::npos) << e.what();
  }
  std::ofstream(tmp("badallow")) << generate_keypair().public_key << "\nnot-a-key\n";
  try {
    read_allow_list(tmp("badallow").string());
    FAIL();
  } catch (const demlab::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(":2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_keypair(tmp("missing").string()), demlab::InputError);
}

}  // namespace
