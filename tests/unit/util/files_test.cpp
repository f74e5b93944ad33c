// write_atomic: readers see a whole old or new text, and concurrent writers of one file all succeed.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "util/errors.hpp"
#include "util/files.hpp"

namespace {

namespace fs = std::filesystem;

TEST(WriteAtomic, ConcurrentWritersOfOneFileAllSucceedAndLeaveOneWholeText) {
  const fs::path d = fs::temp_directory_path() / ("demlab-files-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const fs::path file = d / "manifest.json";
  // two sweeps rewriting one manifest: with one fixed PATH.tmp, a writer's rename found its
  // temporary already renamed away by the other and threw
  std::vector<std::string> errors(4);
  std::vector<std::thread> writers;
  for (int w = 0; w < 4; ++w)
    writers.emplace_back([&, w] {
      try {
        for (int k = 0; k < 300; ++k) demlab::write_atomic(file, std::string(1000, static_cast<char>('a' + w)));
      } catch (const std::exception& e) {
        errors[static_cast<std::size_t>(w)] = e.what();
      }
    });
  for (auto& t : writers) t.join();
  for (const auto& e : errors) EXPECT_TRUE(e.empty()) << e;
  const std::string text = demlab::read_file(file);
  ASSERT_EQ(text.size(), 1000u);
  EXPECT_EQ(text, std::string(1000, text[0]));
  // no temporary is left beside the file
  int entries = 0;
  for (const auto& e : fs::directory_iterator(d)) entries += e.path() != file;
  EXPECT_EQ(entries, 0);
  fs::remove_all(d);
}

TEST(WriteAtomic, AnUnwritableFolderIsNamed) {
  try {
    demlab::write_atomic("/nonexistent-demlab-dir/x.json", "{}");
    FAIL() << "no error";
  } catch (const demlab::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-demlab-dir/x.json"), std::string::npos) << e.what();
  }
}

}  // namespace
