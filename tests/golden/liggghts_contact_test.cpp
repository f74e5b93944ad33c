// Golden cross-check of demlab against LIGGGHTS 3.8.0 on single contacts
// (`pair_style gran model hertz tangential history [rolling_friction cdt]`, `fix wall/gran ... primitive`).
//
// Cases (make_golden.py has the numbers; SI; PDMS grains R = 2.0 and 1.5 mm; a-d: no gravity,
// dt = 2e-7 s, 1500 steps, the pair's line of centres along a generic direction so that no component is
// trivially zero, and a start gap that puts the first touching step mid-way through a step's approach):
//   a_head_on             head-on sphere-sphere impact, e 0.6
//   b_oblique_stick_slip  oblique impact with spins, mu 0.59: stick, slip (unloading), stick
//   c_oblique_cdt         b with rolling_friction cdt, mu_r 0.1
//   d_wall_oblique_cdt    sphere on the primitive plane z = 0 (E 2.1e11, nu 0.3, hard_particles yes),
//                         e 0.7, mu 0.5, cdt mu_r 0.1, oblique with spin: stick, slip, stick
//   e_wall_initial_overlap  the sphere starts 0.5 um into the floor, gravity, dt 1e-6 s, 2000 steps:
//                         step 0 comes from setup (LIGGGHTS does not integrate the history there), then
//                         it slides until it rolls (slip, then stick)
//   f_pair_recontact      gravity, dt 1e-6 s, 6000 steps: a 1.5 mm sphere dropped off-centre onto a
//                         2 mm sphere resting on the floor bounces once and lands again, so the pair
//                         contact opens and closes within one neighbour list (LIGGGHTS keeps its history
//                         meanwhile), while the floor contact stays closed
//   g_pair_recontact_rebuild  f plus a far grain flying past at 2 m/s, which makes both codes rebuild the
//                         neighbour lists every 250 steps, also while the pair contact is open
//
// Norm. For a force or torque component c of particle p,
//   err_c = max_t |demlab_c(t) - liggghts_c(t)| / S_c,   S_c = max(max_t |liggghts_c(t)|, 1e-3 Q),
// the peak of that component over the history, floored at 1e-3 of the quantity's scale Q (Q = peak
// |F| for forces, peak |F| x R_p for torques) so that a component that is zero up to rounding (the
// torques of the head-on case) is not divided by its own rounding noise. Asserted: err_c <= tolerance
// (1e-6, from setup.txt) for every component of F and T of every particle.
// End state (last step): |dx| / (peak displacement |x(t) - x(0)|), |dv| / peak |v|, |dw| / max(peak
// |w|, peak |v| / R), each <= tolerance.
// Why 1e-6: both codes evaluate the same formulas in a different operation order, so histories
// differ by rounding (1e-16..1e-12 here); a wrong constant, lever arm, branch or history rule shows up
// at 1e-4..1e-1 (checked by mutating the core: e.g. R instead of R - delta/2 as the tangential lever arm
// gives 4e-3, the Coulomb cap on the elastic normal force 0.3, history integrated during setup 0.5,
// an open pair's history zeroed at once instead of at the next list build 9e-2).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "golden/golden_case.hpp"

namespace demlab::golden {
namespace {

struct Stats {
  double f = 0, t = 0;                 // worst force / torque component error (norm above)
  double x_end = 0, v_end = 0, w_end = 0;
  double x_hist = 0, v_hist = 0, w_hist = 0;  // same scales, over the whole history (reported only)
};

double comp_err(const History& ref, const History& dem, int id, Vec3 Row::*q, double scale_floor) {
  Vec3 peak = Vec3::Zero(), err = Vec3::Zero();
  for (const auto& [step, rows] : ref) {
    const Row& r = rows.at(id);
    peak = peak.cwiseMax((r.*q).cwiseAbs());
    err = err.cwiseMax(((dem.at(step).at(id).*q) - (r.*q)).cwiseAbs());
  }
  double worst = 0;
  for (int c = 0; c < 3; ++c) {
    const double sc = std::max(peak[c], scale_floor);
    worst = std::max(worst, sc > 0 ? err[c] / sc : (err[c] > 0 ? HUGE_VAL : 0.0));
  }
  return worst;
}

double peak_norm(const History& h, int id, Vec3 Row::*q) {
  double p = 0;
  for (const auto& [step, rows] : h) p = std::max(p, (rows.at(id).*q).norm());
  return p;
}

Stats compare(const GoldenCase& c, const History& ref, const History& dem, int id, double radius) {
  Stats s;
  const double fpk = peak_norm(ref, id, &Row::f);
  s.f = comp_err(ref, dem, id, &Row::f, 1e-3 * fpk);
  s.t = comp_err(ref, dem, id, &Row::t, 1e-3 * fpk * radius);
  const Vec3 x0 = ref.begin()->second.at(id).x;
  double disp = 0;
  for (const auto& [step, rows] : ref) disp = std::max(disp, (rows.at(id).x - x0).norm());
  const double vpk = peak_norm(ref, id, &Row::v);
  const double wsc = std::max(peak_norm(ref, id, &Row::w), vpk / radius);
  for (const auto& [step, rows] : ref) {
    const Row& r = rows.at(id);
    const Row& d = dem.at(step).at(id);
    s.x_hist = std::max(s.x_hist, (d.x - r.x).norm() / disp);
    s.v_hist = std::max(s.v_hist, (d.v - r.v).norm() / vpk);
    s.w_hist = std::max(s.w_hist, (d.w - r.w).norm() / wsc);
  }
  const long last = ref.rbegin()->first;
  EXPECT_EQ(last, c.steps) << "reference does not reach the last step";
  const Row& r = ref.rbegin()->second.at(id);
  const Row& d = dem.at(last).at(id);
  s.x_end = (d.x - r.x).norm() / disp;
  s.v_end = (d.v - r.v).norm() / vpk;
  s.w_end = (d.w - r.w).norm() / wsc;
  return s;
}

// Steps where particle 1's contact sticks or slips, read from the reference (LIGGGHTS), to show that
// a case really covers both branches of the Coulomb cap. Particle 1 has one contact; its total force
// minus gravity is the contact force. Slip: |F_t| = mu |F_n| to rounding (the force was rescaled onto
// the cap). Stick: anything else; |F_t| may then exceed mu |F_n|, because the cap tests the spring part
// k_t |xi| only and the dashpot is added after it.
void count_regimes(const GoldenCase& c, const History& ref, long& stick, long& slip) {
  stick = slip = 0;
  const double mu = c.walls.empty() ? c.pairs.front().friction : c.pairs[1].friction;  // (1,1) or (1,2)
  const CaseParticle& p = c.particles.front();
  const double mass = 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius, 3) * c.materials[p.type - 1].density;
  for (const auto& [step, rows] : ref) {
    const Row& p1 = rows.at(1);
    const Vec3 f = p1.f - mass * c.gravity;
    if (f.norm() < 1e-12 * mass * 9.81) continue;  // no contact (gravity only)
    const Vec3 n = c.walls.empty() ? Vec3((p1.x - rows.at(2).x).normalized()) : Vec3(0, 0, 1);
    // with `cohesion sjkr` (tangential_reduce off) the cap is mu times the normal force less the cohesion
    // -k A, A the SJKR contact area of the spheres or of the sphere's disk on the plane
    double area = 0;
    if (c.cohesion_energy_density > 0) {
      const double r1 = p.radius;
      if (c.walls.empty()) {
        const double r2 = c.particles[1].radius, d = (p1.x - rows.at(2).x).norm();
        area = -std::numbers::pi / 4 * (d - r1 - r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2) / (d * d);
      } else {
        area = std::numbers::pi * (r1 * r1 - p1.x.z() * p1.x.z());
      }
    }
    const double ft = (f - f.dot(n) * n).norm();
    const double fn = f.dot(n) + c.cohesion_energy_density * area;
    if (std::fabs(ft - mu * std::fabs(fn)) <= 1e-9 * mu * std::fabs(fn)) ++slip;
    else ++stick;
  }
}

// In live mode: the committed copy must describe the same case and hold the same numbers (to the
// rounding of another LIGGGHTS build), so that editing make_golden.py without regenerating fails.
void check_stored_copy(const std::string& name, const fs::path& live_dir, const History& live) {
  const fs::path dir = stored_dir() / name;
  ASSERT_TRUE(fs::exists(dir / "setup.txt")) << "no committed data for " << name << "; run make_golden.py";
  auto without_every = [](const fs::path& p) {
    std::string out;
    std::istringstream in(read_text(p));
    for (std::string l; std::getline(in, l);)
      if (l.rfind("every ", 0) != 0) out += l + "\n";
    return out;
  };
  EXPECT_EQ(without_every(dir / "setup.txt"), without_every(live_dir / "setup.txt"))
      << "tests/golden/data/" << name << "/setup.txt is stale; rerun tests/golden/make_golden.py";
  const History stored = parse_reference(dir / "reference.csv");
  double worst = 0;
  for (const auto& [step, rows] : stored) {
    auto it = live.find(step);
    ASSERT_NE(it, live.end()) << "stored step " << step << " not in the live output";
    for (const auto& [id, r] : rows) {
      const Row& l = it->second.at(id);
      for (auto q : {&Row::x, &Row::v, &Row::w, &Row::f, &Row::t}) {
        const double sc = std::max(peak_norm(live, id, q), 1e-300);
        worst = std::max(worst, ((r.*q) - (l.*q)).norm() / sc);
      }
    }
  }
  std::printf("[golden] %s: committed copy vs live LIGGGHTS: max rel diff %.3e\n", name.c_str(), worst);
  // 1e-9: another LIGGGHTS build may round differently; anything larger means the data is stale
  EXPECT_LE(worst, 1e-9) << "tests/golden/data/" << name
                         << " differs from the installed LIGGGHTS; rerun tests/golden/make_golden.py";
}

class LiggghtsContact : public ::testing::TestWithParam<const char*> {};

TEST_P(LiggghtsContact, ForceAndTorqueHistoriesMatch) {
  const std::string name = GetParam();
  Reference ref;
  choose_reference(name, ref);
  ASSERT_FALSE(ref.dir.empty());
  const fs::path dir = ref.dir / name;
  const GoldenCase c = parse_setup(dir / "setup.txt");
  const History lig = parse_reference(dir / "reference.csv");
  long builds = 0;
  const History dem = run_demlab(c, 1, &builds);
  const long lig_builds = reference_list_builds(dir / "reference.csv");
  std::printf("[golden] %s: reference = %s (%s), %zu rows every %ld steps, norm: component peak (see file header)\n",
              name.c_str(), ref.live ? "LIVE liggghts" : "STORED tests/golden/data", ref.why.c_str(), lig.size(),
              c.every);
  RecordProperty("reference", ref.live ? "live" : "stored");
  std::printf("[golden] %s: neighbour-list builds demlab %ld, LIGGGHTS %ld\n", name.c_str(), builds, lig_builds);
  // the same rebuild rule (a particle moved more than skin/2), so the same steps: an open pair's history
  // is dropped at a rebuild, and a different schedule would show in g_pair_recontact_rebuild
  if (lig_builds >= 0) {
    EXPECT_EQ(builds, lig_builds);
  }

  for (const auto& p : c.particles) {
    const Stats s = compare(c, lig, dem, p.id, p.radius);
    std::printf("[golden] %s particle %d: max rel diff force %.3e torque %.3e | end x %.3e v %.3e w %.3e | "
                "history x %.3e v %.3e w %.3e\n",
                name.c_str(), p.id, s.f, s.t, s.x_end, s.v_end, s.w_end, s.x_hist, s.v_hist, s.w_hist);
    EXPECT_LE(s.f, c.tolerance) << "force history, particle " << p.id;
    EXPECT_LE(s.t, c.tolerance) << "torque history, particle " << p.id;
    EXPECT_LE(s.x_end, c.tolerance) << "final position, particle " << p.id;
    EXPECT_LE(s.v_end, c.tolerance) << "final velocity, particle " << p.id;
    EXPECT_LE(s.w_end, c.tolerance) << "final angular velocity, particle " << p.id;
  }

  if (c.particles.size() + c.walls.size() == 2) {  // particle 1 has a single contact
    long stick = 0, slip = 0;
    count_regimes(c, lig, stick, slip);
    std::printf("[golden] %s: contact rows stick %ld slip %ld\n", name.c_str(), stick, slip);
    EXPECT_GT(stick + slip, 0) << "the case never makes contact";
    if (name != "a_head_on") {
      // the oblique cases must exercise both branches of the Coulomb cap
      EXPECT_GE(stick, 5);
      EXPECT_GE(slip, 5);
    }
  }
  if (ref.live) check_stored_copy(name, dir, lig);
}

INSTANTIATE_TEST_SUITE_P(Golden, LiggghtsContact,
                         ::testing::Values("a_head_on", "b_oblique_stick_slip", "c_oblique_cdt",
                                           "d_wall_oblique_cdt", "e_wall_initial_overlap", "f_pair_recontact",
                                           "g_pair_recontact_rebuild", "h_pair_sjkr", "i_wall_sjkr_cdt",
                                           "j_pair_epsd2", "k_wall_epsd2_setup", "l_wall_recontact"),
                         [](const ::testing::TestParamInfo<const char*>& i) { return std::string(i.param); });

}  // namespace
}  // namespace demlab::golden
