// Rows have only about two contacts each (2.2 per grain on the settled bed), so the lanes are filled
// across consecutive rows: a block's near pairs wait in a buffer in list order, and each contact's sums
// are applied in that order.
#include "core/pair_rows_lanes.hpp"

#include <algorithm>
#include <type_traits>

#include "core/body_forces.hpp"
#include "core/contact/hertz_mindlin_lanes.hpp"
#include "core/grain_records.hpp"
#include "core/lane_io.hpp"
#include "core/row_screen.hpp"

namespace demlab::dem {

namespace {

using Tally = WarningTally;

// The steps of lanes_law, inlined into it so that the lanes' vectors stay in registers between them
// instead of passing through memory.
#define DEMLAB_LANES_STEP [[gnu::always_inline]] inline

// Near pairs of consecutive rows waiting for the lanes, in list order.
struct NearPairs {
  static constexpr int kCapacity = 2 * kScreenChunk;
  int k[kCapacity];       // list position of the pair
  int i[kCapacity];       // its row
  double r2[kCapacity];   // its squared distance
  int n = 0;
};

// The i-side sums of a block's rows, in registers' layout: body forces, then each contact in list order
// (one vector addition each for force and torque; the fourth value is padding).
struct RowSums {
  int i0 = 0;
  LaneD f[kRowBlock], t[kRowBlock];
};

// The contacts in the lanes: row i, neighbour j and list position k of each; lanes from n on are spare
// and repeat lane 0's contact (their results are unused).
struct LaneSlots {
  int i[kLanes], j[kLanes], k[kLanes];
  int q[kLanes];  // position in the buffer
  int n;
};

DEMLAB_LANES_STEP
LaneSlots lane_slots(const NearPairs& b, const int* col, int q0) {
  LaneSlots x;
  x.n = std::min(kLanes, b.n - q0);
  for (int l = 0; l < kLanes; ++l) {
    x.q[l] = q0 + (l < x.n ? l : 0);
    x.k[l] = b.k[x.q[l]];
    x.i[l] = b.i[x.q[l]];
    x.j[l] = col[x.k[l]];
  }
  return x;
}

// The material pairs' parameters, broadcast when the four lanes share one (the common case: every i of
// the same material, every j too; mat_i, mat_j are the records' material bytes, gather_grains).
template <bool kCdt>
DEMLAB_LANES_STEP
void lane_params(const Model& m, const GrainKin* kin, const LaneSlots& x, LaneMask mat_i, LaneMask mat_j,
                 LaneContacts& c) {
  if (lanes_alike(mat_i) && lanes_alike(mat_j)) {
    const PairParams* p = &m.materials.pair(kin[x.i[0]].material, kin[x.j[0]].material);
    c.y_eff = lanes_all(p->y_eff);
    c.g_eff = lanes_all(p->g_eff);
    c.beta = lanes_all(p->beta);
    c.mu = lanes_all(p->friction);
    c.ratio_t = lanes_all(p->damping_ratio_t);
    if constexpr (kCdt) c.mu_r = lanes_all(p->rolling);
    return;
  }
  const PairParams* pp[kLanes];
  for (int l = 0; l < kLanes; ++l) pp[l] = &m.materials.pair(kin[x.i[l]].material, kin[x.j[l]].material);
  if (pp[0] == pp[1] && pp[0] == pp[2] && pp[0] == pp[3]) {
    c.y_eff = lanes_all(pp[0]->y_eff);
    c.g_eff = lanes_all(pp[0]->g_eff);
    c.beta = lanes_all(pp[0]->beta);
    c.mu = lanes_all(pp[0]->friction);
    c.ratio_t = lanes_all(pp[0]->damping_ratio_t);
    if constexpr (kCdt) c.mu_r = lanes_all(pp[0]->rolling);
    return;
  }
  c.y_eff = lanes_of([&](int l) { return pp[l]->y_eff; });
  c.g_eff = lanes_of([&](int l) { return pp[l]->g_eff; });
  c.beta = lanes_of([&](int l) { return pp[l]->beta; });
  c.mu = lanes_of([&](int l) { return pp[l]->friction; });
  c.ratio_t = lanes_of([&](int l) { return pp[l]->damping_ratio_t; });
  if constexpr (kCdt) c.mu_r = lanes_of([&](int l) { return pp[l]->rolling; });
}

// The lanes' inputs: both grains' records, the distance from the screen, the pair's history.
template <bool kCdt>
DEMLAB_LANES_STEP
void gather_lanes(const Model& m, const State& s, const Workspace& ws, const NearPairs& b, const LaneSlots& x,
                  LaneGrain& g, LaneContacts& c) {
  const GrainPos* pos = ws.grains.pos.data();
  const GrainKin* kin = ws.grains.kin.data();
  const double* shear = s.pairs.shear.data();
  LaneD xi, yi, zi, xj, yj, zj;
  LaneMask mat_i, mat_j;
  gather_grains(pos, kin, x.i, xi, yi, zi, g.r, g.vx, g.vy, g.vz, g.m, g.wx, g.wy, g.wz, mat_i);
  gather_grains(pos, kin, x.j, xj, yj, zj, c.rj, c.vjx, c.vjy, c.vjz, c.mj, c.wjx, c.wjy, c.wjz, mat_j);
  c.dx = xi - xj;
  c.dy = yi - yj;
  c.dz = zi - zj;
  c.r = lane_sqrt(lanes_of([&](int l) { return b.r2[x.q[l]]; }));
  lane_params<kCdt>(m, kin, x, mat_i, mat_j, c);
  c.xix = lanes_of([&](int l) { return shear[3 * x.k[l]]; });
  c.xiy = lanes_of([&](int l) { return shear[3 * x.k[l] + 1]; });
  c.xiz = lanes_of([&](int l) { return shear[3 * x.k[l] + 2]; });
}

// The overlap warnings of the lanes' contacts, in list order (WarningTally::overlap_over on the smaller
// radius). The tally's largest ratio only grows, so a lane that passes neither test against its value
// before the lanes cannot pass them in the loop either: the lanes are visited only when one passes.
DEMLAB_LANES_STEP
void tally_lanes(const Model& m, const State& s, const LaneSlots& x, const LaneGrain& g, const LaneContacts& c,
                 const LaneResult& o, Tally& tally) {
  const LaneD rmin = lane_select(c.rj < g.r, c.rj, g.r);  // std::min(r_i, r_j)
  const LaneMask pass = (o.delta > tally.max_ratio * rmin) | (o.delta > m.overlap_warn_fraction * rmin);
  if (!lane_any(pass)) return;
  for (int l = 0; l < x.n; ++l)
    if (tally.overlap_over(o.delta[l], std::min(g.r[l], c.rj[l]), m.overlap_warn_fraction))
      tally.overlap_count(std::min(s.id[x.i[l]], s.id[x.j[l]]));
}

// Each contact's results in list order: its row's sums, j's column slot (force on j, then torque on j)
// and the pair's history.
DEMLAB_LANES_STEP
void write_back(State& s, Workspace& ws, const LaneSlots& x, const LaneResult& o, RowSums& rows) {
  const int* cpos = ws.col_pos.data();
  double* shear = s.pairs.shear.data();
  const LaneD zero{};
  LaneD fi[kLanes], ti[kLanes], slot_a[kLanes], slot_b[kLanes], xi[kLanes];
  transpose(o.fx, o.fy, o.fz, zero, fi);
  transpose(o.tix, o.tiy, o.tiz, zero, ti);
  transpose(-o.fx, -o.fy, -o.fz, o.tjx, slot_a);
  transpose(o.tjy, o.tjz, zero, zero, slot_b);
  transpose(o.xix, o.xiy, o.xiz, zero, xi);
  for (int l = 0; l < x.n; ++l) {
    const int r = x.i[l] - rows.i0;
    rows.f[r] += fi[l];
    rows.t[r] += ti[l];
    double* slot = ws.col_ft.data() + 6 * static_cast<std::size_t>(cpos[x.k[l]]);
    store4(slot, slot_a[l]);
    store2(slot + 4, slot_b[l]);
    store3(shear + 3 * x.k[l], xi[l]);
  }
}

// The law on the buffered pairs, four at a time; empties the buffer.
template <bool kCdt>
void lanes_law(const Model& m, State& s, Workspace& ws, const LawOptions& opt, NearPairs& b, RowSums& rows,
               Tally& tally) {
  const double dt = opt.shear_update ? m.dt : 0.0;
  for (int q0 = 0; q0 < b.n; q0 += kLanes) {
    const LaneSlots x = lane_slots(b, s.pairs.col.data(), q0);
    LaneGrain g;
    LaneContacts c;
    gather_lanes<kCdt>(m, s, ws, b, x, g, c);
    const LaneResult o = hertz_mindlin_lanes<kCdt>(g, c, dt, opt.limit_force);
    tally_lanes(m, s, x, g, c, o, tally);
    write_back(s, ws, x, o, rows);
  }
  b.n = 0;
}

#undef DEMLAB_LANES_STEP

}  // namespace

template <class Law>
void pair_rows_lanes(const Model& m, State& s, Workspace& ws, const LawOptions& opt, int i0, int i1, Tally& tally) {
  static_assert(kHasLanes<Law>);
  constexpr bool kCdt = std::is_same_v<Law, LiggghtsHertzMindlinCdt>;
  // the arrays' addresses and the grain's record in locals: the touch flags' byte stores may alias
  // anything, so values read through the state would be reloaded after each of them
  const GrainPos* pos = ws.grains.pos.data();
  const int* col = s.pairs.col.data();
  const int* cpos = ws.col_pos.data();
  const int* row = s.pairs.row.data();
  unsigned char* touch = ws.col_touch.data();
  const double* ext = s.external_force.data();
  const double* mass = s.mass.data();
  const V3 g(m.gravity);
  NearPairs b;
  RowSums rows;
  rows.i0 = i0;
  for (int i = i0; i < i1; ++i) {
    const V3 fi = weight_and_load(ext + 3 * i, mass[i], g);  // body_forces<false>
    rows.f[i - i0] = LaneD{fi.x, fi.y, fi.z, 0.0};
    rows.t[i - i0] = LaneD{};
    const GrainPos pi = pos[i];
    const int kend = row[i + 1];
    for (int k0 = row[i]; k0 < kend; k0 += kScreenChunk) {
      if (b.n + kScreenChunk > NearPairs::kCapacity) lanes_law<kCdt>(m, s, ws, opt, b, rows, tally);
      // the row of every entry the chunk may keep: a fixed-size fill, no branch on the count
      std::fill_n(b.i + b.n, kScreenChunk, i);
      b.n += screen_pairs<false>(pos, col, cpos, touch, pi, 0.0, k0, std::min(k0 + kScreenChunk, kend), b.k + b.n,
                                 b.r2 + b.n);
    }
  }
  lanes_law<kCdt>(m, s, ws, opt, b, rows, tally);
  for (int i = i0; i < i1; ++i) {
    store3(s.force.data() + 3 * i, rows.f[i - i0]);
    store3(s.torque.data() + 3 * i, rows.t[i - i0]);
  }
}

template void pair_rows_lanes<LiggghtsHertzMindlin>(const Model&, State&, Workspace&, const LawOptions&, int, int,
                                                     Tally&);
template void pair_rows_lanes<LiggghtsHertzMindlinCdt>(const Model&, State&, Workspace&, const LawOptions&, int,
                                                        int, Tally&);

}  // namespace demlab::dem
