// Agreement with LIGGGHTS on the same test (issue #4): scenarios/quick-liggghts-bed.toml starts from
// LIGGGHTS's settled case-a bed (tests/data/liggghts/data/settled_a.dump.gz) with the reference's
// protocol (servo footing, dead-load surcharge, the hold rule), and must reproduce case a
// (tests/data/liggghts/results/case_a.csv): settlements within 15 % at 14.7, 30.4 and 50.0 kPa, and the
// failure within two ladder steps (2 x 1.962 kPa) of LIGGGHTS's 61.80 kPa.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include "support/cli_run.hpp"

namespace {

namespace fs = std::filesystem;

std::map<long, double> curve(const fs::path& csv) {
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  std::map<long, double> out;  // load in mPa-steps (rounded to 1e-3 kPa) -> settlement [mm]
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string a, b, c;
    std::getline(ss, a, ',');
    std::getline(ss, b, ',');
    if (line.rfind("load_kPa", 0) == 0) continue;
    // our CSV: step,load_kPa,settlement_mm,...; LIGGGHTS: load_kPa,settlement_mm
    if (std::getline(ss, c, ','))
      out[std::lround(std::stod(b) * 1000)] = std::stod(c);
    else
      out[std::lround(std::stod(a) * 1000)] = std::stod(b);
  }
  return out;
}

using demlab::test::read;

double json_number(const std::string& s, const std::string& key) {
  const auto p = s.find("\"" + key + "\"");
  return p == std::string::npos ? NAN : std::atof(s.c_str() + s.find(':', p) + 1);
}

TEST(LiggghtsAgreement, CaseASettlementsAndFailure) {
  const fs::path out = fs::temp_directory_path() / ("demlab-casea-" + std::to_string(getpid()));
  fs::remove_all(out);
  const std::string cmd = std::string(DEMLAB_BINARY) + " run " + DEMLAB_SOURCE_DIR + "/scenarios/quick-liggghts-bed.toml --out " +
                          out.string() + " --quiet > " + out.string() + ".log 2>&1";
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << read(out.string() + ".log");
  const auto ours = curve(out / "load_settlement.csv");
  const auto ref = curve(fs::path(DEMLAB_LIGGGHTS_DATA_DIR) / "results/case_a.csv");
  for (long p : {14715L, 30411L, 50031L}) {
    ASSERT_TRUE(ours.count(p) && ref.count(p)) << "no settlement at " << p / 1000.0 << " kPa";
    const double rel = ours.at(p) / ref.at(p) - 1.0;
    EXPECT_LT(std::fabs(rel), 0.15) << "at " << p / 1000.0 << " kPa: demlab " << ours.at(p) << " mm, LIGGGHTS " << ref.at(p) << " mm";
    std::printf("settlement at %.3f kPa: demlab %.3f mm, LIGGGHTS %.3f mm (%+.1f %%)\n", p / 1000.0, ours.at(p), ref.at(p), 100 * rel);
  }
  const std::string summary = read(out / "summary.json");
  ASSERT_NE(summary.find("\"detected\": true"), std::string::npos) << summary;
  const double after = json_number(summary, "load_after_kPa");
  std::printf("failure: demlab between %.3f and %.3f kPa, LIGGGHTS at 61.803 kPa\n", json_number(summary, "load_before_kPa"), after);
  EXPECT_LE(std::fabs(after - 61.803), 2 * 1.962 + 1e-6) << summary;
}

}  // namespace
