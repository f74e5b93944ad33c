// Field observations (gap/core/fields.hpp): the best-fit strain of grain displacements against affine
// fields with a known answer, the regions in units of B, the fields.h5 reader and its errors, and the
// field rows of the observable vector, predicted from a results file's snapshots.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/fields.hpp"
#include "core/gap.hpp"
#include "support/input_errors.hpp"
#include "h5/results_file.hpp"
#include "util/errors.hpp"

namespace demlab::gap {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) { return test::fresh_dir("fields", name); }
using test::error_of;


// grains on a jittered square lattice of `h` in a box [0, W] x [0, H] (z up), displaced by u(x, z)
GrainDisplacements lattice(double W, double H, double h, const std::function<void(double, double, double&, double&)>& u) {
  GrainDisplacements g;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.2 * h, 0.2 * h);
  for (double z = 0.5 * h; z < H; z += h)
    for (double x = 0.5 * h; x < W; x += h) {
      const double px = x + jitter(rng), pz = z + jitter(rng);
      double ux = 0, uz = 0;
      u(px, pz, ux, uz);
      g.ref_x.push_back(px);
      g.ref_z.push_back(pz);
      g.ux.push_back(ux);
      g.uz.push_back(uz);
    }
  g.x_center_m = 0.5 * W;
  g.base0_m = H;
  g.foundation_width_m = 0.02;
  g.box_width_m = W;
  return g;
}

std::vector<double> centres(double from, double to, double c) {
  std::vector<double> v;
  for (double x = from + 0.5 * c; x < to; x += c) v.push_back(x);
  return v;
}

TEST(Fields, AnAffineDisplacementGivesItsOwnShearStrain) {
  const double W = 0.1, H = 0.06, h = 0.0035, cell = 5.0;
  const std::vector<double> xs = centres(-50, 50, cell), ds = centres(0, 60, cell);
  // simple shear u_x = gamma z: e_xz = gamma / 2, so e1 - e2 = gamma
  const double gamma = 0.013;
  const Eigen::MatrixXd s = max_shear_strain(lattice(W, H, h, [&](double, double z, double& ux, double& uz) { ux = gamma * z; uz = 0; }), xs, ds, cell);
  // pure shear u = (eps x, -eps z) plus a rigid rotation (u = w (-z, x)), which strains nothing: e1 - e2 = 2 eps
  const double eps = 0.004, w = 0.03;
  const Eigen::MatrixXd p = max_shear_strain(
      lattice(W, H, h, [&](double x, double z, double& ux, double& uz) { ux = eps * x - w * z; uz = -eps * z + w * x; }), xs, ds, cell);
  int finite = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s(i))) continue;
    ++finite;
    EXPECT_NEAR(s(i), 100 * gamma, 1e-9);
    EXPECT_NEAR(p(i), 200 * eps, 1e-9);
  }
  // every cell inside the bed has grains; the cells at the bed's edge have fewer but enough
  EXPECT_EQ(finite, s.size());
  // cells outside the grains have no value
  const Eigen::MatrixXd out = max_shear_strain(lattice(W, H, h, [&](double, double, double& ux, double& uz) { ux = uz = 0; }), {-50, 0, 50},
                                               {-40, 10, 200}, cell);
  EXPECT_TRUE(std::isnan(out(0, 1)) && std::isnan(out(2, 1))) << "above the surface and below the bottom";
  EXPECT_NEAR(out(1, 1), 0.0, 1e-12);
}

TEST(Fields, RegionsAreInUnitsOfTheFoundationWidth) {
  StrainField f;
  f.foundation_width_mm = 20;
  f.cell_mm = 5;
  f.x_mm = centres(-50, 50, 5);     // 20 cells
  f.depth_mm = centres(0, 70, 5);   // 14 cells
  f.strain = Eigen::MatrixXd::Constant(14, 20, std::nan(""));
  // each cell holds the number of the region its centre is in (0 for none)
  int k = 0;
  std::vector<int> count(regions().size());
  for (std::size_t iz = 0; iz < f.depth_mm.size(); ++iz)
    for (std::size_t ix = 0; ix < f.x_mm.size(); ++ix) {
      const double ax = std::fabs(f.x_mm[ix]) / 20, d = f.depth_mm[iz] / 20;
      double v = 0;
      for (std::size_t r = 0; r < regions().size(); ++r) {
        const Region& g = regions()[r];
        if (ax >= g.x_from && ax < g.x_to && d >= g.depth_from && d < g.depth_to) {
          v = static_cast<double>(r + 1);
          ++count[r];
        }
      }
      f.strain(static_cast<Eigen::Index>(iz), static_cast<Eigen::Index>(ix)) = v;
      ++k;
    }
  // B = 20 mm on 5 mm cells: under the foundation 4 x 4 cells, the corners 2 x (2 x 2), each depth band
  // 4 x 4, the sides 2 x (4 x 4)
  const std::vector<int> expect = {16, 8, 16, 16, 32};
  for (std::size_t r = 0; r < regions().size(); ++r) {
    int cells = 0;
    EXPECT_DOUBLE_EQ(region_mean(f.strain, f, regions()[r], nullptr, &cells), static_cast<double>(r + 1)) << regions()[r].name;
    EXPECT_EQ(cells, expect[r]) << regions()[r].name;
    EXPECT_EQ(count[r], expect[r]) << "no cell is in two regions";
  }
  // only where another grid has values
  Eigen::MatrixXd mask = Eigen::MatrixXd::Constant(14, 20, std::nan(""));
  mask(0, 9) = 1;   // x = -2.5 mm, depth 2.5 mm: under the foundation
  int cells = 0;
  EXPECT_DOUBLE_EQ(region_mean(f.strain, f, *find_region("under_foundation"), &mask, &cells), 1.0);
  EXPECT_EQ(cells, 1);
  EXPECT_TRUE(std::isnan(region_mean(f.strain, f, *find_region("sides"), &mask, &cells)));
  EXPECT_EQ(find_region("nowhere"), nullptr);
  // the region sigma: rms of the cells' sigma over sqrt(cells)
  f.sigma_percent = 0.2;
  EXPECT_NEAR(region_sigma(f, *find_region("under_foundation")), 0.2 / 4, 1e-12);
}

// Two snapshots into a results file: the first load step at 5 kPa (no displacement yet) and one at
// `load` with the grains of `g` displaced; the footing's centre line at `xc`, its base at 60 mm at
// the first step and `base1` at the second.
void write_snapshots(h5::ResultsFile& w, const GrainDisplacements& g, double load, double xc, double base1) {
  const std::size_t n = g.ref_x.size();
  for (int k = 0; k < 2; ++k) {
    const std::string fr = "/snapshots/frame_00000" + std::to_string(k);
    std::vector<double> pos(3 * n), disp(3 * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double ux = k ? g.ux[i] : 0;
      pos[3 * i] = g.ref_x[i] + ux, pos[3 * i + 1] = 0.01, pos[3 * i + 2] = g.ref_z[i];
      disp[3 * i] = ux;
    }
    w.write_array(fr + "/position", pos.data(), static_cast<long long>(n), 3);
    w.write_array(fr + "/displacement", disp.data(), static_cast<long long>(n), 3);
    w.set_attr(fr, "load_kPa", k ? load : 5.0);
    w.set_attr(fr, "step", static_cast<long long>(1000 * (k + 1)));
    w.set_attr(fr, "foundation_z_m", k ? base1 : 0.06);
    w.set_attr(fr, "foundation_x_center_m", xc);
    w.set_attr(fr, "foundation_width_m", 0.02);
    w.set_attr(fr, "box_width_m", 0.1);
  }
}

// a results file whose grains are displaced by simple shear gamma at `load`
void write_results(const fs::path& file, double load, double gamma) {
  const GrainDisplacements g = lattice(0.1, 0.06, 0.0035, [&](double, double z, double& ux, double& uz) { ux = gamma * (z - 0.06); uz = 0; });
  h5::ResultsFile w(file.string(), h5::ResultsFile::Mode::kCreate);
  write_snapshots(w, g, load, 0.05, 0.06);
}

TEST(Fields, AFieldFileIsReadBackAndItsRowsArePredictedFromARunsSnapshots) {
  const fs::path d = temp_dir("rows");
  fs::create_directories(d / "run");
  write_results(d / "run" / "results.h5", 20.0, 0.01);
  // the observation: the same run's field, written by `demlab gap fields`
  write_fields((d / "run").string(), {20.0}, FieldsSpec{}, (d / "fields.h5").string());
  EXPECT_NE(error_of([&] { write_fields((d / "run").string(), {20.0}, FieldsSpec{}, (d / "fields.h5").string()); }).find("exists"),
            std::string::npos)
      << "an existing file is not overwritten";
  EXPECT_NE(error_of([&] { write_fields((d / "run").string(), {30.0}, FieldsSpec{}, (d / "f2.h5").string()); }).find("no snapshot at 30"),
            std::string::npos);
  const auto fields = read_strain_fields((d / "fields.h5").string());
  ASSERT_EQ(fields.size(), 1u);
  EXPECT_DOUBLE_EQ(fields[0]->load_kPa, 20.0);
  EXPECT_DOUBLE_EQ(fields[0]->foundation_width_mm, 20.0);
  EXPECT_DOUBLE_EQ(fields[0]->cell_mm, 5.0);
  EXPECT_NEAR(region_mean(fields[0]->strain, *fields[0], *find_region("under_foundation")), 1.0, 1e-9) << "simple shear 0.01 = 1 %";

  Observations obs;
  obs.curve.load_kPa = {5, 10, 15, 20, 25, 30};
  obs.curve.settlement_mm = {0, 0.1, 0.2, 0.3, 0.4, 0.5};
  obs.fields = fields;
  Holdout h;   // the last third: 25 and 30 kPa
  std::vector<Feature> f = make_features(obs, h);
  int rows = 0;
  for (const auto& x : f) {
    if (x.observable != "shear_strain") continue;
    ++rows;
    EXPECT_FALSE(x.held_out) << "20 kPa is before the held-out steps";
    EXPECT_NEAR(x.observed, 1.0, 1e-9) << x.region;
    EXPECT_NEAR(x.sigma_obs, region_sigma(*fields[0], *find_region(x.region)), 1e-15);
  }
  EXPECT_EQ(rows, 5) << "every region has cells on this 60 mm deep, 100 mm wide bed";
  h.above_kPa = 15;
  for (const auto& x : make_features(obs, h))
    if (x.observable == "shear_strain") {
      EXPECT_TRUE(x.held_out) << "above 15 kPa";
    }
  h = parse_holdout("last=0.333,shear_strain");
  for (const auto& x : make_features(obs, h))
    if (x.observable == "shear_strain") {
      EXPECT_TRUE(x.held_out) << "held out by name";
    }

  // a run is compared on the observation's cells: the same run predicts the observation; twice the
  // shear predicts twice the strain
  RunResult run;
  run.dir = (d / "run").string();
  run.curve = obs.curve;
  Eigen::VectorXd y = predict(f, run, 5);
  fs::create_directories(d / "run2");
  write_results(d / "run2" / "results.h5", 20.0, 0.02);
  RunResult run2 = run;
  run2.dir = (d / "run2").string();
  const Eigen::VectorXd y2 = predict(f, run2, 5);
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k].observable != "shear_strain") continue;
    EXPECT_NEAR(y[static_cast<Eigen::Index>(k)], f[k].observed, 1e-9);
    EXPECT_NEAR(y2[static_cast<Eigen::Index>(k)], 2 * f[k].observed, 1e-9);
  }
  // a run that failed before the field's load is compared at its last snapshot
  fs::create_directories(d / "run3");
  write_results(d / "run3" / "results.h5", 15.0, 0.03);
  RunResult run3 = run;
  run3.dir = (d / "run3").string();
  const Eigen::VectorXd y3 = predict(f, run3, 5);
  for (std::size_t k = 0; k < f.size(); ++k)
    if (f[k].observable == "shear_strain") {
      EXPECT_NEAR(y3[static_cast<Eigen::Index>(k)], 3.0, 1e-9);
    }
  // a run without snapshots is named
  fs::create_directories(d / "run4");
  { h5::ResultsFile w((d / "run4" / "results.h5").string(), h5::ResultsFile::Mode::kCreate); }
  RunResult run4 = run;
  run4.dir = (d / "run4").string();
  EXPECT_NE(error_of([&] { predict(f, run4, 5); }).find("no snapshots"), std::string::npos);
  fs::remove_all(d);
}

// a results file whose second snapshot has the grains above depth B (20 mm) on the right of the
// footing's centre line sheared by gamma (u_x = gamma (z - z_B)), and every other grain at rest; the
// footing off the box's centre (x 40 mm in a 100 mm box), its base settled 15 mm by then, and chain
// reports at both loads
void write_localised(const fs::path& file, double gamma) {
  const double base0 = 0.06, xc = 0.04, zb = base0 - 0.02;
  const GrainDisplacements g = lattice(0.1, 0.06, 0.0035, [&](double x, double z, double& ux, double& uz) {
    ux = (x > xc && z > zb) ? gamma * (z - zb) : 0.0;
    uz = 0;
  });
  h5::ResultsFile w(file.string(), h5::ResultsFile::Mode::kCreate);
  write_snapshots(w, g, 20.0, xc, base0 - 0.015);
  for (int k = 0; k < 2; ++k) {
    const std::string ch = "/chains/frame_00000" + std::to_string(k);
    w.set_attr(ch, "frame_id", static_cast<long long>(k));
    w.set_attr(ch, "load_kPa", k ? 20.0 : 5.0);
    for (const auto& name : chain_statistic_names()) {
      const bool mm = name == "bulb_depth_mm" || name == "bulb_half_width_mm";
      w.set_attr(ch, mm ? name.substr(0, name.size() - 3) + "_m" : name, (k + 1) * (mm ? 0.01 : 3.0));
    }
  }
}

TEST(Fields, TheRunsFieldIsOnTheFootingsFrameAtTheFirstLoadStep) {
  const fs::path d = temp_dir("frame");
  fs::create_directories(d / "run");
  write_localised(d / "run" / "results.h5", 0.02);
  StrainField like;
  like.cell_mm = 5;
  like.foundation_width_mm = 20;
  like.load_kPa = 20;
  like.x_mm = {-12.5, 12.5};      // from the footing's centre line (x 40 mm), not the box's (50 mm)
  like.depth_mm = {7.5, 42.5};    // below its base at the first load step (z 60 mm), not its settled one
  const Eigen::MatrixXd e = run_strain_field((d / "run" / "results.h5").string(), like);
  // each window (+-7.5 mm) lies wholly in the sheared part or wholly at rest
  EXPECT_NEAR(e(0, 1), 2.0, 1e-9) << "right of the centre line, above depth B: sheared by 2 %";
  EXPECT_NEAR(e(0, 0), 0.0, 1e-9) << "left of the centre line";
  EXPECT_NEAR(e(1, 1), 0.0, 1e-9) << "below depth B";
  EXPECT_NEAR(e(1, 0), 0.0, 1e-9);
  // a load that is not one of the run's load steps is named, not taken from another snapshot
  like.load_kPa = 12;
  EXPECT_NE(error_of([&] { run_strain_field((d / "run" / "results.h5").string(), like); }).find("not one of the run's load steps"), std::string::npos);
  // the chain statistics: the report of the load step, the bulb in mm
  EXPECT_DOUBLE_EQ(run_chain_statistic((d / "run" / "results.h5").string(), 20.0, "mean_length"), 6.0);
  EXPECT_DOUBLE_EQ(run_chain_statistic((d / "run" / "results.h5").string(), 5.0, "bulb_depth_mm"), 10.0);
  EXPECT_DOUBLE_EQ(run_chain_statistic((d / "run" / "results.h5").string(), 30.0, "chains"), 6.0) << "ended before 30 kPa: its last report";
  EXPECT_NE(error_of([&] { run_chain_statistic((d / "run" / "results.h5").string(), 12.0, "chains"); }).find("not one of the run's load steps"),
            std::string::npos);
  fs::remove_all(d);
}

TEST(Fields, ChainStatisticsAreRowsAtTheirLoads) {
  const fs::path d = temp_dir("chains");
  fs::create_directories(d / "run");
  write_localised(d / "run" / "results.h5", 0.02);
  write_fields((d / "run").string(), {20.0, 5.0}, FieldsSpec{}, (d / "fields.h5").string());
  const auto cs = read_chain_statistics((d / "fields.h5").string());
  ASSERT_TRUE(cs);
  EXPECT_EQ(cs->load_kPa, (std::vector<double>{5.0, 20.0})) << "the loads sorted";
  EXPECT_EQ(cs->names, chain_statistic_names());
  Observations obs;
  obs.curve.load_kPa = {5, 10, 15, 20, 25, 30};
  obs.curve.settlement_mm = {0, 0.1, 0.2, 0.3, 0.4, 0.5};
  obs.chains = cs;
  std::vector<Feature> f = make_features(obs, Holdout{});
  RunResult run;
  run.dir = (d / "run").string();
  run.curve = obs.curve;
  const Eigen::VectorXd y = predict(f, run, 5);
  int rows = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f[k].observable != "chain_statistic") continue;
    ++rows;
    EXPECT_NEAR(y[static_cast<Eigen::Index>(k)], f[k].observed, 1e-12) << f[k].statistic << " at " << f[k].load_kPa;
  }
  EXPECT_EQ(rows, 2 * static_cast<int>(chain_statistic_names().size()));
  // an unknown statistic, and a sigma without its statistic, are named
  const auto bad = [&](const std::string& name, const std::function<void(h5::ResultsFile&)>& edit) {
    const fs::path p = d / (name + ".h5");
    {
      h5::ResultsFile w(p.string(), h5::ResultsFile::Mode::kCreate);
      const std::vector<double> l = {5, 20}, v = {1, 2};
      w.write_array("/chains/load_kPa", l.data(), 2, 1);
      w.write_array("/chains/mean_length", v.data(), 2, 1);
      edit(w);
    }
    return error_of([&] { read_chain_statistics(p.string()); });
  };
  const std::vector<double> two = {1, 2};
  EXPECT_EQ(bad("ok", [](h5::ResultsFile&) {}), "");
  EXPECT_NE(bad("unknown", [&](h5::ResultsFile& w) { w.write_array("/chains/mean_lenght", two.data(), 2, 1); }).find("mean_lenght is not a chain statistic"),
            std::string::npos);
  EXPECT_NE(bad("orphan", [&](h5::ResultsFile& w) { w.write_array("/chains/chains_sigma", two.data(), 2, 1); }).find("has no statistic chains"),
            std::string::npos);
  EXPECT_NE(bad("short", [&](h5::ResultsFile& w) { w.write_array("/chains/chains", two.data(), 1, 1); }).find("has 1 values for 2 loads"),
            std::string::npos);
  fs::remove_all(d);
}

TEST(Fields, ARunIsComparedOverTheCellsItShares) {
  const fs::path d = temp_dir("shared");
  fs::create_directories(d / "run");
  write_results(d / "run" / "results.h5", 20.0, 0.01);   // 1 % everywhere in a 60 mm deep bed
  auto f = std::make_shared<StrainField>();
  f->file = "hand-made";
  f->name = "a";
  f->load_kPa = 20;
  f->foundation_width_mm = 400;   // every cell below is under the foundation
  f->cell_mm = 5;
  f->x_mm = {-2.5, 2.5};
  f->depth_mm = {7.5, 200};   // the second row lies below the bed: the run has no value there
  f->strain.resize(2, 2);
  f->strain << 1.0, 1.0, 5.0, 5.0;
  Observations obs;
  obs.curve.load_kPa = {5, 10, 15, 20, 25, 30};
  obs.curve.settlement_mm = {0, 0.1, 0.2, 0.3, 0.4, 0.5};
  obs.fields = {f};
  RunResult run;
  run.dir = (d / "run").string();
  run.curve = obs.curve;
  std::vector<Feature> rows = make_features(obs, Holdout{});
  std::size_t k = 0;
  while (k < rows.size() && rows[k].region != "under_foundation") ++k;
  ASSERT_LT(k, rows.size());
  EXPECT_DOUBLE_EQ(rows[k].observed, 3.0) << "the observed mean over its 4 cells";
  const Eigen::VectorXd y = predict(rows, run, 5);
  EXPECT_NEAR(y[static_cast<Eigen::Index>(k)], 3.0, 1e-9) << "the shared cells agree (1 %), so the residual is 0";
  // fewer than half the observed cells shared: named
  auto g = std::make_shared<StrainField>(*f);
  g->depth_mm = {7.5, 200, 300};
  g->strain.resize(3, 2);
  g->strain << 1.0, 1.0, 5.0, 5.0, 5.0, 5.0;
  obs.fields = {g};
  rows = make_features(obs, Holdout{});
  EXPECT_NE(error_of([&] { predict(rows, run, 5); }).find("in 2 of the 6 observed cells"), std::string::npos);
  fs::remove_all(d);
}

TEST(Fields, ABadFieldFileIsNamedWithItsGroupAndDataset) {
  const fs::path d = temp_dir("bad");
  const auto make = [&](const std::string& name, const std::function<void(h5::ResultsFile&)>& edit) {
    const fs::path p = d / (name + ".h5");
    h5::ResultsFile w(p.string(), h5::ResultsFile::Mode::kCreate);
    const std::vector<double> x = {-5, 0, 5}, z = {2.5, 7.5};
    const std::vector<double> e = {1, 2, 3, 4, 5, 6};
    w.write_array("/strain/a/x_mm", x.data(), 3, 1);
    w.write_array("/strain/a/depth_mm", z.data(), 2, 1);
    w.write_array("/strain/a/max_shear_strain", e.data(), 2, 3);
    w.set_attr("/strain/a", "load_kPa", 20.0);
    w.set_attr("/strain/a", "foundation_width_mm", 12.0);
    edit(w);
    return p.string();
  };
  {
    const auto good = read_strain_fields(make("good", [](h5::ResultsFile&) {}));
    ASSERT_EQ(good.size(), 1u);
    // row-major (depth, x): the value 3 is at the first depth and the third x, 4 at the second depth and the first x
    EXPECT_EQ(good[0]->strain(0, 2), 3.0);
    EXPECT_EQ(good[0]->strain(1, 0), 4.0);
    EXPECT_EQ(good[0]->cell_mm, 5.0) << "the spacing of x_mm";
  }
  const std::string uneven = error_of([&] {
    read_strain_fields(make("uneven", [](h5::ResultsFile& w) {
      const std::vector<double> x = {-5, 0, 7};
      w.write_array("/strain/a/x_mm", x.data(), 3, 1);
    }));
  });
  EXPECT_NE(uneven.find("not evenly spaced"), std::string::npos) << uneven;
  const std::string shape = error_of([&] {
    read_strain_fields(make("shape", [](h5::ResultsFile& w) {
      const std::vector<double> e = {1, 2, 3, 4};
      w.write_array("/strain/a/max_shear_strain", e.data(), 2, 2);
    }));
  });
  EXPECT_NE(shape.find("shape.h5"), std::string::npos) << shape;
  EXPECT_NE(shape.find("/strain/a"), std::string::npos) << shape;
  EXPECT_NE(shape.find("max_shear_strain"), std::string::npos) << shape;
  const std::string load = error_of([&] { read_strain_fields(make("load", [](h5::ResultsFile& w) { w.remove("/strain/a"); w.write_array("/strain/a/x_mm", std::vector<double>{1, 2}.data(), 2, 1); })); });
  EXPECT_NE(load.find("load_kPa"), std::string::npos) << load;
  const std::string order = error_of([&] {
    read_strain_fields(make("order", [](h5::ResultsFile& w) {
      const std::vector<double> x = {0, -5, 5};
      w.write_array("/strain/a/x_mm", x.data(), 3, 1);
    }));
  });
  EXPECT_NE(order.find("x_mm must be finite and increasing"), std::string::npos) << order;
  EXPECT_NE(error_of([&] { read_strain_fields((d / "none.h5").string()); }).find("no such file"), std::string::npos);
  { std::ofstream(d / "text.h5") << "not hdf5\n"; }
  EXPECT_NE(error_of([&] { read_strain_fields((d / "text.h5").string()); }).find("not an HDF5 file"), std::string::npos);
  fs::remove_all(d);
}

}  // namespace
}  // namespace demlab::gap
