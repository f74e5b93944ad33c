// The library diagnosis end to end on a made-up library (fake_library.hpp): observations of a known
// cause on packings the library never saw are named with their magnitude, the baseline's are `none`,
// a cause outside the catalogue is `unexplained`, and two causes with one signature are `ambiguous`.
#include <gtest/gtest.h>

#include "fake_library.hpp"
#include "library/diagnose.hpp"
#include "support/input_errors.hpp"

namespace demlab::gap::library {

using test::fake_library;
using test::observe;

namespace {
const Candidate& cand(const Library& l, const std::string& name) {
  for (const auto& c : l.catalogue)
    if (c.name == name) return c;
  throw std::runtime_error("no " + name);
}
}  // namespace

TEST(LibraryDiagnosis, NamesAHiddenCauseOnAnUnseenPackingWithItsMagnitude) {
  const auto f = fake_library(8);
  const Candidate& mu = cand(f.lib, "friction");
  const double truth = 0.40;   // off the library's magnitudes (0.53, 0.41, 0.05 below 0.59)
  const Diagnosis d = diagnose(f.lib, observe(f, "friction", truth, 50), Holdout{});
  EXPECT_EQ(d.result.verdict, "friction") << d.result.reason;
  const auto& best = d.result.cands.front();
  EXPECT_NEAR(best.best, truth, 0.25 * (mu.baseline - truth));
  EXPECT_LE(best.lo, truth);
  EXPECT_GE(best.hi, truth);
  EXPECT_GT(best.posterior, 0.9);
}

// The made-up packings depart from the mean mostly by a stiffness of their own, which moves the
// settlements exactly as a lower friction does: the hardest case for `none`. The bound is a floor for
// that adversarial case, not the validation's figure (docs/gap-library.md has those).
TEST(LibraryDiagnosis, TheBaselineOnUnseenPackingsIsMostlyNone) {
  const auto f = fake_library(8);
  int none = 0;
  for (int seed = 60; seed < 110; ++seed) none += diagnose(f.lib, observe(f, "baseline", 0, seed), Holdout{}).result.verdict == "none";
  EXPECT_GE(none, 40);
}

TEST(LibraryDiagnosis, ACauseNoCandidateHasIsUnexplained) {
  auto f = fake_library(8);
  Observations o = observe(f, "baseline", 0, 51);
  // settlements that grow three times as fast in the last third and never fail within the loads: no
  // candidate's response has that shape
  const std::size_t n = o.curve.settlement_mm.size();
  for (std::size_t k = 2 * n / 3; k < n; ++k) o.curve.settlement_mm[k] += 1.5 * static_cast<double>(k - 2 * n / 3);
  const Diagnosis d = diagnose(f.lib, o, Holdout{});
  EXPECT_EQ(d.result.verdict, "unexplained") << d.result.reason;
}

TEST(LibraryDiagnosis, TwoCandidatesWithOneSignatureAreAmbiguousAndNamed) {
  auto f = fake_library(8);
  // fluid_drag's runs replaced by friction's response, magnitude for magnitude in its span's share
  const Candidate& mu = cand(f.lib, "friction");
  const Candidate& eta = cand(f.lib, "fluid_drag");
  for (auto& r : f.lib.runs)
    if (r.point.candidate == "fluid_drag") {
      const double t = (r.point.magnitude - eta.baseline) / (eta.hi - eta.lo);
      test::Law l = test::FakeLibrary::law("friction", mu.baseline - t * (mu.hi - mu.lo), mu);
      r.result = test::run_of(f.ladder, l, test::packing(r.point.seed, f.ladder.size()), f.lib.manifest.cap_kPa);
    }
  const Diagnosis d = diagnose(f.lib, observe(f, "friction", 0.45, 52), Holdout{});
  EXPECT_EQ(d.result.verdict, "ambiguous") << d.result.reason;
  ASSERT_GE(d.result.rivals.size(), 2u);
  EXPECT_FALSE(d.result.separating_observable.empty());
}

TEST(LibraryDiagnosis, AnObservationOfAnotherProtocolIsRefusedNamingTheLoad) {
  const auto f = fake_library(3);
  Observations o = observe(f, "baseline", 0, 53);
  o.curve.load_kPa[3] += 0.5;
  EXPECT_NE(demlab::test::error_of([&] { diagnose(f.lib, o, Holdout{}); }).find("is not a step of the library's ladder"), std::string::npos);
  o = observe(f, "baseline", 0, 53);
  o.failure = {true, true, 190, 192};
  EXPECT_NE(demlab::test::error_of([&] { diagnose(f.lib, o, Holdout{}); }).find("load cap"), std::string::npos);
}

TEST(LibraryDiagnosis, ItRunsInMilliseconds) {
  const auto f = fake_library(8);
  const Diagnosis d = diagnose(f.lib, observe(f, "fluid_drag", 0.5, 54), Holdout{});
  EXPECT_LT(d.seconds, 2.0);   // 24 runs x 3 candidates x 401 magnitudes; a loose bound, the benchmark is the CLI's
  EXPECT_EQ(d.result.verdict, "fluid_drag") << d.result.reason;
}

}  // namespace demlab::gap::library

#include "library/report.hpp"

namespace demlab::gap::library {

TEST(LibraryReport, DrawsEveryCandidatesPosteriorLikelihoodAndResponse) {
  const auto f = test::fake_library(4);
  const Observations o = test::observe(f, "fluid_drag", 0.5, 55);
  const Diagnosis d = diagnose(f.lib, o, Holdout{});
  const std::string html = library_report_html(f.lib, o, d);
  EXPECT_NE(html.find("Verdict: " + d.result.verdict), std::string::npos);
  for (const auto& c : d.result.cands) EXPECT_NE(html.find("<h3>" + c.name + "</h3>"), std::string::npos) << c.name;
  // a chart of the settlements, and per candidate one of its likelihood and one of its response
  std::size_t charts = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) ++charts;
  EXPECT_EQ(charts, 1 + 2 * d.result.cands.size());
  EXPECT_EQ(html.find("<script"), std::string::npos);   // self-contained and static
}

}  // namespace demlab::gap::library
