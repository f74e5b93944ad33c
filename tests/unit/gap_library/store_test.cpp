// The library on disk: a run exported and read back is the run; a library of other physics, or whose
// scenario was edited, is refused with a message that says what to do.
#include <gtest/gtest.h>

#include <fstream>

#include "core/physics.hpp"
#include "library/store.hpp"
#include "support/input_errors.hpp"
#include "util/files.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;

namespace {
// a library folder with the quick scenario and one hand-written run
fs::path small_library(const std::string& name, const std::string& fingerprint) {
  const fs::path d = demlab::test::fresh_dir("library", name);
  const std::string text = read_file(std::string(DEMLAB_SOURCE_DIR) + "/scenarios/quick.toml");
  write_atomic(d / "scenario.toml", text);
  Manifest m;
  m.fingerprint = fingerprint;
  m.scenario_hash = hash_hex(text);
  m.seeds = 2;
  m.cap_kPa = 150;
  m.created = m.updated = "2026-12-25T00:00:00Z";
  write_manifest(d, m);
  const fs::path run = d / "a-run";
  fs::create_directories(run);
  write_atomic(run / "load_settlement.csv",
               "load_kPa,settlement_mm,converged,chunks,sim_time_s,first_chunk_mm\n5.886,0,1,3,0.009,0\n6.867,0.1,1,4,0.012,0.08\n7.848,0.25,0,60,0.18,0.1\n");
  write_atomic(run / "summary.json", R"({"complete": true, "failure": {"detected": true, "load_before_kPa": 6.867, "load_after_kPa": 7.848}, "last_load_kPa": 7.848, "wall_time_s": 12.5})");
  return d;
}
}  // namespace

TEST(LibraryStore, AnExportedRunReadsBackWithItsPointAndRows) {
  const fs::path d = small_library("roundtrip", dem::physics_fingerprint());
  export_run(d, "run-1", Point{"friction", -1, 0.41, 1}, d / "a-run", {});
  EXPECT_TRUE(has_run(d, "run-1"));
  const Library L = read_library(d);
  ASSERT_EQ(L.runs.size(), 1u);
  EXPECT_EQ(L.runs[0].point.candidate, "friction");
  EXPECT_EQ(L.runs[0].point.direction, -1);
  EXPECT_DOUBLE_EQ(L.runs[0].point.magnitude, 0.41);
  EXPECT_EQ(L.runs[0].point.seed, 1);
  EXPECT_EQ(L.runs[0].result.curve.settlement_mm, (std::vector<double>{0, 0.1, 0.25}));
  EXPECT_DOUBLE_EQ(L.runs[0].result.wall_time_s, 12.5);
  EXPECT_EQ(L.manifest.cap_kPa, 150);
}

TEST(LibraryStore, ALibraryOfOtherPhysicsIsRefusedWithHowToRebuildIt) {
  const fs::path d = small_library("stale", "dem-physics-0");
  const std::string e = demlab::test::error_of([&] { read_library(d); });
  EXPECT_NE(e.find("dem-physics-0"), std::string::npos) << e;
  EXPECT_NE(e.find(dem::physics_fingerprint()), std::string::npos) << e;
  EXPECT_NE(e.find("demlab gap library build --scenario"), std::string::npos) << e;
  EXPECT_NO_THROW(read_library(d, false));   // `library info` still shows it
}

TEST(LibraryStore, AnEditedScenarioOrABrokenManifestIsNamed) {
  const fs::path d = small_library("edited", dem::physics_fingerprint());
  std::ofstream(d / "scenario.toml", std::ios::app) << "\n# edited\n";
  EXPECT_NE(demlab::test::error_of([&] { read_library(d); }).find("does not match manifest.json's scenario_hash"), std::string::npos);
  write_atomic(d / "manifest.json", R"({"fingerprint": "x"})");
  EXPECT_NE(demlab::test::error_of([&] { read_manifest(d); }).find("lacks the key 'scenario_hash'"), std::string::npos);
  write_atomic(d / "manifest.json", "{not json");
  EXPECT_NE(demlab::test::error_of([&] { read_manifest(d); }).find("not valid JSON"), std::string::npos);
  EXPECT_NE(demlab::test::error_of([&] { read_manifest(d / "nowhere"); }).find("is " + (d / "nowhere").string() + " a response library"), std::string::npos);
}

}  // namespace demlab::gap::library
