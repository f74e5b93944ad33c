#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/neighbor/neighbor.hpp"
#include "core/fluid.hpp"
#include "core/contact/geometry.hpp"
#include "util/errors.hpp"

namespace demlab::dem {

namespace {

bool finite3(const double* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

struct Grid {
  Vec3 lo;
  double inv_h;
  int nx, ny, nz;
  int cell_of(const double* p) const {
    int cx = static_cast<int>((p[0] - lo.x()) * inv_h);
    int cy = static_cast<int>((p[1] - lo.y()) * inv_h);
    int cz = static_cast<int>((p[2] - lo.z()) * inv_h);
    cx = std::clamp(cx, 0, nx - 1);
    cy = std::clamp(cy, 0, ny - 1);
    cz = std::clamp(cz, 0, nz - 1);
    return (cz * ny + cy) * nx + cx;
  }
};

// Resizes a list buffer, growing its capacity by a quarter beyond the need when it must grow: a bed
// that compacts lists a few per cent more pairs build after build, and each of those builds would
// otherwise reallocate every per-pair buffer (no allocation in a step once the run's size is reached).
template <class V>
void resize_list(V& v, std::size_t n) {
  if (n > v.capacity()) v.reserve(n + n / 4);
  v.resize(n);
}

// Bins particles by counting sort (ascending index within a cell). Non-finite particles go nowhere.
Grid bin_particles(const State& s, double cutoff, Workspace& ws) {
  const int n = s.n;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::max());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::max());
  for (int i = 0; i < n; ++i) {
    const double* p = s.x.col(i).data();
    if (!finite3(p)) continue;
    lo = lo.cwiseMin(s.x.col(i));
    hi = hi.cwiseMax(s.x.col(i));
  }
  if (lo.x() > hi.x()) lo = hi = Vec3::Zero();
  Grid g;
  double h = cutoff;
  // cap the grid at ~4 cells per particle so a stray particle cannot blow up memory
  const double max_cells = 4.0 * n + 64.0;
  for (;;) {
    const Vec3 ext = (hi - lo) / h;
    const double cells = (std::floor(ext.x()) + 1) * (std::floor(ext.y()) + 1) * (std::floor(ext.z()) + 1);
    if (cells <= max_cells) break;
    h *= 1.5;
  }
  g.lo = lo;
  g.inv_h = 1.0 / h;
  g.nx = static_cast<int>((hi.x() - lo.x()) * g.inv_h) + 1;
  g.ny = static_cast<int>((hi.y() - lo.y()) * g.inv_h) + 1;
  g.nz = static_cast<int>((hi.z() - lo.z()) * g.inv_h) + 1;
  const int ncells = g.nx * g.ny * g.nz;
  ws.cell_start.assign(ncells + 1, 0);
  ws.particle_cell.resize(n);
  ws.cell_particles.resize(n);
  for (int i = 0; i < n; ++i) {
    const double* p = s.x.col(i).data();
    const int c = finite3(p) ? g.cell_of(p) : -1;
    ws.particle_cell[i] = c;
    if (c >= 0) ++ws.cell_start[c + 1];
  }
  for (int c = 0; c < ncells; ++c) ws.cell_start[c + 1] += ws.cell_start[c];
  ws.row_count.assign(ncells, 0);
  for (int i = 0; i < n; ++i) {
    const int c = ws.particle_cell[i];
    if (c < 0) continue;
    ws.cell_particles[ws.cell_start[c] + ws.row_count[c]++] = i;
  }
  return g;
}

// Visits candidates j > i of particle i within R_i + R_j + reach; f(j) is called in no particular order.
template <class F>
void for_each_candidate(const State& s, const Grid& g, const Workspace& ws, double reach, int i, F&& f) {
  const int c = ws.particle_cell[i];
  if (c < 0) return;
  const int cx = c % g.nx, cy = (c / g.nx) % g.ny, cz = c / (g.nx * g.ny);
  const double* xi = s.x.col(i).data();
  const double ri = s.radius[i];
  for (int dz = -1; dz <= 1; ++dz) {
    const int z = cz + dz;
    if (z < 0 || z >= g.nz) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= g.ny) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = cx + dx;
        if (x < 0 || x >= g.nx) continue;
        const int cc = (z * g.ny + y) * g.nx + x;
        for (int k = ws.cell_start[cc]; k < ws.cell_start[cc + 1]; ++k) {
          const int j = ws.cell_particles[k];
          if (j <= i) continue;
          const double* xj = s.x.col(j).data();
          const double ddx = xi[0] - xj[0], ddy = xi[1] - xj[1], ddz = xi[2] - xj[2];
          const double cut = ri + s.radius[j] + reach;
          if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) f(j);
        }
      }
    }
  }
}

// Copies history from an old sorted list into a new sorted list (matching keys), zero elsewhere.
// Shear and rolling history have 3 values per entry, creep history one; null arrays are skipped.
struct HistoryIn {
  const double* shear;
  const double* roll;
  const double* creep;
};
struct HistoryOut {
  double* shear;
  double* roll;
  double* creep;
};

void merge_history(const int* old_key, int old_n, HistoryIn old_h, const int* new_key, int new_n, HistoryOut new_h) {
  int a = 0;
  for (int b = 0; b < new_n; ++b) {
    while (a < old_n && old_key[a] < new_key[b]) ++a;
    const bool hit = a < old_n && old_key[a] == new_key[b];
    for (int c = 0; c < 3; ++c) new_h.shear[3 * b + c] = hit ? old_h.shear[3 * a + c] : 0.0;
    if (new_h.roll)
      for (int c = 0; c < 3; ++c) new_h.roll[3 * b + c] = (hit && old_h.roll) ? old_h.roll[3 * a + c] : 0.0;
    if (new_h.creep) new_h.creep[b] = (hit && old_h.creep) ? old_h.creep[a] : 0.0;
  }
}

const double* data_or_null(const std::vector<double>& v) { return v.empty() ? nullptr : v.data(); }

void rebuild_surface(SurfaceList& list, SurfaceList& scratch, bool with_roll, bool with_creep,
                     const std::vector<int>& candidates) {
  scratch.idx = candidates;
  resize_list(scratch.shear, 3 * candidates.size());
  resize_list(scratch.roll, with_roll ? 3 * candidates.size() : 0);
  resize_list(scratch.creep, with_creep ? candidates.size() : 0);
  merge_history(list.idx.data(), list.size(),
                HistoryIn{list.shear.data(), data_or_null(list.roll), data_or_null(list.creep)},
                scratch.idx.data(), scratch.size(),
                HistoryOut{scratch.shear.data(), with_roll ? scratch.roll.data() : nullptr,
                           with_creep ? scratch.creep.data() : nullptr});
  std::swap(list, scratch);
}

}  // namespace

double foundation_distance(const FoundationSpec& f, double z_base, const Vec3& x, Vec3& normal) {
  const Vec3 lo(f.x_center - 0.5 * f.width, f.y_min, z_base);
  const Vec3 hi(f.x_center + 0.5 * f.width, f.y_max, z_base + f.height);
  const Vec3 cp = x.cwiseMax(lo).cwiseMin(hi);
  const Vec3 d = x - cp;
  const double dist = d.norm();
  if (dist > 0.0) {
    normal = d / dist;
    return dist;
  }
  // centre inside the block: push out through the nearest face
  const double pen[6] = {x.x() - lo.x(), hi.x() - x.x(), x.y() - lo.y(),
                         hi.y() - x.y(), x.z() - lo.z(), hi.z() - x.z()};
  const Vec3 nrm[6] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  int best = 0;
  for (int k = 1; k < 6; ++k)
    if (pen[k] < pen[best]) best = k;
  normal = nrm[best];
  return -pen[best];
}

void sync_workspace(const State& s, Workspace& ws) {
  const int n = s.n;
  const int np = s.pairs.size();
  // transpose: column j lists the pairs (i, j) in ascending pair index; col_pos[k] is pair k's slot
  ws.col_row.assign(n + 1, 0);
  for (int k = 0; k < np; ++k) ++ws.col_row[s.pairs.col[k] + 1];
  for (int i = 0; i < n; ++i) ws.col_row[i + 1] += ws.col_row[i];
  resize_list(ws.col_pos, np);
  ws.row_count.assign(n, 0);
  for (int i = 0; i < n; ++i)
    for (int k = s.pairs.row[i]; k < s.pairs.row[i + 1]; ++k) {
      const int j = s.pairs.col[k];
      ws.col_pos[k] = ws.col_row[j] + ws.row_count[j]++;
    }
  resize_list(ws.col_ft, 6 * static_cast<std::size_t>(np));
  resize_list(ws.col_touch, np);
  // per-particle view of the wall lists (counting sort by particle, walls in order)
  ws.wall_row.assign(n + 1, 0);
  for (const auto& l : s.walls)
    for (int i : l.idx) ++ws.wall_row[i + 1];
  for (int i = 0; i < n; ++i) ws.wall_row[i + 1] += ws.wall_row[i];
  resize_list(ws.wall_entry, 2 * static_cast<std::size_t>(ws.wall_row[n]));
  ws.row_count.assign(n, 0);
  for (std::size_t w = 0; w < s.walls.size(); ++w)
    for (int e = 0; e < s.walls[w].size(); ++e) {
      const int i = s.walls[w].idx[e];
      const int q = ws.wall_row[i] + ws.row_count[i]++;
      ws.wall_entry[2 * q] = static_cast<int>(w);
      ws.wall_entry[2 * q + 1] = e;
    }
  ws.foundation_entry.assign(n, -1);
  for (int e = 0; e < s.foundation_contacts.size(); ++e) ws.foundation_entry[s.foundation_contacts.idx[e]] = e;
  ws.foundation_force.assign(3 * static_cast<std::size_t>(s.foundation_contacts.size()), 0.0);
  ws.foundation_on_base.assign(s.foundation_contacts.size(), 0);
}

bool lists_need_rebuild(const Model& m, const State& s) {
  if (!s.lists_valid) return true;
  const int n = s.n;
  const double* x = s.x.data();
  const double* x0 = s.x_at_build.data();
  double maxd2 = 0.0;
#pragma omp parallel for schedule(static) if (s.n > kParallelMin) reduction(max : maxd2)
  for (int i = 0; i < n; ++i) {
    const double dx = x[3 * i] - x0[3 * i], dy = x[3 * i + 1] - x0[3 * i + 1],
                 dz = x[3 * i + 2] - x0[3 * i + 2];
    maxd2 = std::max(maxd2, dx * dx + dy * dy + dz * dz);
  }
  return lists_need_rebuild(m, s, maxd2);
}

bool lists_need_rebuild(const Model& m, const State& s, double maxd2) {
  if (!s.lists_valid) return true;
  const double half = 0.5 * m.skin;
  if (maxd2 > half * half) return true;
  if (m.foundation.enabled) {
    const double fz = std::fabs(s.foundation.z - s.foundation.z_at_build);
    if (std::sqrt(maxd2) + fz > m.skin) return true;
  }
  return false;
}

void build_lists(const Model& m, State& s, Workspace& ws) {
  const int n = s.n;
  const bool with_roll = m.rolling == RollingModelKind::kEpsd2;
  const bool with_creep = m.effects.creep();
  double rmax = 0.0;
  for (int i = 0; i < n; ++i) rmax = std::max(rmax, s.radius[i]);
  // pairs are listed within R_i + R_j + skin, plus the reach of the liquid's forces on open pairs
  // (core/fluid.hpp): each grain moves less than skin/2 before the next build, so every pair that comes
  // within that reach before then is listed
  const double reach = m.skin + fluid_reach(m.effects);
  const double cutoff = 2.0 * rmax + reach;
  const Grid g = bin_particles(s, std::max(cutoff, 1e-12), ws);

  // --- pairs: count, prefix, fill, sort each row (parallel and deterministic) ---
  PairList& next = ws.next_pairs;
  next.row.assign(n + 1, 0);
#pragma omp parallel for schedule(dynamic, 256) if (s.n > kParallelMin)
  for (int i = 0; i < n; ++i) {
    int cnt = 0;
    for_each_candidate(s, g, ws, reach, i, [&](int) { ++cnt; });
    next.row[i + 1] = cnt;
  }
  for (int i = 0; i < n; ++i) next.row[i + 1] += next.row[i];
  const int np = next.row[n];
  resize_list(next.col, np);
  resize_list(next.shear, 3 * static_cast<std::size_t>(np));
  resize_list(next.roll, with_roll ? 3 * static_cast<std::size_t>(np) : 0);
  resize_list(next.creep, with_creep ? static_cast<std::size_t>(np) : 0);
  const PairList& old = s.pairs;
  // old lists are merged whenever they exist: after grow_state the first old_n particles keep their
  // indices (and their history); resize_state clears the lists
  const int old_n = static_cast<int>(old.row.size()) - 1;
#pragma omp parallel for schedule(dynamic, 256) if (s.n > kParallelMin)
  for (int i = 0; i < n; ++i) {
    int* out = next.col.data() + next.row[i];
    int cnt = 0;
    for_each_candidate(s, g, ws, reach, i, [&](int j) { out[cnt++] = j; });
    std::sort(out, out + cnt);
    const int b = next.row[i];
    if (i < old_n) {
      const int a = old.row[i];
      const HistoryIn from{old.shear.data() + 3 * a, old.roll.empty() ? nullptr : old.roll.data() + 3 * a,
                             old.creep.empty() ? nullptr : old.creep.data() + a};
      const HistoryOut to{next.shear.data() + 3 * b, with_roll ? next.roll.data() + 3 * b : nullptr,
                           with_creep ? next.creep.data() + b : nullptr};
      merge_history(old.col.data() + a, old.row[i + 1] - a, from, out, cnt, to);
      // LIGGGHTS 3.8.0 neighbour build: the history is carried over only for pairs touching now
      // (r < R_i + R_j); an open pair's history, kept since it opened (pair_row), is dropped here.
      for (int q = 0; q < cnt; ++q) {
        const int j = out[q];
        const double rs = s.radius[i] + s.radius[j];
        if ((s.x.col(i) - s.x.col(j)).squaredNorm() < rs * rs) continue;
        std::fill(next.shear.data() + 3 * (b + q), next.shear.data() + 3 * (b + q + 1), 0.0);
        if (with_roll) std::fill(next.roll.data() + 3 * (b + q), next.roll.data() + 3 * (b + q + 1), 0.0);
        if (with_creep) next.creep[b + q] = 0.0;
      }
    } else {
      std::fill(next.shear.data() + 3 * b, next.shear.data() + 3 * (b + cnt), 0.0);
      if (with_roll) std::fill(next.roll.data() + 3 * b, next.roll.data() + 3 * (b + cnt), 0.0);
      if (with_creep) std::fill(next.creep.data() + b, next.creep.data() + b + cnt, 0.0);
    }
  }
  std::swap(s.pairs, next);

  // --- walls ---
  s.walls.resize(m.walls.size());
  std::vector<int>& cand = ws.row_count;  // reused as scratch
  for (std::size_t w = 0; w < m.walls.size(); ++w) {
    const PlaneWall& pw = m.walls[w];
    cand.clear();
    for (int i = 0; i < n; ++i) {
      const double d = pw.normal.dot(s.x.col(i)) - pw.offset;
      if (d < s.radius[i] + m.skin) cand.push_back(i);  // NaN compares false: excluded
    }
    rebuild_surface(s.walls[w], ws.next_surface, with_roll, with_creep, cand);
  }

  // --- foundation ---
  cand.clear();
  if (m.foundation.enabled) {
    for (int i = 0; i < n; ++i) {
      Vec3 nrm;
      const double d = foundation_distance(m.foundation, s.foundation.z, s.x.col(i), nrm);
      if (d < s.radius[i] + m.skin) cand.push_back(i);
    }
  }
  rebuild_surface(s.foundation_contacts, ws.next_surface, with_roll, with_creep, cand);
  s.foundation.z_at_build = s.foundation.z;

  s.x_at_build = s.x;
  s.lists_valid = true;
  ++s.neighbor_builds;

  sync_workspace(s, ws);
}

}  // namespace demlab::dem
