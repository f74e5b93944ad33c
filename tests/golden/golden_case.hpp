// Golden LIGGGHTS cases: reading the files written by tests/golden/make_golden.py, choosing between
// live LIGGGHTS output and the committed copy, and running the same case in demlab.
//
// Files of one case (folder <case>/):
//   setup.txt      the case for demlab (dt, steps, materials, coefficients, particles, walls, tolerance)
//   reference.csv  LIGGGHTS' dump: step,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz (%.17g)
//
// Where the reference comes from (DEMLAB_GOLDEN_LIGGGHTS = auto | live | stored, default auto):
//   live    run make_golden.py for the case into a temporary folder, so the test cross-checks the
//           LIGGGHTS installed on this machine, every step. Fails if liggghts or python3 is missing.
//   stored  use tests/golden/data/<case>/ (every 10th step, 25th for f/g), committed, no LIGGGHTS needed.
//   auto    live when `liggghts` and `python3` are on PATH, stored otherwise.
// The test prints which one it used. In live mode the committed copy is also checked against the live
// output, so stale data (make_golden.py edited without regenerating) fails loudly.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>  // mkdtemp

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/state.hpp"
#include "core/step.hpp"

namespace demlab::golden {

namespace fs = std::filesystem;
using dem::Vec3;

struct CaseMaterial {
  int type = 0;
  std::string name;
  double youngs = 0, poisson = 0, density = 0;
};
struct CasePair {
  int a = 0, b = 0;
  double friction = 0, restitution = 1, rolling = 0;
};
struct CaseParticle {
  int id = 0, type = 0;
  double radius = 0;
  Vec3 x, v, w;
};
struct CaseWall {
  std::string style;  // xplane | yplane | zplane (LIGGGHTS primitive)
  double offset = 0;
  int type = 0;
};

struct GoldenCase {
  std::string name;
  double dt = 0;
  long steps = 0;
  long every = 1;
  std::string rolling = "none";
  Vec3 gravity = Vec3::Zero();
  double tolerance = 0;
  double cohesion_energy_density = 0;  // LIGGGHTS `cohesion sjkr` on every type pair, 0 = off [J/m^3]
  std::vector<CaseMaterial> materials;
  std::vector<CasePair> pairs;
  std::vector<CaseParticle> particles;
  std::vector<CaseWall> walls;
};

// One dumped row: the state of one particle after a step (LIGGGHTS end of step).
struct Row {
  Vec3 x, v, w, f, t;
};
// step -> particle id -> row
using History = std::map<long, std::map<int, Row>>;

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline GoldenCase parse_setup(const fs::path& path) {
  GoldenCase c;
  c.name = path.parent_path().filename().string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "dt") ls >> c.dt;
    else if (key == "steps") ls >> c.steps;
    else if (key == "every") ls >> c.every;
    else if (key == "rolling") ls >> c.rolling;
    else if (key == "gravity") ls >> c.gravity.x() >> c.gravity.y() >> c.gravity.z();
    else if (key == "tolerance") ls >> c.tolerance;
    else if (key == "cohesion_energy_density") ls >> c.cohesion_energy_density;
    else if (key == "material") {
      CaseMaterial m;
      ls >> m.type >> m.name >> m.youngs >> m.poisson >> m.density;
      c.materials.push_back(m);
    } else if (key == "pair") {
      CasePair p;
      ls >> p.a >> p.b >> p.friction >> p.restitution >> p.rolling;
      c.pairs.push_back(p);
    } else if (key == "particle") {
      CaseParticle p;
      ls >> p.id >> p.type >> p.radius >> p.x.x() >> p.x.y() >> p.x.z() >> p.v.x() >> p.v.y() >> p.v.z() >>
          p.w.x() >> p.w.y() >> p.w.z();
      c.particles.push_back(p);
    } else if (key == "wall") {
      CaseWall w;
      ls >> w.style >> w.offset >> w.type;
      c.walls.push_back(w);
    } else {
      throw std::runtime_error(path.string() + ": unknown key '" + key + "'");
    }
    if (ls.fail()) throw std::runtime_error(path.string() + ": cannot parse line '" + line + "'");
  }
  if (!(c.dt > 0) || c.steps <= 0 || c.every <= 0 || !(c.tolerance > 0) || c.particles.empty())
    throw std::runtime_error(path.string() + ": incomplete case");
  std::sort(c.particles.begin(), c.particles.end(),
            [](const CaseParticle& a, const CaseParticle& b) { return a.id < b.id; });
  return c;
}

inline History parse_reference(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  History h;
  std::string line;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {  // column line
      header = true;
      if (line.rfind("step,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz,tx,ty,tz", 0) != 0)
        throw std::runtime_error(path.string() + ": unexpected columns '" + line + "'");
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ls(line);
    long step;
    int id;
    double v[15];
    ls >> step >> id;
    for (double& d : v) ls >> d;
    if (ls.fail()) throw std::runtime_error(path.string() + ": bad row '" + line + "'");
    Row& r = h[step][id];
    r.x = Vec3(v[0], v[1], v[2]);
    r.v = Vec3(v[3], v[4], v[5]);
    r.w = Vec3(v[6], v[7], v[8]);
    r.f = Vec3(v[9], v[10], v[11]);
    r.t = Vec3(v[12], v[13], v[14]);
  }
  if (h.empty()) throw std::runtime_error(path.string() + ": no rows");
  return h;
}

// LIGGGHTS' neighbour-list builds during the run (setup excluded), from the reference's comment line;
// -1 if the file does not say.
inline long reference_list_builds(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  const std::string key = "# neighbor_list_builds ";
  while (std::getline(in, line) && !line.empty() && line[0] == '#')
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + key.size());
  return -1;
}

// ---- where the reference comes from ----

inline bool on_path(const char* exe) {
  const std::string cmd = std::string("command -v ") + exe + " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

inline fs::path stored_dir() { return fs::path(DEMLAB_SOURCE_DIR) / "tests" / "golden" / "data"; }

struct Reference {
  fs::path dir;         // folder holding <case>/setup.txt and reference.csv
  bool live = false;    // true: produced now by the installed LIGGGHTS
  std::string why;      // how the choice was made, for the log
  fs::path tmp;         // temporary folder to remove (live mode)
  ~Reference() {
    if (!tmp.empty() && !std::getenv("DEMLAB_GOLDEN_KEEP")) {
      std::error_code ec;
      fs::remove_all(tmp, ec);
    }
  }
};

// Chooses live or stored for one case; in live mode runs make_golden.py. Sets a gtest failure and returns
// an empty dir when the live run was required but failed.
inline void choose_reference(const std::string& case_name, Reference& ref) {
  const char* env = std::getenv("DEMLAB_GOLDEN_LIGGGHTS");
  const std::string mode = env ? env : "auto";
  const bool have = on_path("liggghts") && on_path("python3");
  bool live = false;
  if (mode == "stored") {
    ref.why = "DEMLAB_GOLDEN_LIGGGHTS=stored";
  } else if (mode == "live") {
    live = true;
    ref.why = "DEMLAB_GOLDEN_LIGGGHTS=live";
    if (!have) {
      ADD_FAILURE() << "DEMLAB_GOLDEN_LIGGGHTS=live but liggghts or python3 is not on PATH";
      return;
    }
  } else {
    live = have;
    ref.why = have ? "liggghts found on PATH" : "liggghts not on PATH";
    if (mode != "auto") ADD_FAILURE() << "DEMLAB_GOLDEN_LIGGGHTS must be auto, live or stored, not '" << mode << "'";
  }
  if (!live) {
    ref.dir = stored_dir();
    return;
  }
  std::string templ = (fs::temp_directory_path() / "demlab_golden_XXXXXX").string();
  if (!mkdtemp(templ.data())) {
    ADD_FAILURE() << "mkdtemp failed for " << templ;
    return;
  }
  ref.tmp = templ;
  const fs::path log = ref.tmp / "make_golden.log";
  const std::string cmd = "python3 '" + (fs::path(DEMLAB_SOURCE_DIR) / "tests/golden/make_golden.py").string() +
                          "' --out '" + ref.tmp.string() + "' --liggghts-data '" + std::string(DEMLAB_LIGGGHTS_DATA_DIR) + "' --every 1 --case " + case_name +
                          " > '" + log.string() + "' 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    ADD_FAILURE() << "make_golden.py failed:\n" << cmd << "\n" << read_text(log);
    return;
  }
  ref.dir = ref.tmp;
  ref.live = true;
}

// ---- demlab side ----

inline dem::Model build_model(const GoldenCase& c) {
  dem::Model m;
  for (const auto& mat : c.materials) {
    const int id = m.materials.add({mat.name, mat.youngs, mat.poisson, mat.density});
    if (id != mat.type - 1) throw std::runtime_error("materials must be listed by type 1, 2, ...");
  }
  for (const auto& p : c.pairs) m.materials.set_pair(p.a - 1, p.b - 1, {p.friction, p.restitution, p.rolling});
  m.materials.finalize();
  m.dt = c.dt;
  m.skin = 1.0e-3;  // as `neighbor 1.0e-3 bin`; only decides list rebuilds, not forces
  m.gravity = c.gravity;
  m.rolling = dem::rolling_model_from_name(c.rolling, c.name + "/setup.txt");
  m.effects.cohesion_energy_density = c.cohesion_energy_density;
  for (const auto& w : c.walls) {
    const int axis = w.style == "xplane" ? 0 : w.style == "yplane" ? 1 : w.style == "zplane" ? 2 : -1;
    if (axis < 0) throw std::runtime_error("unsupported wall style " + w.style);
    // the plane's normal points to the side the particles start on (LIGGGHTS planes act on both sides)
    const double side = c.particles.front().x[axis] >= w.offset ? 1.0 : -1.0;
    dem::PlaneWall pw;
    pw.name = w.style;
    pw.normal = Vec3::Zero();
    pw.normal[axis] = side;
    pw.offset = side * w.offset;
    pw.material = w.type - 1;
    m.walls.push_back(pw);
  }
  m.validate();
  return m;
}

inline void build_state(const dem::Model& m, const GoldenCase& c, dem::State& s) {
  const int n = static_cast<int>(c.particles.size());
  dem::resize_state(s, n);
  for (int i = 0; i < n; ++i) {
    const auto& p = c.particles[i];
    dem::set_particle(m, s, i, p.id, p.type - 1, p.radius, p.x);
    s.v.col(i) = p.v;
    s.omega.col(i) = p.w;
  }
  dem::update_derived(s);
}

// Runs the case in demlab and records the same rows LIGGGHTS dumps: step 0 after setup, then every
// `every` steps, each after the step's final integration. *list_builds: list builds after setup.
inline History run_demlab(const GoldenCase& c, long every, long* list_builds = nullptr) {
  const dem::Model m = build_model(c);
  dem::State s;
  build_state(m, c, s);
  dem::Workspace ws;
  dem::set_threads(ws, 1);
  auto record = [&](History& h) {
    auto& rows = h[s.step];
    for (int i = 0; i < s.n; ++i) rows[s.id[i]] = Row{s.x.col(i), s.v.col(i), s.omega.col(i), s.force.col(i), s.torque.col(i)};
  };
  History h;
  dem::prepare(m, s, ws);
  record(h);
  for (long k = 1; k <= c.steps; ++k) {
    dem::step(m, s, ws);
    if (k % every == 0) record(h);
  }
  EXPECT_FALSE(s.warnings.any()) << "demlab warnings in case " << c.name;
  if (list_builds) *list_builds = s.neighbor_builds - 1;  // minus the build in prepare() (LIGGGHTS setup)
  return h;
}

}  // namespace demlab::golden
