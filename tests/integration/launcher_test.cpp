// docker/launch.sh: the compose file's topology (three processes over TCP on fixed ports) without a
// container engine. It must run the tiny scenario to failure and leave a complete results folder.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

TEST(DockerLauncher, RunsTheThreeServicesOverTcpToFailure) {
  const fs::path out = fs::temp_directory_path() / ("demlab-launch-" + std::to_string(getpid()));
  fs::remove_all(out);
  const int base = 20000 + static_cast<int>(getpid() % 20000);
  const std::string cmd = "PORT_BASE=" + std::to_string(base) + " DEMLAB_BIN_DIR=" + fs::path(DEMLAB_SOLVER_BIN).parent_path().string() +
                          "/../bin-of-test bash " + DEMLAB_SOURCE_DIR + "/docker/launch.sh " + DEMLAB_SOURCE_DIR +
                          "/tests/data/tiny.toml " + out.string();
  // the programs live in three build folders; give the launcher one folder with all three
  const fs::path bin = fs::path(DEMLAB_SOLVER_BIN).parent_path() / "../bin-of-test";
  fs::create_directories(bin);
  for (const char* p : {DEMLAB_SOLVER_BIN, DEMLAB_CONTROLLER_BIN, DEMLAB_ANALYZER_BIN}) {
    const fs::path link = bin / fs::path(p).filename();
    fs::remove(link);
    fs::create_symlink(p, link);
  }
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st));
  std::ifstream log(out / "logs" / "load-controller.log");
  std::stringstream ls;
  ls << log.rdbuf();
  ASSERT_EQ(WEXITSTATUS(st), 0) << ls.str();
  std::ifstream f(out / "summary.json");
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_NE(ss.str().find("\"detected\": true"), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("\"chain_reports_missing\": 0"), std::string::npos) << ss.str();
  EXPECT_TRUE(fs::exists(out / "results.h5"));
}

}  // namespace
