// `demlab bench`: engine throughput on the settled paper bed, optionally against LIGGGHTS on the
// same grains. Prints figures; never asserts timings.
//
// Beds (settled by LIGGGHTS, shared/reference/liggghts/data): N ~ 3k -> settled_3121 (W 0.03375 m),
// ~28k -> settled_27746 (W 0.30 m), ~111k -> settled_27746 copied 4 times along x (W 1.2 m).
// Model: the reference's Hertz-Mindlin history, PDMS grains, rigid walls x = 0, W, y = 0, T, z = 0,
// gravity, dt 1.2e-5 s, skin 1e-3 m.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "core/measures.hpp"
#include "core/packing.hpp"
#include "core/step.hpp"
#include "util/errors.hpp"
#include "util/json.hpp"

namespace demlab::cli {

namespace {

struct Bed {
  std::string dump;   // file name under the data folder
  int copies;         // replicas along x
  double width;       // W of one copy [m]
};

std::string shared_dir() {
  if (const char* e = std::getenv("DEMLAB_SHARED_DIR")) return e;
  for (const char* c : {"../shared", "../../shared", "../../../shared"})
    if (std::filesystem::exists(std::filesystem::path(c) / "reference/liggghts/data")) return c;
#ifdef DEMLAB_SOURCE_DIR
  return std::string(DEMLAB_SOURCE_DIR) + "/../shared";
#else
  return "../shared";
#endif
}

Bed pick_bed(int n) {
  if (n <= 10000) return {"settled_3121.dump.gz", 1, 0.03375};
  if (n <= 60000) return {"settled_27746.dump.gz", 1, 0.30};
  return {"settled_27746.dump.gz", 4, 0.30};
}

dem::Model bench_model(double W, double T) {
  dem::Model m;
  const int pdms = m.materials.add({"pdms", 21.97e6, 0.495, 970.0});
  const int wall = m.materials.add({"wall", 2.1e11, 0.3, 2500.0});
  m.materials.set_pair(pdms, pdms, {0.59, 0.6, 0.0});
  m.materials.set_pair(pdms, wall, {0.5, 0.7, 0.0});
  m.materials.set_pair(wall, wall, {0.5, 0.7, 0.0});
  m.materials.finalize();
  m.dt = 1.2e-5;
  m.skin = 1.0e-3;
  m.walls = {{"bottom", dem::Vec3(0, 0, 1), 0.0, wall},
             {"left", dem::Vec3(1, 0, 0), 0.0, wall},
             {"right", dem::Vec3(-1, 0, 0), -W, wall},
             {"front", dem::Vec3(0, 1, 0), 0.0, wall},
             {"back", dem::Vec3(0, -1, 0), -T, wall}};
  m.box_lo = dem::Vec3(0, 0, 0);
  m.box_hi = dem::Vec3(W, T, 1.0);
  m.validate();
  return m;
}

void make_bed(const dem::Model& m, dem::State& s, const Bed& bed) {
  dem::State one;
  const std::string path = shared_dir() + "/reference/liggghts/data/" + bed.dump;
  dem::import_liggghts_dump(m, one, path, {0, 1, 1});
  dem::resize_state(s, one.n * bed.copies);
  for (int c = 0; c < bed.copies; ++c)
    for (int i = 0; i < one.n; ++i) {
      const int k = c * one.n + i;
      dem::Vec3 x = one.x.col(i);
      x.x() += c * bed.width;
      dem::set_particle(m, s, k, k + 1, one.material[i], one.radius[i], x);
    }
  dem::update_derived(s);
}

std::size_t bytes_of(const dem::State& s, const dem::Workspace& ws) {
  auto v = [](const auto& c) { return c.capacity() * sizeof(c[0]); };
  std::size_t b = 0;
  b += (s.x.size() + s.v.size() + s.omega.size() + s.force.size() + s.torque.size() + s.external_force.size() +
        s.x_at_build.size()) * sizeof(double);
  b += (s.radius.size() + s.mass.size() + s.inv_mass.size() + s.inv_inertia.size()) * sizeof(double);
  b += v(s.material) + v(s.id) + v(s.pairs.row) + v(s.pairs.col) + v(s.pairs.shear) + v(s.pairs.roll);
  for (const auto& w : s.walls) b += v(w.idx) + v(w.shear) + v(w.roll);
  b += v(s.foundation_contacts.idx) + v(s.foundation_contacts.shear) + v(s.foundation_contacts.roll);
  b += v(ws.col_ft) + v(ws.col_touch) + v(ws.col_row) + v(ws.col_pos) + v(ws.cell_start) + v(ws.cell_particles) + v(ws.particle_cell) + v(ws.next_pairs.row) +
       v(ws.next_pairs.col) + v(ws.next_pairs.shear) + v(ws.next_pairs.roll) + v(ws.next_surface.idx) +
       v(ws.next_surface.shear) + v(ws.row_count) + v(ws.foundation_force) + v(ws.foundation_on_base);
  return b;
}

long peak_rss_kb() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

struct RunResult {
  int threads = 0;
  std::vector<double> rates;     // particle-steps/s of each timed run
  double median_rate = 0;
  double ms_per_step = 0;
  double liggghts_rate = 0;      // median of LIGGGHTS runs at the same rank count (0 = not run)
  std::vector<double> liggghts_rates;
  long builds = 0;
  double pairs_per_grain = 0;     // listed (half) pairs
  double contacts_per_grain = 0;  // touching grain-grain contacts (half)
};

// Runs LIGGGHTS on demlab's exported bed; returns the particle-steps/s of each timed run.
std::vector<double> run_liggghts(const dem::State& s, const dem::Model& m, double W, double T, int ranks,
                                 long steps, int repeat, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const auto data = dir / "bed.data";
  if (!std::filesystem::exists(data))
    dem::export_liggghts_data(m, s, data.string(), {1, 2}, 3, dem::Vec3(W, T, 1.0));
  const auto in = dir / "in.bench";
  {
    std::ofstream f(in);
    f << "# generated by demlab bench: the reference in.bench on demlab's grains\n"
         "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\n"
         "communicate single vel yes\nunits si\nprocessors * 1 1\n"
         "read_data bed.data\nneighbor 1.0e-3 bin\nneigh_modify delay 0\n"
         "hard_particles yes\n"
         "fix m1 all property/global youngsModulus peratomtype 21.97e6 2.1e11 2.1e11\n"
         "fix m2 all property/global poissonsRatio peratomtype 0.495 0.3 0.3\n"
         "fix m3 all property/global coefficientRestitution peratomtypepair 3 0.6 0.7 0.7 0.7 0.7 0.7 0.7 0.7 0.7\n"
         "fix m4 all property/global coefficientFriction peratomtypepair 3 0.59 0.5 0.5 0.5 0.5 0.5 0.5 0.5 0.5\n"
         "pair_style gran model hertz tangential history\npair_coeff * *\n"
         "timestep 1.2e-5\nfix grav all gravity 9.81 vector 0.0 0.0 -1.0\n";
    const char* planes[5][2] = {{"xplane", "0.0"}, {"xplane", nullptr}, {"yplane", "0.0"}, {"yplane", nullptr}, {"zplane", "0.0"}};
    for (int k = 0; k < 5; ++k) {
      std::ostringstream pos;
      if (planes[k][1]) pos << planes[k][1];
      else pos << (k == 1 ? W : T);
      f << "fix w" << k << " all wall/gran model hertz tangential history primitive type 2 " << planes[k][0] << " "
        << pos.str() << "\n";
    }
    f << "fix integr all nve/sphere\nthermo 1000\nthermo_modify lost error norm no\nrun 1000\n";
    for (int r = 0; r < repeat; ++r) f << "run " << steps << "\n";
  }
  std::ostringstream cmd;
  cmd << "cd '" << dir.string() << "' && ";
  if (ranks > 1) cmd << "mpirun --allow-run-as-root --oversubscribe -np " << ranks << " ";
  cmd << "liggghts -in in.bench -log log." << ranks << " -echo none > out." << ranks << " 2>&1";
  if (std::system(cmd.str().c_str()) != 0)
    throw InputError("demlab bench --liggghts: LIGGGHTS failed; see " + (dir / ("out." + std::to_string(ranks))).string());
  std::ifstream log(dir / ("log." + std::to_string(ranks)));
  const std::regex re(R"(Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms)");
  std::vector<double> rates;
  int k = 0;
  for (std::string line; std::getline(log, line);) {
    std::smatch mm;
    if (std::regex_search(line, mm, re)) {
      if (k++ == 0) continue;  // warm-up run
      rates.push_back(std::stod(mm[4]) * std::stod(mm[3]) / std::stod(mm[1]));
    }
  }
  return rates;
}

std::vector<int> parse_threads(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, ',');) {
    char* end = nullptr;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (!end || *end || v < 1 || v > 1024) throw InputError("demlab bench: --threads '" + s + "': give counts like 1,2");
    out.push_back(static_cast<int>(v));
  }
  return out;
}

}  // namespace

int cmd_bench(const Args& args) {
  const int grains = static_cast<int>(args.integer("--grains", 27746));
  const std::vector<int> threads = parse_threads(args.option("--threads", "1,2"));
  const long steps = args.integer("--steps", 3000);
  const int repeat = static_cast<int>(args.integer("--repeat", 3));
  const long warm = args.integer("--warmup", 1000);
  const bool with_liggghts = args.flag("--liggghts");
  const bool json = args.flag("--json");
  const std::string workdir = args.option("--workdir", "/tmp/demlab-bench");
  args.reject_unknown();
  if (steps < 1 || repeat < 1 || warm < 0) throw InputError("demlab bench: --steps and --repeat must be >= 1");

  const Bed bed = pick_bed(grains);
  const double T = 0.02, W = bed.width * bed.copies;
  const dem::Model m = bench_model(W, T);
  dem::State initial;
  make_bed(m, initial, bed);
  if (!json)
    std::printf("demlab bench: %d grains (%s x%d, W %.4g m), %ld steps x %d timed runs after %ld warm-up steps\n",
                initial.n, bed.dump.c_str(), bed.copies, W, steps, repeat, warm);

  std::vector<RunResult> results;
  std::size_t bytes = 0;
  for (int t : threads) {
    RunResult r;
    r.threads = t;
    dem::State s = initial;
    dem::Workspace ws;
    dem::set_threads(ws, t);
    dem::prepare(m, s, ws);
    dem::run(m, s, ws, warm);
    const long b0 = s.neighbor_builds;
    for (int k = 0; k < repeat; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      dem::run(m, s, ws, steps);
      const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      r.rates.push_back(static_cast<double>(s.n) * steps / sec);
    }
    r.builds = s.neighbor_builds - b0;
    r.pairs_per_grain = static_cast<double>(s.pairs.size()) / s.n;
    long touching = 0;
    for (unsigned char c : ws.col_touch) touching += c;
    r.contacts_per_grain = static_cast<double>(touching) / s.n;
    r.median_rate = median(r.rates);
    r.ms_per_step = 1e3 * s.n / r.median_rate;
    bytes = std::max(bytes, bytes_of(s, ws));
    if (with_liggghts) {
      r.liggghts_rates = run_liggghts(initial, m, W, T, t, steps, repeat,
                                      std::filesystem::path(workdir) / std::to_string(initial.n));
      r.liggghts_rate = median(r.liggghts_rates);
    }
    if (!json) {
      std::printf("threads %d: %.3e particle-steps/s median (runs:", t, r.median_rate);
      for (double v : r.rates) std::printf(" %.3e", v);
      std::printf("), %.3f ms/step, %ld neighbour builds in %ld steps, %.2f listed pairs and %.2f contacts per grain\n",
                  r.ms_per_step, r.builds, steps * repeat, r.pairs_per_grain, r.contacts_per_grain);
      if (with_liggghts)
        std::printf("  LIGGGHTS %d rank(s): %.3e particle-steps/s median -> demlab/LIGGGHTS = %.2fx\n", t,
                    r.liggghts_rate, r.median_rate / r.liggghts_rate);
    }
    results.push_back(r);
  }
  const double bpg = static_cast<double>(bytes) / initial.n;
  const long rss = peak_rss_kb();
  if (json) {
    JsonWriter j;
    j.pretty(false);
    const RunResult& top = results.back();
    j.begin_object();
    j.field("grains", initial.n);
    j.field("threads", top.threads);
    j.field("steps", steps);
    j.field("repeat", repeat);
    j.field("particle_steps_per_s", top.median_rate);
    j.field("bytes_per_grain", bpg);
    j.field("peak_rss_kB", rss);
    if (with_liggghts) {
      j.field("liggghts_particle_steps_per_s", top.liggghts_rate);
      j.field("ratio_vs_liggghts", top.median_rate / top.liggghts_rate);
    }
    j.key("runs").begin_array();
    for (const auto& r : results) {
      j.begin_object();
      j.field("threads", r.threads);
      j.field("particle_steps_per_s", r.median_rate);
      j.key("timed_runs").begin_array();
      for (double v : r.rates) j.value(v);
      j.end_array();
      j.field("neighbor_builds", r.builds);
      j.field("pairs_per_grain", r.pairs_per_grain);
      j.field("contacts_per_grain", r.contacts_per_grain);
      if (with_liggghts) {
        j.field("liggghts_particle_steps_per_s", r.liggghts_rate);
        j.field("ratio_vs_liggghts", r.median_rate / r.liggghts_rate);
      }
      j.end_object();
    }
    j.end_array();
    j.end_object();
    std::printf("%s\n", j.str().c_str());
  } else {
    std::printf("memory: %.0f bytes per grain in engine arrays; peak RSS %.1f MB\n", bpg, rss / 1024.0);
  }
  return 0;
}

}  // namespace demlab::cli
