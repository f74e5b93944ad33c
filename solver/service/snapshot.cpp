#include "service/snapshot.hpp"

#include <cmath>

#include "core/contact/contact_law.hpp"
#include "core/neighbor/neighbor.hpp"

namespace demlab::solver {

namespace {

struct Contact {
  int i, j;
  dem::V3 force, point;
  double overlap, fn;
};

template <class Law>
void surface_contacts(const dem::Model& m, const dem::State& s, std::vector<Contact>& out) {
  dem::LawOptions opt = m.law;
  opt.shear_update = false;  // read the history, do not advance it
  double sh[3], rh[3];
  for (std::size_t w = 0; w < m.walls.size() && w < s.walls.size(); ++w) {
    const dem::PlaneWall& pw = m.walls[w];
    const dem::SurfaceList& list = s.walls[w];
    for (int e = 0; e < list.size(); ++e) {
      const int i = list.idx[e];
      const double ri = s.radius[i];
      const dem::V3 x(s.x(0, i), s.x(1, i), s.x(2, i));
      const double dist = dem::V3(pw.normal).dot(x) - pw.offset;
      if (!(dist < ri)) continue;
      for (int c = 0; c < 3; ++c) {
        sh[c] = list.shear[3 * e + c];
        rh[c] = list.roll.empty() ? 0.0 : list.roll[3 * e + c];
      }
      const dem::PairGeometry geo = dem::sphere_wall_geometry(pw.normal, dist, ri, s.mass[i],
                                                              dem::V3(s.v(0, i), s.v(1, i), s.v(2, i)),
                                                              dem::V3(s.omega(0, i), s.omega(1, i), s.omega(2, i)), dem::V3::Zero());
      const dem::ContactForce cf = Law::evaluate(m.materials.pair(s.material[i], pw.material), geo, dem::ContactHistory{sh, rh}, m.dt, opt);
      const dem::V3 n(pw.normal);
      out.push_back({i, -1 - static_cast<int>(w), cf.force, x - n * dist, ri - dist, std::fabs(cf.fn)});
    }
  }
}

}  // namespace

void build_snapshot(const dem::Model& m, const dem::State& s, const dem::Workspace& ws, const FrameInfo& info,
                    bus::pb::ParticleFrame& f, std::vector<bus::pb::ContactChunk>& chunks) {
  const int n = s.n;
  f.Clear();
  f.set_frame_id(info.frame_id);
  f.set_load_index(info.load_index);
  f.set_load_kpa(info.load_kPa);
  f.set_tag(info.tag);
  f.set_n(n);
  f.set_foundation_z_m(m.foundation.enabled ? s.foundation.z : 0.0);
  f.set_foundation_x_center_m(m.foundation.x_center);
  f.set_foundation_width_m(m.foundation.width);
  f.set_settlement_m(info.settlement_m);
  f.set_box_width_m(info.box_width);
  f.set_box_thickness_m(info.box_thickness);
  for (const auto& name : info.material_names) f.add_material_names(name);
  f.mutable_id()->Add(s.id.begin(), s.id.end());
  f.mutable_material()->Add(s.material.begin(), s.material.end());
  f.mutable_radius()->Add(s.radius.data(), s.radius.data() + n);
  f.mutable_position()->Add(s.x.data(), s.x.data() + 3 * n);
  f.mutable_velocity()->Add(s.v.data(), s.v.data() + 3 * n);
  const std::vector<double>* ref = info.reference_position;
  if (ref && static_cast<int>(ref->size()) == 3 * n) {
    auto* d = f.mutable_displacement();
    d->Reserve(3 * n);
    for (int k = 0; k < 3 * n; ++k) d->Add(s.x.data()[k] - (*ref)[k]);
  }

  // grain-grain contacts of the last evaluation: the j-side slot holds the force on j
  std::vector<Contact> all;
  all.reserve(s.pairs.size() / 2 + 1024);
  if (s.lists_valid && ws.col_pos.size() == s.pairs.col.size()) {
    for (int i = 0; i < n; ++i)
      for (int k = s.pairs.row[i]; k < s.pairs.row[i + 1]; ++k) {
        const int c = ws.col_pos[k];
        if (!ws.col_touch[c]) continue;
        const int j = s.pairs.col[k];
        const double* slot = ws.col_ft.data() + 6 * static_cast<std::size_t>(c);
        const dem::V3 fi(-slot[0], -slot[1], -slot[2]);
        const dem::V3 xi(s.x(0, i), s.x(1, i), s.x(2, i)), xj(s.x(0, j), s.x(1, j), s.x(2, j));
        const dem::V3 d = xi - xj;
        const double r = std::sqrt(d.dot(d));
        const dem::V3 nrm = r > 0 ? d * (1.0 / r) : dem::V3(0, 0, 1);
        const double overlap = s.radius[i] + s.radius[j] - r;
        const dem::V3 point = xi - nrm * (s.radius[i] - 0.5 * overlap);
        all.push_back({i, j, fi, point, overlap, std::fabs(fi.dot(nrm))});
      }
  }
  switch (m.rolling) {
    case dem::RollingModelKind::kNone: surface_contacts<dem::LiggghtsHertzMindlin>(m, s, all); break;
    case dem::RollingModelKind::kCdt: surface_contacts<dem::LiggghtsHertzMindlinCdt>(m, s, all); break;
    case dem::RollingModelKind::kEpsd2: surface_contacts<dem::HertzMindlinEpsd2>(m, s, all); break;
  }
  // foundation: the reaction stored per candidate in the last pass (force on the foundation)
  if (m.foundation.enabled) {
    for (int e = 0; e < s.foundation_contacts.size() && 3 * e + 2 < static_cast<int>(ws.foundation_force.size()); ++e) {
      const dem::V3 fo(ws.foundation_force[3 * e], ws.foundation_force[3 * e + 1], ws.foundation_force[3 * e + 2]);
      if (fo.dot(fo) == 0.0) continue;
      const int i = s.foundation_contacts.idx[e];
      dem::Vec3 nrm;
      const dem::Vec3 xi = s.x.col(i);
      const double dist = dem::foundation_distance(m.foundation, s.foundation.z, xi, nrm);
      const dem::Vec3 p = xi - nrm * dist;
      const dem::V3 fg = fo * -1.0;
      all.push_back({i, bus::kFoundationCode, fg, dem::V3(p.x(), p.y(), p.z()), s.radius[i] - dist,
                     std::fabs(fg.dot(dem::V3(nrm.x(), nrm.y(), nrm.z())))});
    }
  }
  const int total = static_cast<int>(all.size());
  const int count = std::max(1, (total + bus::kContactChunk - 1) / bus::kContactChunk);
  f.set_contacts_total(total);
  f.set_contact_chunks(static_cast<std::uint32_t>(count));
  chunks.assign(count, {});
  for (int q = 0; q < count; ++q) {
    bus::pb::ContactChunk& c = chunks[q];
    c.set_frame_id(info.frame_id);
    c.set_chunk_index(static_cast<std::uint32_t>(q));
    c.set_chunk_count(static_cast<std::uint32_t>(count));
    const int a = q * bus::kContactChunk, b = std::min(total, a + bus::kContactChunk);
    for (int k = a; k < b; ++k) {
      const Contact& t = all[k];
      c.add_i(t.i);
      c.add_j(t.j);
      c.add_force(t.force.x);
      c.add_force(t.force.y);
      c.add_force(t.force.z);
      c.add_point(t.point.x);
      c.add_point(t.point.y);
      c.add_point(t.point.z);
      c.add_overlap(t.overlap);
      c.add_normal_force(t.fn);
    }
  }
}

}  // namespace demlab::solver
