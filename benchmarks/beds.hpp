// Shared by the benchmarks: the settled LIGGGHTS beds and the reference model (see bench.cpp).
#pragma once

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/packing.hpp"
#include "core/state.hpp"

namespace demlab::cli {

struct Bed {
  std::string dump;   // file name under the data folder
  int copies;         // replicas along x
  double width;       // W of one copy [m]
};

// The settled beds live in the repository (tests/data/liggghts/data, provenance in its README);
// DEMLAB_LIGGGHTS_DATA_DIR points a demlab binary built elsewhere at another copy of that folder.
inline std::string liggghts_data_dir() {
  if (const char* e = std::getenv("DEMLAB_LIGGGHTS_DATA_DIR")) return e;
#ifdef DEMLAB_SOURCE_DIR
  return std::string(DEMLAB_SOURCE_DIR) + "/tests/data/liggghts";
#else
  return "tests/data/liggghts";
#endif
}

inline Bed pick_bed(int n) {
  if (n <= 10000) return {"settled_3121.dump.gz", 1, 0.03375};
  if (n <= 60000) return {"settled_27746.dump.gz", 1, 0.30};
  return {"settled_27746.dump.gz", 4, 0.30};
}

// rolling: the grain pairs' rolling resistance (kNone in the reference; with kCdt or kEpsd2 the grains
// roll against mu_r = 0.1, the rolling candidates' value on the reduced box, and the walls without).
inline dem::Model bench_model(double W, double T, dem::RollingModelKind rolling = dem::RollingModelKind::kNone) {
  dem::Model m;
  const int pdms = m.materials.add({"pdms", 21.97e6, 0.495, 970.0});
  const int wall = m.materials.add({"wall", 2.1e11, 0.3, 2500.0});
  m.rolling = rolling;
  m.materials.set_pair(pdms, pdms, {0.59, 0.6, rolling == dem::RollingModelKind::kNone ? 0.0 : 0.1});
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

inline void make_bed(const dem::Model& m, dem::State& s, const Bed& bed) {
  dem::State one;
  const std::string path = liggghts_data_dir() + "/data/" + bed.dump;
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

inline long peak_rss_kb() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

}  // namespace demlab::cli
