#include "core/checkpoint.hpp"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "core/physics.hpp"
#include "util/errors.hpp"

namespace demlab::dem {

namespace {

constexpr char kMagic[8] = {'D', 'E', 'M', 'L', 'A', 'B', 'C', 'K'};
constexpr std::uint32_t kVersion = 2;  // 2: creep history, effects in the fingerprint

struct Fnv {
  std::uint64_t h = 1469598103934665603ULL;
  void add(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ULL;
    }
  }
  template <class T>
  void pod(const T& v) { add(&v, sizeof v); }
};

class Writer {
 public:
  template <class T>
  void pod(const T& v) { raw(&v, sizeof v); }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const char*>(p);
    buf_.insert(buf_.end(), b, b + n);
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    raw(v.data(), v.size() * sizeof(T));
  }
  void mat(const Eigen::Matrix3Xd& m) {
    pod(static_cast<std::uint64_t>(m.cols()));
    raw(m.data(), m.size() * sizeof(double));
  }
  void evec(const Eigen::VectorXd& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    raw(v.data(), v.size() * sizeof(double));
  }
  std::vector<char>& buffer() { return buf_; }

 private:
  std::vector<char> buf_;
};

class Reader {
 public:
  Reader(const std::vector<char>& b, std::string path) : buf_(b), path_(std::move(path)) {}
  void raw(void* p, std::size_t n) {
    if (pos_ + n > buf_.size()) throw InputError(path_ + ": checkpoint is truncated");
    std::memcpy(p, buf_.data() + pos_, n);
    pos_ += n;
  }
  template <class T>
  T pod() {
    T v;
    raw(&v, sizeof v);
    return v;
  }
  std::uint64_t count(std::uint64_t limit) {
    const auto n = pod<std::uint64_t>();
    if (n > limit) throw InputError(path_ + ": checkpoint is corrupted (array size " + std::to_string(n) + ")");
    return n;
  }
  template <class T>
  void vec(std::vector<T>& v) {
    v.resize(count((buf_.size() - pos_) / sizeof(T)));
    raw(v.data(), v.size() * sizeof(T));
  }
  void mat(Eigen::Matrix3Xd& m, int n) {
    const auto c = count((buf_.size() - pos_) / (3 * sizeof(double)));
    if (static_cast<int>(c) != n) throw InputError(path_ + ": checkpoint is corrupted (matrix size)");
    m.resize(3, n);
    raw(m.data(), m.size() * sizeof(double));
  }
  void evec(Eigen::VectorXd& v, int n) {
    const auto c = count((buf_.size() - pos_) / sizeof(double));
    if (static_cast<int>(c) != n) throw InputError(path_ + ": checkpoint is corrupted (vector size)");
    v.resize(n);
    raw(v.data(), v.size() * sizeof(double));
  }
  std::size_t pos() const { return pos_; }

 private:
  const std::vector<char>& buf_;
  std::string path_;
  std::size_t pos_ = 0;
};

void write_surface(Writer& w, const SurfaceList& l) {
  w.vec(l.idx);
  w.vec(l.shear);
  w.vec(l.roll);
  w.vec(l.creep);
}
void read_surface(Reader& r, SurfaceList& l) {
  r.vec(l.idx);
  r.vec(l.shear);
  r.vec(l.roll);
  r.vec(l.creep);
}

}  // namespace

std::uint64_t model_fingerprint(const Model& m) {
  Fnv f;
  // a checkpoint of another physics version does not continue the same model
  f.pod(kPhysicsVersion);
  f.pod(m.dt);
  f.pod(m.skin);
  f.pod(static_cast<int>(m.rolling));
  f.pod(m.law.limit_force);
  f.pod(m.gravity.x());
  f.pod(m.gravity.y());
  f.pod(m.gravity.z());
  f.pod(m.effects.fluid_density);
  f.pod(m.effects.fluid_viscosity);
  // the lubrication gaps count only with drag on; without, their former defaults stand in for them, so
  // that the fingerprint of a dry model, and its checkpoints, are those from before the defaults changed
  // (the minimum gap 1e-5 m before 4e-5)
  // the same for the maximum gap, whose former default was 0
  const double min_gap = m.effects.drag() ? m.effects.lubrication_min_gap : 1e-5;
  f.pod(min_gap);
  f.pod(m.effects.drag() ? m.effects.lubrication_max_gap : 0.0);
  f.pod(m.effects.cohesion_energy_density);
  f.pod(m.effects.creep_fraction);
  f.pod(m.effects.creep_time);
  for (int a = 0; a < m.materials.size(); ++a) {
    const Material& mat = m.materials.material(a);
    f.pod(mat.youngs);
    f.pod(mat.poisson);
    f.pod(mat.density);
    for (int b = 0; b < m.materials.size(); ++b) {
      const PairParams& p = m.materials.pair(a, b);
      f.pod(p.friction);
      f.pod(p.restitution);
      f.pod(p.rolling);
    }
  }
  for (const auto& w : m.walls) {
    f.add(w.normal.data(), 3 * sizeof(double));
    f.pod(w.offset);
    f.pod(w.material);
  }
  const FoundationSpec& fd = m.foundation;
  f.pod(fd.enabled);
  if (fd.enabled) {
    f.pod(fd.x_center);
    f.pod(fd.width);
    f.pod(fd.y_min);
    f.pod(fd.y_max);
    f.pod(fd.height);
    f.pod(fd.material);
    f.pod(fd.mass);
    f.pod(static_cast<int>(fd.control));
    f.pod(fd.servo_gain);
    f.pod(fd.servo_vmax);
  }
  return f.h;
}

std::uint64_t state_hash(const State& s) {
  Fnv f;
  f.add(s.x.data(), s.x.size() * sizeof(double));
  f.add(s.v.data(), s.v.size() * sizeof(double));
  f.add(s.omega.data(), s.omega.size() * sizeof(double));
  f.pod(s.foundation.z);
  f.pod(s.foundation.vz);
  return f.h;
}

void write_checkpoint(const Model& m, const State& s, const std::string& path) {
  Writer w;
  w.raw(kMagic, sizeof kMagic);
  w.pod(kVersion);
  w.pod(model_fingerprint(m));
  w.pod(s.n);
  w.pod(s.step);
  w.pod(s.time);
  w.pod(s.neighbor_builds);
  w.pod(static_cast<std::uint8_t>(s.lists_valid));
  w.mat(s.x);
  w.mat(s.v);
  w.mat(s.omega);
  w.mat(s.force);
  w.mat(s.torque);
  w.mat(s.external_force);
  w.evec(s.radius);
  w.evec(s.mass);
  w.vec(s.material);
  w.vec(s.id);
  w.mat(s.x_at_build);
  w.vec(s.pairs.row);
  w.vec(s.pairs.col);
  w.vec(s.pairs.shear);
  w.vec(s.pairs.roll);
  w.vec(s.pairs.creep);
  w.pod(static_cast<std::uint64_t>(s.walls.size()));
  for (const auto& l : s.walls) write_surface(w, l);
  write_surface(w, s.foundation_contacts);
  w.pod(s.foundation);
  w.pod(s.warnings);
  Fnv f;
  f.add(w.buffer().data(), w.buffer().size());
  w.pod(f.h);

  const std::string tmp = path + ".tmp";
  std::FILE* fp = std::fopen(tmp.c_str(), "wb");
  if (!fp) throw InputError(path + ": cannot write checkpoint");
  const bool ok = std::fwrite(w.buffer().data(), 1, w.buffer().size(), fp) == w.buffer().size();
  if (std::fclose(fp) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw InputError(path + ": writing the checkpoint failed (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw InputError(path + ": cannot rename checkpoint into place");
}

void read_checkpoint(const Model& m, State& s, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open checkpoint");
  const std::vector<char> buf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (buf.size() < sizeof kMagic + 8 || std::memcmp(buf.data(), kMagic, sizeof kMagic) != 0)
    throw InputError(path + ": not a demlab checkpoint");
  {
    Fnv f;
    f.add(buf.data(), buf.size() - 8);
    std::uint64_t stored;
    std::memcpy(&stored, buf.data() + buf.size() - 8, 8);
    if (stored != f.h) throw InputError(path + ": checkpoint checksum mismatch (truncated or corrupted)");
  }
  Reader r(buf, path);
  char magic[8];
  r.raw(magic, 8);
  const auto version = r.pod<std::uint32_t>();
  if (version != kVersion)
    throw InputError(path + ": checkpoint format version " + std::to_string(version) + ", this demlab reads " +
                     std::to_string(kVersion));
  const auto fp = r.pod<std::uint64_t>();
  if (fp != model_fingerprint(m))
    throw InputError(path + ": checkpoint was written for a different model (scenario parameters differ)");
  State t;
  t.n = r.pod<int>();
  t.step = r.pod<std::int64_t>();
  t.time = r.pod<double>();
  t.neighbor_builds = r.pod<std::int64_t>();
  t.lists_valid = r.pod<std::uint8_t>() != 0;
  r.mat(t.x, t.n);
  r.mat(t.v, t.n);
  r.mat(t.omega, t.n);
  r.mat(t.force, t.n);
  r.mat(t.torque, t.n);
  r.mat(t.external_force, t.n);
  r.evec(t.radius, t.n);
  r.evec(t.mass, t.n);
  r.vec(t.material);
  r.vec(t.id);
  r.mat(t.x_at_build, t.n);
  r.vec(t.pairs.row);
  r.vec(t.pairs.col);
  r.vec(t.pairs.shear);
  r.vec(t.pairs.roll);
  r.vec(t.pairs.creep);
  const auto nw = r.count(1024);
  t.walls.resize(nw);
  for (auto& l : t.walls) read_surface(r, l);
  read_surface(r, t.foundation_contacts);
  t.foundation = r.pod<FoundationState>();
  t.warnings = r.pod<Warnings>();
  if (static_cast<int>(t.material.size()) != t.n || static_cast<int>(t.id.size()) != t.n ||
      static_cast<int>(t.pairs.row.size()) != t.n + 1 || nw != m.walls.size())
    throw InputError(path + ": checkpoint is inconsistent with itself or with the model's walls");
  for (int mat : t.material)
    if (mat < 0 || mat >= m.materials.size()) throw InputError(path + ": checkpoint names an unknown material");
  for (int c : t.pairs.col)
    if (c < 0 || c >= t.n) throw InputError(path + ": checkpoint is corrupted (pair index)");
  t.inv_mass.resize(t.n);
  t.inv_inertia.resize(t.n);
  update_derived(t);
  s = std::move(t);
}

}  // namespace demlab::dem
