#include "core/packing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/random.hpp"
#include "util/errors.hpp"

namespace demlab::dem {

namespace {
// The lattice's geometry: staggered layers, a square layer of nx*ny sites, then a layer shifted by half a
// spacing sitting in its hollows ((nx-1)*(ny-1) sites); initial solid fraction ~0.45, so the bed falls
// only a few cm.
struct LatticeGeometry {
  int nx = 1, ny = 1;
  double ax = 0, ay = 0, h = 0, jz = 0, z0 = 0;
};
LatticeGeometry lattice_geometry(const LatticeSpec& p) {
  const std::string where = "packing";
  if (p.count <= 0) throw InputError(range_message(where, "count", p.count, "must be > 0"));
  if (!(p.d_min > 0)) throw InputError(range_message(where, "diameter_min", p.d_min, "must be > 0 m"));
  if (!(p.d_max >= p.d_min))
    throw InputError(range_message(where, "diameter_max", p.d_max, "must be >= diameter_min"));
  if (!(p.width > 0) || !(p.thickness > 0)) throw InputError(where + ": box width and thickness must be > 0");
  LatticeGeometry g;
  g.nx = std::max(1, static_cast<int>(std::lround(p.width / p.spacing_x)));
  g.ax = p.width / g.nx;
  g.ny = std::max(1, static_cast<int>(std::floor(p.thickness / (p.d_max * 1.05))));
  g.ay = p.thickness / g.ny;
  if (g.ax <= p.d_max * 1.02 || g.ay <= p.d_max * 1.02)
    throw InputError("packing: lattice spacing (" + std::to_string(g.ax) + ", " + std::to_string(g.ay) +
                     ") m is too small for diameter_max = " + std::to_string(p.d_max) +
                     " m; the box is too thin or lattice_spacing too small");
  const double off2 = 0.25 * g.ax * g.ax + 0.25 * g.ay * g.ay;
  const double hmin = std::sqrt(std::max(p.d_max * p.d_max - off2, 0.0));
  g.h = std::max(hmin * 1.08, hmin + 0.2e-3);
  g.jz = 0.4 * (g.h - hmin);
  g.z0 = 0.5 * p.d_max + 0.3e-3;
  return g;
}
}  // namespace

double lattice_top(const LatticeSpec& p) {
  const LatticeGeometry g = lattice_geometry(p);
  const long per_pair = static_cast<long>(g.nx) * g.ny + static_cast<long>(g.nx - 1) * (g.ny - 1);
  const long full_pairs = (p.count - 1) / per_pair, rest = p.count - full_pairs * per_pair;
  const long layers = 2 * full_pairs + (rest > static_cast<long>(g.nx) * g.ny ? 2 : 1);
  return g.z0 + static_cast<double>(layers - 1) * g.h + g.jz + 0.5 * p.d_max;
}

void generate_lattice(const Model& m, State& s, const LatticeSpec& p) {
  const LatticeGeometry g = lattice_geometry(p);
  const int nx = g.nx, ny = g.ny;
  const double ax = g.ax, ay = g.ay, h = g.h, jz = g.jz;
  Rng rng(p.seed);
  std::vector<Vec3> sites;
  sites.reserve(p.count);
  const double z0 = g.z0;
  for (int k = 0; static_cast<int>(sites.size()) < p.count; ++k) {
    const double z = z0 + k * h;
    std::vector<Vec3> layer;
    if (k % 2 == 0) {
      for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j) layer.emplace_back((i + 0.5) * ax, (j + 0.5) * ay, z);
    } else {
      for (int i = 0; i + 1 < nx; ++i)
        for (int j = 0; j + 1 < ny; ++j) layer.emplace_back((i + 1.0) * ax, (j + 1.0) * ay, z);
    }
    if (layer.empty()) throw InputError("packing: box too thin for a staggered lattice (need >= 2 sites across)");
    const int need = p.count - static_cast<int>(sites.size());
    if (static_cast<int>(layer.size()) > need) {
      // a partial top layer: random sites (Fisher-Yates prefix), kept in lattice order
      std::vector<int> order(layer.size());
      for (std::size_t q = 0; q < order.size(); ++q) order[q] = static_cast<int>(q);
      for (int q = 0; q < need; ++q) std::swap(order[q], order[q + rng.below(order.size() - q)]);
      std::sort(order.begin(), order.begin() + need);
      for (int q = 0; q < need; ++q) sites.push_back(layer[order[q]]);
    } else {
      sites.insert(sites.end(), layer.begin(), layer.end());
    }
  }
  resize_state(s, p.count);
  for (int i = 0; i < p.count; ++i) {
    const double d = rng.uniform(p.d_min, p.d_max);
    Vec3 x = sites[i];
    x.z() += rng.uniform(-jz, jz);
    set_particle(m, s, i, i + 1, p.material, 0.5 * d, x);
  }
  for (int i = 0; i < p.count; ++i) {
    s.v(0, i) = rng.uniform(-p.velocity_jitter, p.velocity_jitter);
    s.v(1, i) = rng.uniform(-p.velocity_jitter, p.velocity_jitter);
  }
  update_derived(s);
}

SettleReport settle(const Model& m, State& s, Workspace& ws, const SettleSpec& spec,
                    const std::function<void(long, const Quietness&)>& progress) {
  SettleReport r;
  const auto t0 = std::chrono::steady_clock::now();
  prepare(m, s, ws);
  for (int c = 0; c < spec.max_chunks; ++c) {
    run(m, s, ws, spec.chunk_steps);
    r.steps += spec.chunk_steps;
    const Quietness q = quietness(m, s);
    r.v_rms = q.v_rms;
    if (progress) progress(r.steps, q);
    if (q.v_rms < spec.v_rms_quiet) {
      r.settled = true;
      break;
    }
  }
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

void import_liggghts_dump(const Model& m, State& s, const std::string& path,
                          const std::vector<int>& type_to_material) {
  std::stringstream in;
  if (path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0) {
    // gzip-compressed dumps (as shipped in tests/data/liggghts/data) are read through gzip -dc
    std::ifstream probe(path);
    if (!probe) throw InputError(path + ": cannot open LIGGGHTS dump");
    const std::string cmd = "gzip -dc '" + path + "'";
    std::FILE* p = popen(cmd.c_str(), "r");
    if (!p) throw InputError(path + ": cannot run gzip to decompress it");
    char buf[1 << 16];
    for (std::size_t k; (k = std::fread(buf, 1, sizeof buf, p)) > 0;) in.write(buf, static_cast<std::streamsize>(k));
    if (pclose(p) != 0) throw InputError(path + ": gzip could not decompress it (corrupted?)");
  } else {
    std::ifstream f(path);
    if (!f) throw InputError(path + ": cannot open LIGGGHTS dump");
    in << f.rdbuf();
  }
  std::string line;
  long lineno = 0;
  std::vector<std::string> cols;
  std::vector<std::vector<double>> rows;
  long expected = -1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.rfind("ITEM: NUMBER OF ATOMS", 0) == 0) {
      if (!std::getline(in, line)) break;
      ++lineno;
      char* end = nullptr;
      expected = std::strtol(line.c_str(), &end, 10);
      if (end == line.c_str() || expected < 0)
        throw InputError(path + ":" + std::to_string(lineno) + ": expected the number of atoms, found '" + line + "'");
      continue;
    }
    if (line.rfind("ITEM: ATOMS", 0) == 0) {
      cols.clear();
      rows.clear();
      std::istringstream hs(line.substr(11));
      for (std::string c; hs >> c;) cols.push_back(c);
      continue;
    }
    if (line.rfind("ITEM:", 0) == 0 || cols.empty()) continue;
    std::istringstream ls(line);
    std::vector<double> vals;
    for (double v; ls >> v;) vals.push_back(v);
    if (vals.size() != cols.size())
      throw InputError(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(cols.size()) +
                       " columns, found " + std::to_string(vals.size()));
    rows.push_back(std::move(vals));
  }
  auto col = [&](const char* name) {
    for (std::size_t c = 0; c < cols.size(); ++c)
      if (cols[c] == name) return static_cast<int>(c);
    return -1;
  };
  const int cid = col("id"), ctype = col("type"), crad = col("radius"), cx = col("x"), cy = col("y"), cz = col("z");
  if (cid < 0 || ctype < 0 || crad < 0 || cx < 0 || cy < 0 || cz < 0)
    throw InputError(path + ": the ATOMS section must have the columns id type radius x y z");
  if (expected >= 0 && static_cast<long>(rows.size()) != expected)
    throw InputError(path + ": header says " + std::to_string(expected) + " atoms, file has " +
                     std::to_string(rows.size()) + " (truncated?)");
  std::sort(rows.begin(), rows.end(), [&](const auto& a, const auto& b) { return a[cid] < b[cid]; });
  const int cvx = col("vx"), cvy = col("vy"), cvz = col("vz");
  const int cwx = col("omegax"), cwy = col("omegay"), cwz = col("omegaz");
  resize_state(s, static_cast<int>(rows.size()));
  for (int i = 0; i < s.n; ++i) {
    const auto& r = rows[i];
    const int type = static_cast<int>(r[ctype]);
    if (type < 1 || type > static_cast<int>(type_to_material.size()) || type_to_material[type - 1] < 0)
      throw InputError(path + ": atom id " + std::to_string(static_cast<long>(r[cid])) + " has type " +
                       std::to_string(type) + " with no material mapped to it");
    if (!(r[crad] > 0))
      throw InputError(path + ": atom id " + std::to_string(static_cast<long>(r[cid])) + ": radius must be > 0");
    set_particle(m, s, i, static_cast<int>(r[cid]), type_to_material[type - 1], r[crad], Vec3(r[cx], r[cy], r[cz]));
    if (cvx >= 0 && cvy >= 0 && cvz >= 0) s.v.col(i) = Vec3(r[cvx], r[cvy], r[cvz]);
    if (cwx >= 0 && cwy >= 0 && cwz >= 0) s.omega.col(i) = Vec3(r[cwx], r[cwy], r[cwz]);
  }
  update_derived(s);
}

void export_liggghts_data(const Model& m, const State& s, const std::string& path,
                          const std::vector<int>& material_to_type, int n_types, const Vec3& box_hi) {
  const std::string tmp = path + ".tmp";
  {
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) throw InputError(path + ": cannot write");
    std::fprintf(f, "LIGGGHTS data file written by demlab: %d spheres\n\n%d atoms\n%d atom types\n\n", s.n, s.n, n_types);
    std::fprintf(f, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n\nAtoms\n\n", box_hi.x(), box_hi.y(), box_hi.z());
    for (int i = 0; i < s.n; ++i) {
      const double rho = m.materials.material(s.material[i]).density;
      std::fprintf(f, "%d %d %.17g %.17g %.17g %.17g %.17g\n", s.id[i], material_to_type[s.material[i]],
                   2 * s.radius[i], rho, s.x(0, i), s.x(1, i), s.x(2, i));
    }
    std::fprintf(f, "\nVelocities\n\n");
    for (int i = 0; i < s.n; ++i)
      std::fprintf(f, "%d %.17g %.17g %.17g %.17g %.17g %.17g\n", s.id[i], s.v(0, i), s.v(1, i), s.v(2, i),
                   s.omega(0, i), s.omega(1, i), s.omega(2, i));
    if (std::fclose(f) != 0) throw InputError(path + ": write failed");
  }
  std::rename(tmp.c_str(), path.c_str());
}

void export_liggghts_dump(const State& s, const std::string& path, const std::vector<int>& material_to_type) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw InputError(path + ": cannot write");
  std::fprintf(f, "ITEM: TIMESTEP\n%lld\nITEM: NUMBER OF ATOMS\n%d\nITEM: ATOMS id type radius x y z vx vy vz\n",
               static_cast<long long>(s.step), s.n);
  for (int i = 0; i < s.n; ++i)
    std::fprintf(f, "%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", s.id[i], material_to_type[s.material[i]],
                 s.radius[i], s.x(0, i), s.x(1, i), s.x(2, i), s.v(0, i), s.v(1, i), s.v(2, i));
  if (std::fclose(f) != 0) throw InputError(path + ": write failed");
  std::rename(tmp.c_str(), path.c_str());
}

}  // namespace demlab::dem
