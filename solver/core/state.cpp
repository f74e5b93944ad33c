#include "core/state.hpp"

#include <cmath>
#include <numbers>

#include "util/errors.hpp"

namespace demlab::dem {

void resize_state(State& s, int n) {
  s.n = n;
  s.x.setZero(3, n);
  s.v.setZero(3, n);
  s.omega.setZero(3, n);
  s.force.setZero(3, n);
  s.torque.setZero(3, n);
  s.external_force.setZero(3, n);
  s.radius.setZero(n);
  s.mass.setZero(n);
  s.inv_mass.setZero(n);
  s.inv_inertia.setZero(n);
  s.material.assign(n, 0);
  s.id.assign(n, 0);
  s.x_at_build.setZero(3, n);
  s.pairs = PairList{};
  s.walls.clear();
  s.foundation_contacts = SurfaceList{};
  s.lists_valid = false;
}

void grow_state(State& s, int n) {
  DEMLAB_ASSERT(n >= s.n, "grow_state cannot shrink");
  const int old = s.n;
  auto grow3 = [&](Eigen::Matrix3Xd& a) {
    Eigen::Matrix3Xd b = Eigen::Matrix3Xd::Zero(3, n);
    b.leftCols(old) = a.leftCols(old);
    a.swap(b);
  };
  auto grow1 = [&](Eigen::VectorXd& a) {
    Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
    b.head(old) = a.head(old);
    a.swap(b);
  };
  grow3(s.x);
  grow3(s.v);
  grow3(s.omega);
  grow3(s.force);
  grow3(s.torque);
  grow3(s.external_force);
  grow3(s.x_at_build);
  grow1(s.radius);
  grow1(s.mass);
  grow1(s.inv_mass);
  grow1(s.inv_inertia);
  s.material.resize(n, 0);
  s.id.resize(n, 0);
  s.n = n;
  s.lists_valid = false;
}

void set_particle(const Model& m, State& s, int i, int id, int material, double radius, const Vec3& x) {
  DEMLAB_ASSERT(i >= 0 && i < s.n, "particle index out of range");
  DEMLAB_ASSERT(material >= 0 && material < m.materials.size(), "material id out of range");
  s.id[i] = id;
  s.material[i] = material;
  s.radius[i] = radius;
  s.x.col(i) = x;
  s.mass[i] = 4.0 / 3.0 * std::numbers::pi * radius * radius * radius * m.materials.material(material).density;
  s.lists_valid = false;
}

void update_derived(State& s) {
  for (int i = 0; i < s.n; ++i) {
    s.inv_mass[i] = s.mass[i] > 0 ? 1.0 / s.mass[i] : 0.0;
    const double inertia = 0.4 * s.mass[i] * s.radius[i] * s.radius[i];  // solid sphere
    s.inv_inertia[i] = inertia > 0 ? 1.0 / inertia : 0.0;
  }
}

}  // namespace demlab::dem
