// The library's field rows (library/fields.hpp): the field loads, fields.csv, a run's field rows read
// into the observable vector, the protocol of an observation's fields, and field rows carried
// through a diagnosis on the made-up library.
#include <gtest/gtest.h>

#include <fstream>

#include "core/fields.hpp"
#include "core/photoelastic.hpp"
#include "fake_library.hpp"
#include "library/diagnose.hpp"
#include "library/fields.hpp"
#include "library/observe.hpp"
#include "support/input_errors.hpp"

namespace demlab::gap::library {

using demlab::test::error_of;
using test::fake_library;
using test::observe;

TEST(LibraryFields, TheFieldLoadsAreLadderStepsAtOrBelowAThirdAndTwoThirdsOfTheMedianFailure) {
  const auto f = fake_library(2);
  // median 65 kPa: 21.67 -> 20.601 (14.715 + 3 x 1.962), 43.33 -> 42.183 (14.715 + 14 x 1.962)
  const std::vector<double> fl = field_loads({200, 60, 50, 70}, f.ladder);
  ASSERT_EQ(fl.size(), 2u);
  EXPECT_NEAR(fl[0], 20.601, 1e-3);
  EXPECT_NEAR(fl[1], 42.183, 1e-3);
  // a baseline failing below the ladder's second step gives one load, not a repeat
  EXPECT_EQ(field_loads({6.0, 6.0}, f.ladder).size(), 1u);
}

TEST(LibraryFields, FieldsCsvRoundTripsAndAMalformedLineIsNamed) {
  const auto d = demlab::test::fresh_dir("gap-library", "fields");
  const FieldTable t = {{20.601, "shear_strain", "under_foundation", 0.125}, {20.601, "chain_statistic", "mean_length", 4.5}};
  write_fields_csv(d / "fields.csv", t);
  const FieldTable back = read_fields_csv(d / "fields.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_DOUBLE_EQ(field_value(back, 20.601, "shear_strain", "under_foundation"), 0.125);
  EXPECT_DOUBLE_EQ(field_value(back, 20.6012, "chain_statistic", "mean_length"), 4.5);
  EXPECT_TRUE(std::isnan(field_value(back, 42.183, "chain_statistic", "mean_length")));
  std::ofstream(d / "bad.csv") << "load_kPa,observable,name,value\n20.601,shear_strain,nowhere,0.1\n";
  const std::string e = error_of([&] { read_fields_csv(d / "bad.csv"); });
  EXPECT_NE(e.find("bad.csv: line 2"), std::string::npos) << e;
}

TEST(LibraryFields, ARunsFieldRowsAreReadFromItsTableAndARunWithoutOneIsNamed) {
  auto f = fake_library(2);
  const double load = f.lib.manifest.field_loads_kPa.at(1);
  Feature strain;
  strain.observable = "shear_strain";
  strain.region = "under_foundation";
  strain.load_kPa = load;
  Feature chains;
  chains.observable = "chain_statistic";
  chains.statistic = "mean_length";
  chains.load_kPa = load;
  Feature settle;
  settle.observable = "settlement";
  settle.load_kPa = 20.601;
  LibraryRun& run = f.lib.runs.front();
  const Eigen::VectorXd y = library_rows({settle, strain, chains}, run, f.ladder.front());
  EXPECT_DOUBLE_EQ(y[1], field_value(run.fields, load, "shear_strain", "under_foundation"));
  EXPECT_DOUBLE_EQ(y[2], field_value(run.fields, load, "chain_statistic", "mean_length"));
  EXPECT_NEAR(y[0], predict({settle}, run.result, f.ladder.front())[0], 1e-12);
  run.fields.clear();
  run.has_fields = false;
  const std::string e = error_of([&] { library_rows({settle, strain}, run, f.ladder.front()); });
  EXPECT_NE(e.find(run.id + " has no fields.csv"), std::string::npos) << e;
}

TEST(LibraryFields, FieldsAtOtherLoadsAndPhotoelasticImagesAreRefusedByName) {
  const auto f = fake_library(2);
  Observations o = observe(f, "none", 0, 60);
  auto cs = std::make_shared<ChainStatistics>();
  cs->file = "obs/fields.h5";
  cs->load_kPa = {30.411};   // the fake library's field loads are 18.639 and 38.259 kPa (of a 60 kPa failure)
  cs->names = {"mean_length"};
  cs->values = {{4.0}};
  cs->sigma = {{}};
  o.chains = cs;
  const std::string e = error_of([&] { check_protocol(f.lib, o); });
  EXPECT_NE(e.find("the chain statistics at 30.411 kPa"), std::string::npos) << e;
  EXPECT_NE(e.find("has field rows at 18.639 kPa, 38.259 kPa only"), std::string::npos) << e;
  cs->load_kPa = {38.259};
  EXPECT_EQ(error_of([&] { check_protocol(f.lib, o); }), "");
  o.images.push_back(std::make_shared<PhotoelasticImage>());
  EXPECT_NE(error_of([&] { check_protocol(f.lib, o); }).find("photoelastic images"), std::string::npos);
}

TEST(LibraryFields, AChainRowOfTheObservationIsFittedWithTheCurve) {
  const auto f = fake_library(8);
  Observations o = observe(f, "rolling_resistance", 0.2, 61);
  const double load = f.lib.manifest.field_loads_kPa.at(1);
  // the made-up law's chain length at the truth, on this packing
  test::Law l;
  for (const Candidate& c : f.lib.catalogue)
    if (c.name == "rolling_resistance") l = test::FakeLibrary::law(c.name, 0.2, c);
  auto cs = std::make_shared<ChainStatistics>();
  cs->file = "obs/fields.h5";
  cs->load_kPa = {load};
  cs->names = {"mean_length"};
  cs->values = {{4.0 + 2.0 * l.strong + 0.1 * test::packing(61, f.ladder.size()).fail}};
  cs->sigma = {{0.05}};
  o.chains = cs;
  const Diagnosis d = diagnose(f.lib, o, Holdout{});
  std::size_t row = d.features.size();
  for (std::size_t k = 0; k < d.features.size(); ++k)
    if (d.features[k].observable == "chain_statistic") row = k;
  ASSERT_LT(row, d.features.size());
  EXPECT_EQ(d.result.verdict, "rolling_resistance") << d.result.reason;
  // the best fit predicts the observed chain length within its noise
  std::size_t c = 0;
  while (d.candidates[c].name != "rolling_resistance") ++c;
  const Eigen::Index i = static_cast<Eigen::Index>(row);
  const double sd = std::sqrt(d.at_best[c].packing(i, i) + d.at_best[c].emulator(i, i) + 0.05 * 0.05);
  EXPECT_LT(std::fabs(d.at_best[c].mean[i] - d.features[row].observed), 3 * sd);
}

}  // namespace demlab::gap::library
