// Photoelastic observations (gap/core/photoelastic.hpp): a diametrically loaded grain against the
// stress-optic law, occlusion by the grain nearest the camera, G² of images with a known gradient, the
// regions' shares, the fields.h5 reader and its errors, and the g2_share rows of the observable vector,
// predicted from a results file's snapshots.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/fields.hpp"
#include "core/gap.hpp"
#include "core/photoelastic.hpp"
#include "h5/results_file.hpp"
#include "support/input_errors.hpp"
#include "util/errors.hpp"

namespace demlab::gap {
namespace {

namespace fs = std::filesystem;
using test::error_of;
constexpr double kPi = 3.14159265358979323846;

// A grain loaded by two opposite wall contacts (j = -1) along z with force F [N] each.
struct Grain {
  double x, y, z, r, force;
};

// Two snapshots (the first load step at 5 kPa and one at `load`) of grains at rest, each loaded
// diametrically along z by its own force at the second; the footing's centre line at x 50 mm, its base
// at z 60 mm.
void write_run(const fs::path& file, const std::vector<Grain>& grains, double load) {
  h5::ResultsFile w(file.string(), h5::ResultsFile::Mode::kCreate);
  const std::size_t n = grains.size();
  for (int k = 0; k < 2; ++k) {
    const std::string fr = "/snapshots/frame_00000" + std::to_string(k);
    std::vector<double> pos(3 * n), disp(3 * n, 0.0), rad(n);
    std::vector<std::int32_t> ci, cj;
    std::vector<double> force, point;
    for (std::size_t i = 0; i < n; ++i) {
      const Grain& g = grains[i];
      pos[3 * i] = g.x, pos[3 * i + 1] = g.y, pos[3 * i + 2] = g.z;
      rad[i] = g.r;
      for (const double side : {1.0, -1.0}) {   // the top contact pushes down, the bottom one up
        ci.push_back(static_cast<std::int32_t>(i));
        cj.push_back(-1);
        const double f = k ? g.force : 0.1 * g.force;
        force.insert(force.end(), {0.0, 0.0, -side * f});
        point.insert(point.end(), {g.x, g.y, g.z + side * g.r});
      }
    }
    w.write_array(fr + "/position", pos.data(), static_cast<long long>(n), 3);
    w.write_array(fr + "/displacement", disp.data(), static_cast<long long>(n), 3);
    w.write_array(fr + "/radius", rad.data(), static_cast<long long>(n), 1);
    w.write_array(fr + "/contacts/i", ci.data(), static_cast<long long>(ci.size()), 1);
    w.write_array(fr + "/contacts/j", cj.data(), static_cast<long long>(cj.size()), 1);
    w.write_array(fr + "/contacts/force", force.data(), static_cast<long long>(ci.size()), 3);
    w.write_array(fr + "/contacts/point", point.data(), static_cast<long long>(ci.size()), 3);
    w.set_attr(fr, "load_kPa", k ? load : 5.0);
    w.set_attr(fr, "step", static_cast<long long>(1000 * (k + 1)));
    w.set_attr(fr, "foundation_z_m", 0.06);
    w.set_attr(fr, "foundation_x_center_m", 0.05);
    w.set_attr(fr, "foundation_width_m", 0.02);
    w.set_attr(fr, "box_width_m", 0.1);
  }
}

std::vector<double> centres(double from, double to, double c) {
  std::vector<double> v;
  for (double x = from + 0.5 * c; x < to - 1e-9; x += c) v.push_back(x);
  return v;
}

TEST(Photoelastic, ADiametricallyLoadedGrainFollowsTheStressOpticLaw) {
  const fs::path d = test::fresh_dir("photoelastic", "grain");
  const double R = 0.005, F = 2.0;
  write_run(d / "results.h5", {{0.05, 0.01, 0.04, R, F}}, 20.0);
  const GrainStresses g = read_grain_stresses((d / "results.h5").string(), 20.0);
  ASSERT_EQ(g.dsigma_kPa.size(), 1u);
  // sigma_zz = (1/V) sum f_z l_z = -2 F R / V; sigma_xx = sigma_xz = 0
  const double V = 4.0 / 3.0 * kPi * R * R * R;
  EXPECT_NEAR(g.dsigma_kPa[0], 2 * F * R / V * 1e-3, 1e-12);
  EXPECT_NEAR(g.x_mm[0], 0.0, 1e-12) << "from the footing's centre line";
  EXPECT_NEAR(g.depth_mm[0], 20.0, 1e-9) << "below its base at the first load step";
  EXPECT_NEAR(g.radius_mm[0], 5.0, 1e-12);
  // fringe value twice the stress difference: half a fringe through the centre, I = sin^2(pi c / 2)
  const double fringe = 2 * g.dsigma_kPa[0];
  const std::vector<double> xs = centres(-6, 6, 0.5), ds = centres(14, 26, 0.5);
  const Eigen::MatrixXd img = synthesize_image(g, xs, ds, fringe);
  for (std::size_t i = 0; i < ds.size(); ++i)
    for (std::size_t j = 0; j < xs.size(); ++j) {
      const double r2 = xs[j] * xs[j] + (ds[i] - 20) * (ds[i] - 20);
      const double c = r2 < 25 ? std::sqrt(1 - r2 / 25) : 0.0;
      const double expect = r2 < 25 ? std::pow(std::sin(0.5 * kPi * c), 2) : 0.0;
      EXPECT_NEAR(img(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)), expect, 1e-12) << xs[j] << ", " << ds[i];
    }
  // a fringe value equal to the stress difference: a whole fringe at the centre, dark again
  const Eigen::MatrixXd one = synthesize_image(g, {-0.25, 0.25}, {19.75, 20.25}, g.dsigma_kPa[0]);
  EXPECT_LT(one(0, 0), 1e-4);
  EXPECT_NE(error_of([&] { read_grain_stresses((d / "results.h5").string(), 12.0); }).find("not one of the run's load steps"), std::string::npos);
  fs::remove_all(d);
}

TEST(Photoelastic, EachPixelShowsTheGrainNearestTheCamera) {
  // two grains at the same place in the image, one behind the other: the front one is seen, in either order
  const double R = 2.0;
  GrainStresses g;
  g.x_mm = {0, 0};
  g.depth_mm = {10, 10};
  g.radius_mm = {R, R};
  g.y_mm = {14, 4};           // the second is nearer the front pane (y = 0)
  g.dsigma_kPa = {10, 5};
  const Eigen::MatrixXd a = synthesize_image(g, {-0.5, 0.5}, {9.5, 10.5}, 20);
  std::swap(g.y_mm[0], g.y_mm[1]);
  std::swap(g.dsigma_kPa[0], g.dsigma_kPa[1]);
  const Eigen::MatrixXd b = synthesize_image(g, {-0.5, 0.5}, {9.5, 10.5}, 20);
  const double c = std::sqrt(1 - 0.5 / (R * R));
  EXPECT_NEAR(a(0, 0), std::pow(std::sin(kPi * 5 * c / 20), 2), 1e-12) << "the grain at y = 4 mm";
  EXPECT_NEAR(b(0, 0), a(0, 0), 1e-15);
}

TEST(Photoelastic, GradientSquaredOfKnownImages) {
  // a ramp I = a j along x: the x difference -a, the diagonals -a/sqrt(2) each, G^2 = (a^2 + a^2/2 + a^2/2)/4
  const double a = 0.1;
  Eigen::MatrixXd ramp(5, 6);
  for (Eigen::Index i = 0; i < 5; ++i)
    for (Eigen::Index j = 0; j < 6; ++j) ramp(i, j) = a * static_cast<double>(j);
  const Eigen::MatrixXd g = g2_map(ramp);
  EXPECT_NEAR(g(2, 3), 0.5 * a * a, 1e-15);
  EXPECT_TRUE(std::isnan(g(0, 3))) << "the border has no 8-neighbourhood";
  // the same ramp along z gives the same G^2 (isotropic up to the grid)
  EXPECT_NEAR(g2_map(Eigen::MatrixXd(ramp.transpose()))(3, 2), 0.5 * a * a, 1e-15);
  EXPECT_NEAR(g2_map(Eigen::MatrixXd::Constant(4, 4, 0.7))(1, 2), 0.0, 1e-15) << "a uniform image has no gradient";
  ramp(2, 2) = std::nan("");
  const Eigen::MatrixXd m = g2_map(ramp);
  EXPECT_TRUE(std::isnan(m(2, 2)) && std::isnan(m(1, 1)) && std::isnan(m(3, 3))) << "a masked pixel and its neighbours";
  EXPECT_NEAR(m(2, 4), 0.5 * a * a, 1e-15);
}

TEST(Photoelastic, TheRegionsShareTheImagesGradient) {
  FieldGrid grid;
  grid.foundation_width_mm = 20;
  grid.x_mm = centres(-50, 50, 1.0);
  grid.depth_mm = centres(0, 60, 1.0);
  const auto nz = static_cast<Eigen::Index>(grid.depth_mm.size()), nx = static_cast<Eigen::Index>(grid.x_mm.size());
  // uniform G^2: each region's share is its share of the pixels
  const Eigen::MatrixXd uniform = Eigen::MatrixXd::Ones(nz, nx);
  int px = 0;
  EXPECT_NEAR(g2_share(uniform, grid, *find_region("under_foundation"), nullptr, &px), 20.0 * 20.0 / (100.0 * 60.0), 1e-12);
  EXPECT_EQ(px, 400);
  EXPECT_NEAR(g2_share(uniform, grid, *find_region("sides")), 2 * 20.0 * 20.0 / (100.0 * 60.0), 1e-12);
  // everything under the foundation: share 1 there, 0 elsewhere; scaling the image changes nothing
  Eigen::MatrixXd under = Eigen::MatrixXd::Zero(nz, nx);
  for (Eigen::Index i = 0; i < 20; ++i)
    for (Eigen::Index j = 40; j < 60; ++j) under(i, j) = 3.0;
  EXPECT_NEAR(g2_share(under, grid, *find_region("under_foundation")), 1.0, 1e-12);
  EXPECT_NEAR(g2_share(Eigen::MatrixXd(7 * under), grid, *find_region("under_foundation")), 1.0, 1e-12);
  EXPECT_NEAR(g2_share(under, grid, *find_region("corners")), 0.0, 1e-12);
  // only where another map has values: the masked pixels leave the total too
  Eigen::MatrixXd mask = uniform;
  for (Eigen::Index i = 0; i < nz; ++i)
    for (Eigen::Index j = 0; j < 40; ++j) mask(i, j) = std::nan("");   // the left 40 mm
  EXPECT_NEAR(g2_share(uniform, grid, *find_region("under_foundation"), &mask), 400.0 / (60.0 * 60.0), 1e-12);
  EXPECT_EQ(g2_share(Eigen::MatrixXd::Zero(nz, nx), grid, *find_region("sides")), 0.0) << "a dark image shares nothing";
}

// grains on a square lattice of 3.5 mm in the 100 x 60 mm bed below the footing's base, each loaded by
// `force(x from the centre line, depth)` [N]
std::vector<Grain> bed(const std::function<double(double, double)>& force) {
  std::vector<Grain> g;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> y(0.004, 0.016);
  for (double z = 0.00175; z < 0.06; z += 0.0035)
    for (double x = 0.00175; x < 0.1; x += 0.0035) g.push_back({x, y(rng), z, 0.0016, force((x - 0.05) * 1e3, (0.06 - z) * 1e3)});
  return g;
}

TEST(Photoelastic, ImagesAreRowsPredictedFromARunsSnapshots) {
  const fs::path d = test::fresh_dir("photoelastic", "rows");
  // run a: a stress bulb under the footing; run b: the same load spread evenly
  const auto bulb = [](double x, double depth) { return 0.05 + 0.6 * std::exp(-(x * x + depth * depth) / (2 * 15.0 * 15.0)); };
  fs::create_directories(d / "a");
  fs::create_directories(d / "b");
  write_run(d / "a" / "results.h5", bed(bulb), 20.0);
  write_run(d / "b" / "results.h5", bed([](double, double) { return 0.2; }), 20.0);
  FieldsSpec spec;
  spec.photoelastic = true;   // at the auto fringe value
  spec.pixel_mm = 0.5;
  write_fields((d / "a").string(), {20.0}, spec, (d / "fields.h5").string());
  const auto images = read_photoelastic_images((d / "fields.h5").string());
  ASSERT_EQ(images.size(), 1u);
  const PhotoelasticImage& im = *images[0];
  EXPECT_DOUBLE_EQ(im.load_kPa, 20.0);
  EXPECT_DOUBLE_EQ(im.pixel_mm, 0.5);
  EXPECT_DOUBLE_EQ(im.fringe_kPa, auto_fringe_kPa(read_grain_stresses((d / "a" / "results.h5").string(), 20.0)));
  EXPECT_EQ(im.x_mm.size(), 200u) << "across the 100 mm box";

  Observations obs;
  obs.curve.load_kPa = {5, 10, 15, 20, 25, 30};
  obs.curve.settlement_mm = {0, 0.1, 0.2, 0.3, 0.4, 0.5};
  obs.images = images;
  const std::vector<Feature> f = make_features(obs, Holdout{});
  RunResult ra, rb;
  ra.dir = (d / "a").string();
  rb.dir = (d / "b").string();
  ra.curve = rb.curve = obs.curve;
  const Eigen::VectorXd ya = predict(f, ra, 5), yb = predict(f, rb, 5);
  int rows = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k].observable != "g2_share") continue;
    ++rows;
    EXPECT_FALSE(f[k].held_out);
    const auto i = static_cast<Eigen::Index>(k);
    EXPECT_NEAR(ya[i], f[k].observed, 1e-12) << "the run itself, without noise, predicts its image: " << f[k].region;
    if (f[k].region == "under_foundation") {
      EXPECT_GT(f[k].observed, 1.5 * yb[i]) << "the bulb puts more of the gradient under the footing than an even load";
    }
  }
  EXPECT_EQ(rows, 5);
  int held = 0;
  for (const auto& x : make_features(obs, parse_holdout("last=0.333,g2_share")))
    if (x.observable == "g2_share") {
      EXPECT_TRUE(x.held_out);
      ++held;
    }
  EXPECT_EQ(held, 5);

  // a masked part of the photograph (the left 30 mm of the box, NaN) leaves both sides' totals alike:
  // the run still predicts its own image, and the shares differ from the unmasked ones
  {
    auto masked = std::make_shared<PhotoelasticImage>(im);
    for (Eigen::Index i = 0; i < masked->intensity.rows(); ++i)
      for (std::size_t j = 0; j < masked->x_mm.size(); ++j)
        if (masked->x_mm[j] < -20) masked->intensity(i, static_cast<Eigen::Index>(j)) = std::nan("");
    masked->g2 = g2_map(masked->intensity);
    Observations om = obs;
    om.images = {masked};
    const std::vector<Feature> fm = make_features(om, Holdout{});
    const Eigen::VectorXd ym = predict(fm, ra, 5);
    int n = 0;
    for (std::size_t k = 0; k < fm.size(); ++k) {
      if (fm[k].observable != "g2_share") continue;
      ++n;
      EXPECT_NEAR(ym[static_cast<Eigen::Index>(k)], fm[k].observed, 1e-12) << fm[k].region;
      if (fm[k].region == "under_foundation") {
        for (const auto& x : f)
          if (x.observable == "g2_share" && x.region == "under_foundation") {
            EXPECT_GT(fm[k].observed, x.observed + 1e-3) << "a smaller total: a larger share";
          }
      }
    }
    EXPECT_EQ(n, 5);
  }
  // an observation's pixel noise adds its expected G² to the run's: 0.375 sigma^2 per pixel
  {
    auto noisy = std::make_shared<PhotoelasticImage>(im);
    noisy->intensity_noise = 0.1;
    const Eigen::MatrixXd clean = run_g2_map((d / "a" / "results.h5").string(), im);
    const Eigen::MatrixXd biased = run_g2_map((d / "a" / "results.h5").string(), *noisy);
    EXPECT_NEAR(biased(10, 10) - clean(10, 10), 0.375 * 0.01, 1e-15);
    // and that is what noise does on average: a flat image with Gaussian pixel errors of 0.1
    std::mt19937_64 rng(5);
    std::normal_distribution<double> nd(0.0, 0.1);
    Eigen::MatrixXd flat(200, 200);
    for (Eigen::Index i = 0; i < flat.size(); ++i) flat(i) = 0.5 + nd(rng);
    const Eigen::MatrixXd gn = g2_map(flat);
    EXPECT_NEAR(gn.block(1, 1, 198, 198).mean(), 0.375 * 0.01, 0.05 * 0.375 * 0.01);
  }
  // a results folder without contacts is named
  fs::create_directories(d / "c");
  {
    h5::ResultsFile w((d / "c" / "results.h5").string(), h5::ResultsFile::Mode::kCreate);
    const std::vector<double> p = {0.05, 0.01, 0.04}, r = {0.001};
    for (int k = 0; k < 2; ++k) {
      const std::string fr = "/snapshots/frame_00000" + std::to_string(k);
      w.write_array(fr + "/position", p.data(), 1, 3);
      w.write_array(fr + "/radius", r.data(), 1, 1);
      w.set_attr(fr, "load_kPa", k ? 20.0 : 5.0);
      w.set_attr(fr, "step", static_cast<long long>(k));
      w.set_attr(fr, "foundation_z_m", 0.06);
      w.set_attr(fr, "foundation_x_center_m", 0.05);
      w.set_attr(fr, "foundation_width_m", 0.02);
      w.set_attr(fr, "box_width_m", 0.1);
    }
  }
  RunResult rc = ra;
  rc.dir = (d / "c").string();
  EXPECT_NE(error_of([&] { predict(f, rc, 5); }).find("has no contacts"), std::string::npos);
  fs::remove_all(d);
}

TEST(Photoelastic, ABadImageIsNamedWithItsGroupAndDataset) {
  const fs::path d = test::fresh_dir("photoelastic", "bad");
  const auto make = [&](const std::string& name, const std::function<void(h5::ResultsFile&)>& edit) {
    const fs::path p = d / (name + ".h5");
    h5::ResultsFile w(p.string(), h5::ResultsFile::Mode::kCreate);
    const std::vector<double> x = {-1, 0, 1, 2}, z = {0.5, 1.5, 2.5};
    const std::vector<double> img = {0, 1, 2, 3, 4, 5, 6, 8, 9, 10, 11, 12};   // a ramp (a checkerboard has no G²)
    w.write_array("/photoelastic/p/x_mm", x.data(), 4, 1);
    w.write_array("/photoelastic/p/depth_mm", z.data(), 3, 1);
    w.write_array("/photoelastic/p/intensity", img.data(), 3, 4);
    w.set_attr("/photoelastic/p", "load_kPa", 20.0);
    w.set_attr("/photoelastic/p", "foundation_width_mm", 2.0);
    w.set_attr("/photoelastic/p", "fringe_kPa", 30.0);
    edit(w);
    return p.string();
  };
  {
    const auto good = read_photoelastic_images(make("good", [](h5::ResultsFile&) {}));
    ASSERT_EQ(good.size(), 1u);
    EXPECT_EQ(good[0]->intensity(1, 0), 4.0) << "row-major (depth, x)";
    EXPECT_EQ(good[0]->intensity(2, 3), 12.0);
    EXPECT_DOUBLE_EQ(good[0]->pixel_mm, 1.0);
  }
  const auto expect_error = [&](const std::string& name, const std::function<void(h5::ResultsFile&)>& edit, const std::string& words) {
    const std::string e = error_of([&] { read_photoelastic_images(make(name, edit)); });
    EXPECT_NE(e.find(name + ".h5"), std::string::npos) << e;
    EXPECT_NE(e.find("/photoelastic/p"), std::string::npos) << e;
    EXPECT_NE(e.find(words), std::string::npos) << e;
  };
  expect_error("fringe", [](h5::ResultsFile& w) { w.set_attr("/photoelastic/p", "fringe_kPa", -1.0); }, "fringe value");
  expect_error("uneven", [](h5::ResultsFile& w) {
    const std::vector<double> x = {-1, 0, 1, 3};
    w.write_array("/photoelastic/p/x_mm", x.data(), 4, 1);
  }, "evenly spaced");
  expect_error("oblong", [](h5::ResultsFile& w) {
    const std::vector<double> z = {0.5, 2.5, 4.5};
    w.write_array("/photoelastic/p/depth_mm", z.data(), 3, 1);
  }, "square pixels");
  expect_error("shape", [](h5::ResultsFile& w) {
    const std::vector<double> img = {0, 1, 0, 1, 1, 0, 1, 0};
    w.write_array("/photoelastic/p/intensity", img.data(), 2, 4);
  }, "intensity must be a (depth_mm, x_mm) = (3, 4) image");
  expect_error("flat", [](h5::ResultsFile& w) {
    const std::vector<double> img(12, 0.4);
    w.write_array("/photoelastic/p/intensity", img.data(), 3, 4);
  }, "no gradient");
  expect_error("inf", [](h5::ResultsFile& w) {
    std::vector<double> img = {0, 1, 2, 3, 4, 5, 6, 8, 9, 10, 11, 12};
    img[5] = INFINITY;
    w.write_array("/photoelastic/p/intensity", img.data(), 3, 4);
  }, "infinite");
  EXPECT_TRUE(read_photoelastic_images(make("none", [](h5::ResultsFile& w) { w.remove("/photoelastic"); })).empty());
  fs::remove_all(d);
}

}  // namespace
}  // namespace demlab::gap
