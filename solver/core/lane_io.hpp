// Moving grains' records into SIMD lanes and the lanes' results back out (hertz_mindlin_lanes.hpp):
// four contacts at a time, one per lane. With AVX both ways are 4 x 4 transposes in registers, so a
// contact costs a few vector loads and stores instead of one scalar access per value.
#pragma once

#include <cstring>

#include "core/contact/hertz_mindlin_lanes.hpp"
#include "core/grain_records.hpp"

namespace demlab::dem {

// The four values f(0..3) as lanes (built in registers, not through memory).
template <class F>
inline LaneD lanes_of(F f) {
  return LaneD{f(0), f(1), f(2), f(3)};
}

// v in every lane
inline LaneD lanes_all(double v) { return LaneD{v, v, v, v}; }

// Four vectors a, b, c, d as their 4 x 4 transpose: o[l] = {a[l], b[l], c[l], d[l]} (with AVX eight
// shuffles in registers). Lanes to per-contact vectors and back are the same transpose.
inline void transpose(LaneD a, LaneD b, LaneD c, LaneD d, LaneD o[kLanes]) {
#if defined(__AVX__)
  const __m256d p0 = reinterpret_cast<__m256d>(a), p1 = reinterpret_cast<__m256d>(b);
  const __m256d p2 = reinterpret_cast<__m256d>(c), p3 = reinterpret_cast<__m256d>(d);
  const __m256d t0 = _mm256_unpacklo_pd(p0, p1);  // a0 b0 a2 b2
  const __m256d t1 = _mm256_unpackhi_pd(p0, p1);  // a1 b1 a3 b3
  const __m256d t2 = _mm256_unpacklo_pd(p2, p3);  // c0 d0 c2 d2
  const __m256d t3 = _mm256_unpackhi_pd(p2, p3);  // c1 d1 c3 d3
  o[0] = reinterpret_cast<LaneD>(_mm256_permute2f128_pd(t0, t2, 0x20));
  o[1] = reinterpret_cast<LaneD>(_mm256_permute2f128_pd(t1, t3, 0x20));
  o[2] = reinterpret_cast<LaneD>(_mm256_permute2f128_pd(t0, t2, 0x31));
  o[3] = reinterpret_cast<LaneD>(_mm256_permute2f128_pd(t1, t3, 0x31));
#else
  for (int l = 0; l < kLanes; ++l) o[l] = LaneD{a[l], b[l], c[l], d[l]};
#endif
}

// The four doubles at p (32-byte aligned; a record's last eight bytes need not hold a double:
// GrainKin's material id).
inline LaneD load4(const double* p) {
#if defined(__AVX__)
  return reinterpret_cast<LaneD>(_mm256_load_pd(p));
#else
  LaneD v;
  std::memcpy(&v, p, sizeof v);
  return v;
#endif
}

// Four 32-byte records a, b, c, d of four doubles each as lanes o0..o3 (o0 = {a[0], b[0], c[0], d[0]}, ...).
inline void transpose4(const double* a, const double* b, const double* c, const double* d, LaneD& o0, LaneD& o1,
                       LaneD& o2, LaneD& o3) {
  LaneD o[kLanes];
  transpose(load4(a), load4(b), load4(c), load4(d), o);
  o0 = o[0];
  o1 = o[1];
  o2 = o[2];
  o3 = o[3];
}

// The first two values of v to p[0], p[1]; the first three to p[0..2] (unaligned).
inline void store2(double* p, LaneD v) {
#if defined(__AVX__)
  _mm_storeu_pd(p, _mm256_castpd256_pd128(reinterpret_cast<__m256d>(v)));
#else
  p[0] = v[0];
  p[1] = v[1];
#endif
}
inline void store3(double* p, LaneD v) {
#if defined(__AVX__)
  const __m256d w = reinterpret_cast<__m256d>(v);
  _mm_storeu_pd(p, _mm256_castpd256_pd128(w));
  _mm_store_sd(p + 2, _mm256_extractf128_pd(w, 1));
#else
  p[0] = v[0];
  p[1] = v[1];
  p[2] = v[2];
#endif
}
// all four values of v to p[0..3] (unaligned)
inline void store4(double* p, LaneD v) {
#if defined(__AVX__)
  _mm256_storeu_pd(p, reinterpret_cast<__m256d>(v));
#else
  for (int q = 0; q < kLanes; ++q) p[q] = v[q];
#endif
}

// The mask's lanes as bits: bit l set where lane l is all ones.
inline int lane_bits(LaneMask mask) {
#if defined(__AVX__)
  return _mm256_movemask_pd(reinterpret_cast<__m256d>(mask));
#else
  int b = 0;
  for (int l = 0; l < kLanes; ++l) b |= (mask[l] != 0) << l;
  return b;
#endif
}

// Whether any lane of the mask is set.
inline bool lane_any(LaneMask mask) { return lane_bits(mask) != 0; }

// Grains g[0..3]'s records as lanes: position, radius, velocity, mass and angular velocity, and the
// eight bytes holding each one's material id and padding (GrainKin), as integer lanes.
inline void gather_grains(const GrainPos* pos, const GrainKin* kin, const int* g, LaneD& x, LaneD& y, LaneD& z,
                          LaneD& r, LaneD& vx, LaneD& vy, LaneD& vz, LaneD& m, LaneD& wx, LaneD& wy, LaneD& wz,
                          LaneMask& material) {
  transpose4(&pos[g[0]].x, &pos[g[1]].x, &pos[g[2]].x, &pos[g[3]].x, x, y, z, r);
  transpose4(&kin[g[0]].vx, &kin[g[1]].vx, &kin[g[2]].vx, &kin[g[3]].vx, vx, vy, vz, m);
  LaneD material_bits;  // not a number
  transpose4(&kin[g[0]].wx, &kin[g[1]].wx, &kin[g[2]].wx, &kin[g[3]].wx, wx, wy, wz, material_bits);
  material = reinterpret_cast<LaneMask>(material_bits);
}

// Whether the four lanes hold the same value.
inline bool lanes_alike(LaneMask v) { return lane_bits(v == LaneMask{v[0], v[0], v[0], v[0]}) == (1 << kLanes) - 1; }

}  // namespace demlab::dem
