#include "core/materials.hpp"

#include <gtest/gtest.h>

#include "util/errors.hpp"

namespace demlab::dem {
namespace {

// contact-model.md §0 gives these project numbers to 5 significant digits.
constexpr double kRel5 = 5e-5;  // tolerance: the reference values are printed with 5 digits

TEST(MaterialTable, MixesPdmsAndRigidLikeLiggghts) {
  MaterialTable t;
  const int pdms = t.add({"pdms", 21.97e6, 0.495, 970.0});
  const int wall = t.add({"wall", 2.1e11, 0.3, 0.0});
  t.set_pair(pdms, pdms, {0.59, 0.6, 0.0});
  t.set_pair(pdms, wall, {0.5, 0.7, 0.0});
  t.set_pair(wall, wall, {0.5, 0.7, 0.0});
  t.finalize();
  EXPECT_NEAR(t.pair(pdms, pdms).y_eff / 14.550e6, 1.0, kRel5);
  EXPECT_NEAR(t.pair(pdms, pdms).g_eff / 2.4411e6, 1.0, kRel5);
  EXPECT_NEAR(t.pair(pdms, wall).y_eff / 29.097e6, 1.0, kRel5);
  EXPECT_NEAR(t.pair(pdms, wall).g_eff / 4.8818e6, 1.0, kRel5);
  EXPECT_NEAR(t.pair(pdms, pdms).beta, -0.160493, 1e-6);
  EXPECT_NEAR(t.pair(wall, pdms).beta, -0.112808, 1e-6);
}

TEST(MaterialTable, RejectsNonPhysicalValuesNamingThem) {
  MaterialTable t;
  try {
    t.add({"bad", 1e7, 0.5, 1000});
    FAIL() << "poisson 0.5 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("poisson_ratio"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(-1, 0.5)"), std::string::npos) << e.what();
  }
  const int a = t.add({"ok", 1e7, 0.3, 1000});
  EXPECT_THROW(t.set_pair(a, a, {-0.1, 0.5, 0}), InputError);
  EXPECT_THROW(t.set_pair(a, a, {0.1, 0.0, 0}), InputError);
  EXPECT_THROW(t.set_pair(a, a, {0.1, 1.01, 0}), InputError);
  EXPECT_THROW(t.finalize(), InputError);  // pair never set
}

TEST(RayleighTime, MatchesLiggghtsCheckTimestepForSmallestGrain) {
  // contact-model.md §5: R_min = 1.625 mm gives T_R = 6.127e-5 s
  EXPECT_NEAR(rayleigh_time(1.625e-3, {"pdms", 21.97e6, 0.495, 970.0}) / 6.127e-5, 1.0, 1e-3);
}

}  // namespace
}  // namespace demlab::dem
