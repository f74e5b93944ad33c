// Golden: the settled LIGGGHTS bed of 3,121 PDMS spheres (tests/data/liggghts/data/
// settled_3121.dump.gz, box 0.03375 x 0.02 m, walls x = 0, W, y = 0, T, z = 0), restarted at rest without
// contact history with the LIGGGHTS materials of common_materials.in (dt 1.2e-5 s, skin 1e-3 m, g 9.81),
// carries its weight on the walls, and shares it between floor and side walls as LIGGGHTS does.
//
// Relaxation: 8,000 steps in chunks of 1,000. LIGGGHTS, run the same way (make_golden.py, case
// settled_bed), first reaches v_rms < 2e-4 m/s at step 8,000 (7.8e-5), so the fixed length is the
// "relax until v_rms < 2e-4" criterion applied to the reference, and both codes are compared at the same step.
//
// What is measured. After every chunk, the force that each wall applied to the grains in the chunk's
// last step is replayed with the contact law from the wall's contact list and tangential history
// before that step (State::walls), at x(n) and the half-step velocities that the step's evaluation saw,
// so it equals the applied force (LIGGGHTS reports the same sums from `fix wall/gran ... store_force yes`):
//   base  = sum of the z-forces of the floor z = 0 on the grains   (normal Hertz + damping only: n = +z)
//   side  = sum of the z-forces of the four side walls             (tangential friction only: n is horizontal)
// Asserted at step 8,000:
//   |base + side - W| / W < 0.5 %  (W = sum m g): the walls carry the weight. Side-wall friction carries
//                                   part of it (Janssen), so base alone is below W; its share is printed;
//   |base - base_L| / W < 1e-6 and |side - side_L| / W < 1e-6: the floor/side split is LIGGGHTS'. Both codes
//                                   start from the same packing and differ only by rounding, which 8,000
//                                   many-body steps amplify to about 1e-11 W here (FMA and non-FMA builds
//                                   alike); a contact-law or history difference shows up at 1e-5..1e-2 W;
//   v_rms < 2e-4 m/s, and W equal to LIGGGHTS' to 1e-12 (same masses).
// The base force is also recomputed from positions and half-step velocities alone with the explicit Hertz
// formula (contact-model.md §1: 4/3 Y* sqrt(R delta) delta - gamma_n v_n, R* = R, m* = m); the two must
// agree to 1e-9, which checks the wall-contact bookkeeping independently of the law's code.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/contact/contact_law.hpp"
#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"
#include "golden/golden_case.hpp"

namespace demlab::dem {
namespace {

namespace fs = std::filesystem;

constexpr double kWidth = 0.03375;     // W, box x extent [m]
constexpr double kThickness = 0.02;    // T, box y extent [m]
constexpr double kVrmsQuiet = 2e-4;    // relaxation target [m/s]
constexpr long kSteps = 8000;          // relaxation length (see the header)
constexpr long kChunk = 1000;          // steps between measurements, as the reference's thermo output
constexpr double kWeightTolerance = 5e-3;  // 0.5 %: a bed that is quiet, not static (accelerations remain)
constexpr double kSplitTolerance = 1e-6;   // floor/side split vs LIGGGHTS, in units of W (see the header)
constexpr double kFormulaTolerance = 1e-9; // explicit Hertz vs the law: same formula, different operation order

struct DumpGrain {
  int id, type;
  double radius;
  Vec3 x;
};

// Reads the last snapshot of a LIGGGHTS dump with columns id type radius x y z, gzip-compressed.
std::vector<DumpGrain> read_dump_gz(const std::string& path) {
  const std::string cmd = "gzip -dc '" + path + "'";
  std::unique_ptr<FILE, int (*)(FILE*)> p(popen(cmd.c_str(), "r"), pclose);
  if (!p) throw std::runtime_error("cannot run " + cmd);
  std::string text;
  char buf[1 << 16];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p.get())) > 0;) text.append(buf, n);
  std::istringstream in(text);
  std::vector<DumpGrain> grains;
  std::string line;
  long natoms = -1;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM: NUMBER OF ATOMS", 0) == 0) {
      std::getline(in, line);
      natoms = std::stol(line);
    } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
      if (line.find("ITEM: ATOMS id type radius x y z") != 0)
        throw std::runtime_error(path + ": expected columns id type radius x y z, got '" + line + "'");
      grains.clear();
      for (long k = 0; k < natoms && std::getline(in, line); ++k) {
        std::istringstream ls(line);
        DumpGrain g;
        ls >> g.id >> g.type >> g.radius >> g.x.x() >> g.x.y() >> g.x.z();
        if (ls.fail()) throw std::runtime_error(path + ": bad atom line '" + line + "'");
        grains.push_back(g);
      }
    }
  }
  if (grains.empty() || static_cast<long>(grains.size()) != natoms)
    throw std::runtime_error(path + ": no complete snapshot (gzip missing?)");
  return grains;
}

// common_materials.in: type 1 PDMS, type 2 rigid box walls (hard_particles yes), rolling friction off.
Model bed_model() {
  Model m;
  const int pdms = m.materials.add({"pdms", 21.97e6, 0.495, 970.0});
  const int wall = m.materials.add({"wall", 2.1e11, 0.3, 0.0});
  m.materials.set_pair(pdms, pdms, {0.59, 0.6, 0.0});
  m.materials.set_pair(pdms, wall, {0.5, 0.7, 0.0});
  m.materials.set_pair(wall, wall, {0.5, 0.7, 0.0});
  m.materials.finalize();
  m.dt = 1.2e-5;
  m.skin = 1.0e-3;
  m.gravity = Vec3(0, 0, -9.81);
  m.rolling = RollingModelKind::kNone;
  auto plane = [&](const char* name, Vec3 n, double offset) {
    PlaneWall w;
    w.name = name;
    w.normal = n;
    w.offset = offset;
    w.material = wall;
    m.walls.push_back(w);
  };
  plane("bottom", {0, 0, 1}, 0.0);
  plane("left", {1, 0, 0}, 0.0);
  plane("right", {-1, 0, 0}, -kWidth);
  plane("front", {0, 1, 0}, 0.0);
  plane("back", {0, -1, 0}, -kThickness);
  m.box_lo = Vec3(-1e-3, -1e-3, -1e-3);
  m.box_hi = Vec3(kWidth + 1e-3, kThickness + 1e-3, 0.3);
  m.validate();
  return m;
}

double v_rms(const State& s) {
  double mv2 = 0, mt = 0;
  for (int i = 0; i < s.n; ++i) {
    mv2 += s.mass[i] * s.v.col(i).squaredNorm();
    mt += s.mass[i];
  }
  return std::sqrt(mv2 / mt);
}

// The wall contact lists and tangential histories before a step (State::walls), to replay that step's
// wall forces afterwards.
struct WallSnapshot {
  std::vector<std::vector<int>> idx;
  std::vector<std::vector<double>> shear;
};
WallSnapshot snapshot_walls(const State& s) {
  WallSnapshot w;
  for (const SurfaceList& l : s.walls) {
    w.idx.push_back(l.idx);
    w.shear.push_back(l.shear);
  }
  return w;
}

// The velocities the last force evaluation saw (half step): v(n) = v(n-1/2) + dt/2 F/m.
Vec3 v_half(const Model& m, const State& s, int i) { return s.v.col(i) - 0.5 * m.dt * s.inv_mass[i] * s.force.col(i); }
Vec3 w_half(const Model& m, const State& s, int i) {
  return s.omega.col(i) - 0.5 * m.dt * s.inv_inertia[i] * s.torque.col(i);
}

// Total force that wall w applied to the grains in the last step, replayed with the contact law from the
// history before that step (`before`), the positions x(n) and the half-step velocities, with the history
// update on: the same evaluation as the step's (forces.cpp), so that slipping contacts are counted
// without dashpot exactly as the step counted them. A list rebuild inside the step carries a grain's wall
// history over by particle index, so the history is looked up by index.
Vec3 wall_force_last_step(const Model& m, const State& s, const WallSnapshot& before, int w, int* touching) {
  const PlaneWall& pw = m.walls[w];
  const SurfaceList& list = s.walls[w];
  const std::vector<int>& old_idx = before.idx[w];
  Vec3 sum = Vec3::Zero();
  *touching = 0;
  for (int e = 0; e < list.size(); ++e) {
    const int i = list.idx[e];
    const double dist = pw.normal.dot(s.x.col(i)) - pw.offset;
    if (!(dist < s.radius[i])) continue;
    double xi[3] = {0, 0, 0};
    const auto it = std::lower_bound(old_idx.begin(), old_idx.end(), i);
    if (it != old_idx.end() && *it == i)
      for (int c = 0; c < 3; ++c) xi[c] = before.shear[w][3 * (it - old_idx.begin()) + c];
    const PairGeometry g = sphere_wall_geometry(pw.normal, dist, s.radius[i], s.mass[i], v_half(m, s, i),
                                                w_half(m, s, i), Vec3::Zero());
    const ContactForce cf = LiggghtsHertzMindlin::evaluate(m.materials.pair(s.material[i], pw.material), g,
                                                           ContactHistory{xi, nullptr}, m.dt, m.law);
    sum += Vec3(cf.force);
    ++*touching;
  }
  return sum;
}

// Floor reaction from positions and velocities only: contact-model.md §1 with R* = R, m* = m.
double base_force_explicit(const Model& m, const State& s) {
  const PairParams& p = m.materials.pair(0, 1);
  double sum = 0;
  for (int i = 0; i < s.n; ++i) {
    const double delta = s.radius[i] - s.x(2, i);
    if (!(delta > 0)) continue;
    const double sq = std::sqrt(s.radius[i] * delta);
    const double kn = 4.0 / 3.0 * p.y_eff * sq;
    const double sn = 2.0 * p.y_eff * sq;
    const double gamma_n = -2.0 * std::sqrt(5.0 / 6.0) * p.beta * std::sqrt(sn * s.mass[i]);
    sum += kn * delta - gamma_n * v_half(m, s, i).z();
  }
  return sum;
}

struct BedRow {
  long step;
  double vrms, weight, base, side;
};

std::map<long, BedRow> read_bed_reference(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::map<long, BedRow> rows;
  std::string line;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      header = true;
      if (line != "step,vrms,weight,base,side") throw std::runtime_error(path.string() + ": unexpected columns");
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ls(line);
    BedRow r;
    ls >> r.step >> r.vrms >> r.weight >> r.base >> r.side;
    if (ls.fail()) throw std::runtime_error(path.string() + ": bad row '" + line + "'");
    rows[r.step] = r;
  }
  return rows;
}

TEST(SettledBed, WallsCarryTheWeightAndSplitItLikeLiggghts) {
  golden::Reference ref;
  golden::choose_reference("settled_bed", ref);
  ASSERT_FALSE(ref.dir.empty());
  const std::map<long, BedRow> lig = read_bed_reference(ref.dir / "settled_bed" / "reference.csv");
  ASSERT_TRUE(lig.count(kSteps)) << "reference has no row for step " << kSteps;
  std::printf("[golden] settled bed: reference = %s (%s)\n", ref.live ? "LIVE liggghts" : "STORED tests/golden/data",
              ref.why.c_str());
  RecordProperty("reference", ref.live ? "live" : "stored");

  const std::string dump = std::string(DEMLAB_LIGGGHTS_DATA_DIR) + "/data/settled_3121.dump.gz";
  const std::vector<DumpGrain> grains = read_dump_gz(dump);
  ASSERT_EQ(grains.size(), 3121u);

  const Model m = bed_model();
  State s;
  resize_state(s, static_cast<int>(grains.size()));
  for (int i = 0; i < s.n; ++i) {
    ASSERT_EQ(grains[i].type, 1) << "grain id " << grains[i].id;
    set_particle(m, s, i, grains[i].id, 0, grains[i].radius, grains[i].x);
  }
  update_derived(s);
  Workspace ws;
  // One thread: the result does not depend on it (the step is deterministic across thread counts), and
  // on a loaded 2-core machine (ctest -j, CI) two spinning OpenMP threads ran this 20x slower.
  set_threads(ws, 1);
  prepare(m, s, ws);

  double weight = 0;
  for (int i = 0; i < s.n; ++i) weight += -s.mass[i] * m.gravity.z();
  auto measure = [&](const WallSnapshot& before, double& base, double& side, int& n_base, int& n_side) {
    int nt = 0;
    base = wall_force_last_step(m, s, before, 0, &n_base).z();
    side = 0;
    n_side = 0;
    for (int w = 1; w < 5; ++w) {
      side += wall_force_last_step(m, s, before, w, &nt).z();
      n_side += nt;
    }
  };

  const auto t0 = std::chrono::steady_clock::now();
  double base = 0, side = 0, vr = 0;
  int n_base = 0, n_side = 0;
  std::printf("[golden] settled bed:  step   v_rms demlab / liggghts     base/W demlab / liggghts   side/W demlab / liggghts\n");
  while (s.step < kSteps) {
    run(m, s, ws, kChunk - 1);
    const WallSnapshot before = snapshot_walls(s);
    step(m, s, ws);
    vr = v_rms(s);
    measure(before, base, side, n_base, n_side);
    auto it = lig.find(s.step);
    if (it != lig.end())
      std::printf("[golden] settled bed: %5lld   %.3e / %.3e        %.5f / %.5f         %.5f / %.5f\n",
                  static_cast<long long>(s.step), vr, it->second.vrms, base / weight, it->second.base / weight,
                  side / weight, it->second.side / weight);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const BedRow& L = lig.at(kSteps);
  const double base_formula = base_force_explicit(m, s);
  Vec3 net = Vec3::Zero();
  for (int i = 0; i < s.n; ++i) net += s.force.col(i);

  std::printf("[golden] settled bed: %d grains, %lld steps (%.3f s simulated) in %.1f s wall, %lld list builds\n", s.n,
              static_cast<long long>(s.step), s.time, secs, static_cast<long long>(s.neighbor_builds));
  std::printf("[golden] settled bed: weight %.6f N; base %.6f N (%.2f %% of W, %d contacts); side walls %.6f N "
              "(%.2f %%, %d contacts); (base + side - W)/W = %.2e\n",
              weight, base, 100 * base / weight, n_base, side, 100 * side / weight, n_side,
              (base + side - weight) / weight);
  std::printf("[golden] settled bed: vs LIGGGHTS at step %ld: base %+.2e W, side %+.2e W; LIGGGHTS (base + side - W)/W = "
              "%.2e\n",
              kSteps, (base - L.base) / weight, (side - L.side) / weight, (L.base + L.side - L.weight) / L.weight);
  std::printf("[golden] settled bed: base from the explicit Hertz formula %.9f N (rel diff %.2e); net grain force "
              "%.3e N (z)\n",
              base_formula, std::fabs(base_formula - base) / base, net.z());

  EXPECT_LT(vr, kVrmsQuiet) << "the bed did not become quiet in " << kSteps << " steps";
  EXPECT_LT(L.vrms, kVrmsQuiet) << "reference not quiet";
  EXPECT_NEAR(weight / L.weight, 1.0, 1e-12) << "grain masses differ from LIGGGHTS'";
  EXPECT_LT(std::fabs(base + side - weight) / weight, kWeightTolerance);
  EXPECT_LT(std::fabs(base - L.base) / weight, kSplitTolerance) << "floor share differs from LIGGGHTS'";
  EXPECT_LT(std::fabs(side - L.side) / weight, kSplitTolerance) << "side-wall share differs from LIGGGHTS'";
  EXPECT_NEAR(base_formula / base, 1.0, kFormulaTolerance);
  EXPECT_FALSE(s.warnings.any()) << "overlap " << s.warnings.excess_overlap << " left box " << s.warnings.left_box
                                 << " non-finite " << s.warnings.non_finite;

  if (ref.live) {
    // the committed copy must be the same protocol and numbers; another LIGGGHTS build may round
    // differently and the many-body run amplifies that (about 1e-11 W), hence not to the last digit
    const std::map<long, BedRow> stored = read_bed_reference(golden::stored_dir() / "settled_bed" / "reference.csv");
    ASSERT_TRUE(stored.count(kSteps)) << "tests/golden/data/settled_bed is stale; rerun make_golden.py";
    const BedRow& S = stored.at(kSteps);
    EXPECT_NEAR(S.weight / L.weight, 1.0, 1e-12) << "tests/golden/data/settled_bed is stale; rerun make_golden.py";
    EXPECT_LT(std::fabs(S.base - L.base) / L.weight, kSplitTolerance) << "stale tests/golden/data/settled_bed";
    EXPECT_LT(std::fabs(S.side - L.side) / L.weight, kSplitTolerance) << "stale tests/golden/data/settled_bed";
    std::printf("[golden] settled bed: committed copy vs live LIGGGHTS: base %.2e W, side %.2e W\n",
                (S.base - L.base) / L.weight, (S.side - L.side) / L.weight);
  }
}

}  // namespace
}  // namespace demlab::dem
