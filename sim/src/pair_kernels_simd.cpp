// SIMD variants of the Hooke pair loop (pair_kernel_simd.inc) for AVX-512 and AVX2, chosen at run time, so that
// the default x86-64-v2 build runs everywhere. Only the functions defined inside the target regions below use
// the wider instructions; everything included above them is compiled for the baseline.
#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "pair_kernels.hpp"

// Several of GCC 12's own AVX-512 intrinsics (_mm512_sqrt_pd, _mm512_insertf64x4, _mm512_shuffle_f64x2, …) start
// from _mm512_undefined_pd() and trip -W(maybe-)uninitialized when inlined (GCC bug 105593).
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace dem::pairs {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "the kernels read Vec3 arrays as doubles");

#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq,avx512vl")
namespace avx512 {
namespace {
constexpr int kW = 8;  // one zmm register
using vd = double __attribute__((vector_size(64)));
using vl = std::int64_t __attribute__((vector_size(64)));  // lane masks of vd comparisons: 0 or −1
using vu = std::uint32_t __attribute__((vector_size(32)));
using vi = std::int32_t __attribute__((vector_size(32)));
inline vd vsqrt(vd x) { return reinterpret_cast<vd>(_mm512_sqrt_pd(reinterpret_cast<__m512d>(x))); }
// x, y, z of the Vec3 at doubles base + slot3[l], l = 0 … 7: eight 32-byte loads (masked to x, y, z, so the
// last grain's load stays inside its array) and six permutes; faster here than three vgatherdpd.
inline void gather_xyz(const double* base, const std::int32_t* slot3, vd& x, vd& y, vd& z) {
  __m512d q[4];  // q[m] = (x, y, z, 0) of lanes 2m and 2m + 1
  for (int m = 0; m < 4; ++m) {
    const __m256d lo = _mm256_maskz_loadu_pd(0x7, base + slot3[2 * m]);
    const __m256d hi = _mm256_maskz_loadu_pd(0x7, base + slot3[2 * m + 1]);
    q[m] = _mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1);
  }
  const __m512i ixy = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13), iz = _mm512_setr_epi64(2, 6, 10, 14, 2, 6, 10, 14);
  const __m512d xy03 = _mm512_permutex2var_pd(q[0], ixy, q[1]);  // x0 … x3, y0 … y3
  const __m512d xy47 = _mm512_permutex2var_pd(q[2], ixy, q[3]);
  const __m512d z03 = _mm512_permutex2var_pd(q[0], iz, q[1]);
  const __m512d z47 = _mm512_permutex2var_pd(q[2], iz, q[3]);
  x = reinterpret_cast<vd>(_mm512_shuffle_f64x2(xy03, xy47, 0x44));
  y = reinterpret_cast<vd>(_mm512_shuffle_f64x2(xy03, xy47, 0xee));
  z = reinterpret_cast<vd>(_mm512_shuffle_f64x2(z03, z47, 0x44));
}
inline bool any(vi m) { return _mm256_movemask_epi8(reinterpret_cast<__m256i>(m)) != 0; }
inline bool any(vl m) { return _mm512_movepi64_mask(reinterpret_cast<__m512i>(m)) != 0; }
inline bool all(vl m) { return _mm512_movepi64_mask(reinterpret_cast<__m512i>(m)) == 0xff; }
// The lanes of four vectors as 4-tuples: u[l] = (c[0][l], …, c[3][l] | c[0][l + 4], …, c[3][l + 4]), l < 4.
inline void tuples4(const __m512d* c, __m512d (&u)[4]) {
  const __m512d t0 = _mm512_unpacklo_pd(c[0], c[1]), t1 = _mm512_unpackhi_pd(c[0], c[1]);  // lanes 0, 2, 4, 6
  const __m512d t2 = _mm512_unpacklo_pd(c[2], c[3]), t3 = _mm512_unpackhi_pd(c[2], c[3]);  // and 1, 3, 5, 7
  const __m512i even = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13), odd = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  u[0] = _mm512_permutex2var_pd(t0, even, t2);
  u[1] = _mm512_permutex2var_pd(t1, even, t3);
  u[2] = _mm512_permutex2var_pd(t0, odd, t2);
  u[3] = _mm512_permutex2var_pd(t1, odd, t3);
}
// Lane l of the C vectors c goes to the C doubles at base + at(l): an 8 × 8 transpose of c[0 … 7] (zero vectors
// beyond C), masked stores of each lane's first min(C, 8) doubles, then for C = 12 the 4-tuples of c[8 … 11].
// Records (PairForce; C = 3, 6 or 12) and Δs_t (C = 3); at(l) = C·l for consecutive ones.
template <int C, class At>
inline void store_lanes(double* base, const vd (&c)[C], At at) {
  static_assert(C == 3 || C == 6 || C == 12);
  constexpr __mmask8 mask = C >= 8 ? 0xff : static_cast<__mmask8>((1u << C) - 1);
  __m512d in[8], lo[4], hi[4];
  for (int q = 0; q < 8; ++q) in[q] = q < C ? reinterpret_cast<__m512d>(c[q]) : _mm512_setzero_pd();
  tuples4(in, lo);
  tuples4(in + 4, hi);
  for (int l = 0; l < 4; ++l) {
    const __m512d row = _mm512_shuffle_f64x2(lo[l], hi[l], 0x44), row4 = _mm512_shuffle_f64x2(lo[l], hi[l], 0xee);
    _mm512_mask_storeu_pd(base + at(l), mask, row);
    _mm512_mask_storeu_pd(base + at(l + 4), mask, row4);
  }
  if constexpr (C == 12) {
    for (int q = 0; q < 4; ++q) in[q] = reinterpret_cast<__m512d>(c[8 + q]);
    tuples4(in, lo);
    for (int l = 0; l < 4; ++l) {
      _mm256_storeu_pd(base + at(l) + 8, _mm512_castpd512_pd256(lo[l]));
      _mm256_storeu_pd(base + at(l + 4) + 8, _mm512_extractf64x4_pd(lo[l], 1));
    }
  }
}
#include "pair_kernel_simd.inc"

double kick_ke(const GrainArgs& a, std::size_t i0, std::size_t i1, double* u2_next);  // step 5 of one KE block

// scalar_gather over gather_list(), a record (PairForce) as one zmm (its first up to 8 doubles) and, for the
// 12-double record (frictional with the audit), one ymm (doubles 8 … 11). Records: frictional with the audit
// f, fdn, tq.x, tq.y | tq.z, ftan; frictionless with the audit f, fdn; frictional without it f, tq; frictionless
// without it f. The transposed list subtracts f, fdn and ftan and adds tq: x − y is by definition x + (−y)
// (IEEE 754), so those lanes get their sign bit flipped and one add does both. The running sum is stored to the
// grain's slot after every entry and cleared after its last one (no branch on the row lengths, which the CPU
// cannot predict). With g.kick, each block is then given step 5 and its KE (kick_ke, below).
template <bool Frictional, bool Audit>
void gather_grains(const GatherArgs<Frictional, Audit>& g, std::size_t i0, std::size_t i1) {
  constexpr std::size_t block = kKeBlock, stride = sizeof(PairForce<Frictional, Audit>) / sizeof(double);
  static_assert(stride == 3 || stride == 6 || stride == 12);
  constexpr bool wide = stride == 12;                                               // the record needs the ymm part too
  constexpr __mmask8 lo = wide ? 0xff : static_cast<__mmask8>((1u << stride) - 1);  // doubles in the zmm part
  // Doubles of the zmm part that the transposed list subtracts: all but the torque's.
  constexpr __mmask8 neg = Frictional && !Audit ? 0x07 : (wide ? 0x3f : lo);
  const __m512d sign = _mm512_set1_pd(-0.0);
  const double* out = reinterpret_cast<const double*>(g.out);
  for (std::size_t b0 = i0; b0 < i1; b0 += block) {
    const std::size_t b1 = std::min(i1, b0 + block);
    constexpr std::size_t width = wide ? 16 : 8;  // per grain: the zmm part (and the ymm part); 16 KiB stay in L1
    alignas(64) double sums[block][width];
    __m512d a = _mm512_setzero_pd();
    __m256d h = _mm256_setzero_pd();
    std::size_t slot = 0;
    const std::uint32_t e1 = g.list_start[b1];
    for (std::uint32_t e = g.list_start[b0]; e < e1; ++e) {
      const std::uint32_t x = g.list[e];
      if (e + kGatherPrefetch < e1) {
        const double* q = out + stride * (g.list[e + kGatherPrefetch] & kPairOf);
        __builtin_prefetch(q);
        __builtin_prefetch(q + stride - 1);  // a record may straddle two cache lines
      }
      const double* r = out + stride * (x & kPairOf);
      const __mmask8 rev = static_cast<__mmask8>(0u - (x >> 30 & 1u));  // all lanes when subtracted
      const __m512d v = _mm512_maskz_loadu_pd(lo, r);
      a = _mm512_add_pd(a, _mm512_mask_xor_pd(v, rev & neg, v, sign));
      _mm512_store_pd(sums[slot], a);
      if constexpr (wide) {
        const __m256d w = _mm256_loadu_pd(r + 8);
        h = _mm256_add_pd(h, _mm256_mask_xor_pd(w, rev & 0xe, w, _mm512_castpd512_pd256(sign)));
        _mm256_store_pd(sums[slot] + 8, h);
      }
      const __mmask8 keep = static_cast<__mmask8>((x >> 31) - 1u);  // none after the grain's last entry
      a = _mm512_maskz_mov_pd(keep, a);
      h = _mm256_maskz_mov_pd(keep, h);
      slot += x >> 31;
    }
    for (std::size_t i = b0; i < b1; ++i) {
      const double* s = sums[i - b0];
      g.force[i] = {s[0], s[1], s[2]};
      if constexpr (Audit) g.fdn[i] = {s[3], s[4], s[5]};
      if constexpr (Frictional && Audit) {
        g.torque[i] = {s[6], s[7], s[8]};
        g.ftan[i] = {s[9], s[10], s[11]};
      } else if constexpr (Frictional) {
        g.torque[i] = {s[3], s[4], s[5]};
      }
    }
    // b0 is a block start (i0 is: integrator.cpp)
    if (g.kick) g.ke[b0 / block] = kick_ke(*g.kick, b0, b1, g.u2_next ? g.u2_next + b0 / block : nullptr);
  }
}

// scalar_grains (pair_kernels.hpp) on 8 grains = 24 doubles = 3 zmm per array at a time; the rest scalar.
// Component c of grain l is double 3l + c; norm2 adds x², y², z² in that order, after de-interleaving the squares.
// Index vectors of the two vpermt2pd that pick component c of 8 grains out of their 24 doubles.
struct Deinterleave {
  __m512i first[3], second[3];
  Deinterleave() {
    for (int c = 0; c < 3; ++c) {
      alignas(64) std::int64_t i1[8], i2[8];
      for (int l = 0; l < 8; ++l) {
        const int e = 3 * l + c;
        i1[l] = e < 16 ? e : 0;
        i2[l] = e < 16 ? l : e - 16 + 8;
      }
      first[c] = _mm512_load_si512(i1);
      second[c] = _mm512_load_si512(i2);
    }
  }
  __m512d component(const __m512d (&q)[3], int c) const {
    return _mm512_permutex2var_pd(_mm512_permutex2var_pd(q[0], first[c], q[1]), second[c], q[2]);
  }
  __m512d norm2(const __m512d (&sq)[3]) const {
    return _mm512_add_pd(_mm512_add_pd(component(sq, 0), component(sq, 1)), component(sq, 2));
  }
};
// The half kick of scalar_grains on the flat arrays: doubles e … e + 7, which are the q-th zmm of 8 grains.
struct Kick {
  explicit Kick(const GrainArgs& a)
      : h(_mm512_set1_pd(a.h)),
        inv_m(_mm512_set1_pd(a.inv_m)),
        hi(_mm512_set1_pd(a.h_inv_i)),
        vel(reinterpret_cast<double*>(a.vel)),
        omega(reinterpret_cast<double*>(a.omega)),
        force(reinterpret_cast<const double*>(a.force)),
        torque(reinterpret_cast<const double*>(a.torque)) {
    for (int q = 0; q < 3; ++q) {  // (δt/2) g on the z components, +0 elsewhere
      alignas(64) double g[8];
      for (int e = 0; e < 8; ++e) g[e] = (8 * q + e) % 3 == 2 ? a.hg : 0.0;
      gz[q] = _mm512_load_pd(g);
    }
  }
  // v + (δt/2)(F/m) − (δt/2) g ẑ, stored and returned.
  __m512d velocity(std::size_t e, int q) const {
    const __m512d f = _mm512_loadu_pd(force + e);
    const __m512d kicked = _mm512_add_pd(_mm512_loadu_pd(vel + e), _mm512_mul_pd(h, _mm512_mul_pd(inv_m, f)));
    const __m512d v = _mm512_sub_pd(kicked, gz[q]);
    _mm512_storeu_pd(vel + e, v);
    return v;
  }
  // ω + ((δt/2)/I) τ, stored and returned (omega set).
  __m512d spin(std::size_t e) const {
    const __m512d w = _mm512_add_pd(_mm512_loadu_pd(omega + e), _mm512_mul_pd(hi, _mm512_loadu_pd(torque + e)));
    _mm512_storeu_pd(omega + e, w);
    return w;
  }
  __m512d h, inv_m, hi, gz[3];
  double* vel;
  double* omega;
  const double* force;
  const double* torque;
};

int grains(const GrainArgs& a, bool drift, std::size_t i0, std::size_t i1, double* d2_active) {
  const Kick kick(a);
  const __m512d dt = _mm512_set1_pd(a.dt), lim2 = _mm512_set1_pd(a.lim2), lim2a = _mm512_set1_pd(a.lim2_active);
  const Deinterleave split;
  double* const pos = reinterpret_cast<double*>(a.pos);
  const double* const build = reinterpret_cast<const double*>(a.pos_at_build);
  const double* const active = reinterpret_cast<const double*>(a.pos_at_active);
  __mmask8 moved = 0, moved_active = 0;
  __m512d d2max = _mm512_setzero_pd();  // largest |x − x_active|² per lane (max_pd: a NaN lane is passed over)
  std::size_t i = i0;
  for (; i + 8 <= i1; i += 8) {
    __m512d sq[3], sqa[3];
    for (int q = 0; q < 3; ++q) {
      const std::size_t e = 3 * i + 8 * q;
      const __m512d v = kick.velocity(e, q);
      if (a.omega) kick.spin(e);
      if (drift) {
        const __m512d x = _mm512_add_pd(_mm512_loadu_pd(pos + e), _mm512_mul_pd(dt, v));
        _mm512_storeu_pd(pos + e, x);
        if (build) {
          const __m512d d = _mm512_sub_pd(x, _mm512_loadu_pd(build + e));
          sq[q] = _mm512_mul_pd(d, d);
        }
        if (active) {
          const __m512d da = _mm512_sub_pd(x, _mm512_loadu_pd(active + e));
          sqa[q] = _mm512_mul_pd(da, da);
        }
      }
    }
    if (drift) {
      if (build) moved |= _mm512_cmp_pd_mask(split.norm2(sq), lim2, _CMP_GT_OQ);
      if (active) {
        const __m512d n2 = split.norm2(sqa);
        moved_active |= _mm512_cmp_pd_mask(n2, lim2a, _CMP_GT_OQ);
        if (d2_active) d2max = _mm512_max_pd(n2, d2max);
      }
    }
  }
  if (d2_active && drift && active) *d2_active = std::max(*d2_active, _mm512_reduce_max_pd(d2max));
  return (moved ? 1 : 0) | (moved_active ? 2 : 0) | scalar_grains(a, drift, i, i1, d2_active);
}

// One KE block [i0, i1), i0 a multiple of 8: lane l of the accumulator vectors is lane l of KeLanes.
double kick_ke(const GrainArgs& a, std::size_t i0, std::size_t i1, double* u2_next) {
  const Kick kick(a);
  // The next drift's velocity u = v + (δt/2)(F/m) − (δt/2) g ẑ of each grain, and the largest |u|² (as the scalar
  // code: x² + y² + z² after de-interleaving). A NaN is passed over (max_pd returns its second operand then); a NaN
  // state makes no list due on either path, and the run's guard stops it.
  __m512d u2max = _mm512_setzero_pd();
  const double* const force = reinterpret_cast<const double*>(a.force);
  const __m512d half_m = _mm512_set1_pd(0.5 * units::mass), half_i = _mm512_set1_pd(0.5 * units::inertia);
  const Deinterleave split;
  __m512d acc_t = _mm512_setzero_pd(), acc_w = _mm512_setzero_pd();
  std::size_t i = i0;
  for (; i + 8 <= i1; i += 8) {
    __m512d sv[3], sw[3], su[3];
    for (int q = 0; q < 3; ++q) {
      const std::size_t e = 3 * i + 8 * q;
      const __m512d v = kick.velocity(e, q);
      sv[q] = _mm512_mul_pd(v, v);
      if (u2_next) {
        const __m512d f = _mm512_loadu_pd(force + e);
        const __m512d u =
            _mm512_sub_pd(_mm512_add_pd(v, _mm512_mul_pd(kick.h, _mm512_mul_pd(kick.inv_m, f))), kick.gz[q]);
        su[q] = _mm512_mul_pd(u, u);
      }
      if (a.omega) {
        const __m512d w = kick.spin(e);
        sw[q] = _mm512_mul_pd(w, w);
      }
    }
    acc_t = _mm512_add_pd(acc_t, _mm512_mul_pd(half_m, split.norm2(sv)));
    if (u2_next) u2max = _mm512_max_pd(split.norm2(su), u2max);
    if (a.omega) acc_w = _mm512_add_pd(acc_w, _mm512_mul_pd(half_i, split.norm2(sw)));
  }
  KeLanes lanes;
  _mm512_storeu_pd(lanes.t, acc_t);
  _mm512_storeu_pd(lanes.w, acc_w);
  if (u2_next) *u2_next = std::max(*u2_next, _mm512_reduce_max_pd(u2max));
  scalar_kick_ke(a, i, i1, lanes, u2_next);  // the rest (i is a multiple of 8, so the lanes line up)
  return lanes.sum();
}
}  // namespace
}  // namespace avx512
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
namespace {
constexpr int kW = 4;  // one ymm register
using vd = double __attribute__((vector_size(32)));
using vl = std::int64_t __attribute__((vector_size(32)));
using vu = std::uint32_t __attribute__((vector_size(16)));
using vi = std::int32_t __attribute__((vector_size(16)));
inline vd vsqrt(vd x) { return reinterpret_cast<vd>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(x))); }
// As in the AVX-512 region: four masked 32-byte loads and a 4 × 4 transpose.
inline void gather_xyz(const double* base, const std::int32_t* slot3, vd& x, vd& y, vd& z) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  const __m256d q0 = _mm256_maskload_pd(base + slot3[0], xyz), q1 = _mm256_maskload_pd(base + slot3[1], xyz);
  const __m256d q2 = _mm256_maskload_pd(base + slot3[2], xyz), q3 = _mm256_maskload_pd(base + slot3[3], xyz);
  const __m256d xz01 = _mm256_unpacklo_pd(q0, q1), y01 = _mm256_unpackhi_pd(q0, q1);
  const __m256d xz23 = _mm256_unpacklo_pd(q2, q3), y23 = _mm256_unpackhi_pd(q2, q3);
  x = reinterpret_cast<vd>(_mm256_permute2f128_pd(xz01, xz23, 0x20));
  y = reinterpret_cast<vd>(_mm256_permute2f128_pd(y01, y23, 0x20));
  z = reinterpret_cast<vd>(_mm256_permute2f128_pd(xz01, xz23, 0x31));
}
inline bool any(vi m) { return _mm_movemask_epi8(reinterpret_cast<__m128i>(m)) != 0; }
inline bool any(vl m) { return _mm256_movemask_pd(reinterpret_cast<__m256d>(m)) != 0; }
inline bool all(vl m) { return _mm256_movemask_pd(reinterpret_cast<__m256d>(m)) == 0xf; }
// 4 × 4 transpose of c[0 … 3]: row l = (c[0][l], …, c[3][l]).
inline void transpose4(const vd* c, __m256d (&row)[4]) {
  const __m256d c0 = reinterpret_cast<__m256d>(c[0]), c1 = reinterpret_cast<__m256d>(c[1]);
  const __m256d c2 = reinterpret_cast<__m256d>(c[2]), c3 = reinterpret_cast<__m256d>(c[3]);
  const __m256d t0 = _mm256_unpacklo_pd(c0, c1), t1 = _mm256_unpackhi_pd(c0, c1);
  const __m256d t2 = _mm256_unpacklo_pd(c2, c3), t3 = _mm256_unpackhi_pd(c2, c3);
  row[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  row[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  row[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  row[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}
// Lane l of the C vectors c goes to the C doubles at base + at(l) (as in the AVX-512 region; C = 3, 6 or 12):
// 4 × 4 transposes of c[b … b + 3], the last one padded with zero vectors and stored masked (or, 2 left,
// as 128-bit halves).
template <int C, class At>
inline void store_lanes(double* base, const vd (&c)[C], At at) {
  static_assert(C == 3 || C == 6 || C == 12);
  __m256d row[4];
  constexpr int full = C / 4 * 4;
  for (int b = 0; b < full; b += 4) {
    transpose4(c + b, row);
    for (int l = 0; l < 4; ++l) _mm256_storeu_pd(base + at(l) + b, row[l]);
  }
  if constexpr (C - full == 3) {
    const vd rest[4] = {c[full], c[full + 1], c[full + 2], vd{}};
    transpose4(rest, row);
    const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
    for (int l = 0; l < 4; ++l) _mm256_maskstore_pd(base + at(l) + full, xyz, row[l]);
  } else if constexpr (C - full == 2) {
    const __m256d c4 = reinterpret_cast<__m256d>(c[full]), c5 = reinterpret_cast<__m256d>(c[full + 1]);
    const __m256d even = _mm256_unpacklo_pd(c4, c5), odd = _mm256_unpackhi_pd(c4, c5);  // lanes 0 | 2, 1 | 3
    _mm_storeu_pd(base + at(0) + full, _mm256_castpd256_pd128(even));
    _mm_storeu_pd(base + at(1) + full, _mm256_castpd256_pd128(odd));
    _mm_storeu_pd(base + at(2) + full, _mm256_extractf128_pd(even, 1));
    _mm_storeu_pd(base + at(3) + full, _mm256_extractf128_pd(odd, 1));
  }
}
#include "pair_kernel_simd.inc"
}  // namespace
}  // namespace avx2
#pragma GCC pop_options

template <bool Frictional, bool Audit>
HookeKernel<Frictional, Audit> hooke_kernel(SimdPath path) {
  switch (path) {
    case SimdPath::avx512:
      return avx512::hooke_pairs<Frictional, Audit>;
    case SimdPath::avx2:
      return avx2::hooke_pairs<Frictional, Audit>;
    case SimdPath::scalar:
      break;
  }
  return nullptr;
}
template HookeKernel<false, true> hooke_kernel<false, true>(SimdPath);
template HookeKernel<true, true> hooke_kernel<true, true>(SimdPath);
template HookeKernel<false, false> hooke_kernel<false, false>(SimdPath);
template HookeKernel<true, false> hooke_kernel<true, false>(SimdPath);

void gather_list(const NeighborList& nl, std::size_t n, std::vector<std::uint32_t>& list,
                 std::vector<std::uint32_t>& list_start, bool parallel) {
  if (nl.size() >= kRev) throw std::length_error("gather_list: more than 2^30 pairs");
  const auto m = static_cast<std::uint32_t>(nl.size());
  // Entries per grain (at least one: the zero record), their offsets, then the entries: the same list whatever the
  // thread count.
  list_start.resize(n + 1);
  list_start[0] = 0;
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t c = (nl.row_start[i + 1] - nl.row_start[i]) + (nl.rev_start[i + 1] - nl.rev_start[i]);
    list_start[i + 1] = std::max(c, 1u);
  }
  for (std::size_t i = 0; i < n; ++i) list_start[i + 1] += list_start[i];
  list.resize(list_start[n]);
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t e = list_start[i];
    for (std::uint32_t k = nl.row_start[i]; k < nl.row_start[i + 1]; ++k) list[e++] = k;
    for (std::uint32_t q = nl.rev_start[i]; q < nl.rev_start[i + 1]; ++q) list[e++] = nl.rev_pair[q] | kRev;
    if (e == list_start[i]) list[e++] = m;  // the zero record
    list[e - 1] |= kLast;
  }
}

void gather_list_active(const std::uint32_t* i, const std::uint32_t* j, std::uint32_t na, std::size_t n,
                        std::vector<std::uint32_t>& list, std::vector<std::uint32_t>& list_start,
                        std::vector<std::uint32_t>& own) {
  if (na >= kRev) throw std::length_error("gather_list_active: more than 2^30 pairs");
  // Per grain its own-row entries (pairs with i = grain), then its transposed ones (j = grain), each in pair order,
  // and at least one entry (the zero record na): gather_list's order, p growing with the pair index.
  own.assign(n, 0);
  list_start.assign(n + 1, 0);  // list_start[g + 1]: first the grain's transposed count
  for (std::uint32_t p = 0; p < na; ++p) {
    ++own[i[p]];
    if (j[p] < n) ++list_start[j[p] + 1];
  }
  for (std::size_t g = 0; g < n; ++g) list_start[g + 1] = list_start[g] + std::max(own[g] + list_start[g + 1], 1u);
  list.assign(list_start[n], na);                              // a grain without pairs keeps the zero record
  for (std::size_t g = 0; g < n; ++g) own[g] = list_start[g];  // cursors
  for (std::uint32_t p = 0; p < na; ++p) list[own[i[p]]++] = p;
  // each cursor now stands after its grain's own row, where the transposed entries go
  for (std::uint32_t p = 0; p < na; ++p)
    if (j[p] < n) list[own[j[p]]++] = p | kRev;
  for (std::size_t g = 0; g < n; ++g) list[list_start[g + 1] - 1] |= kLast;
}

GrainKernel grain_kernel(SimdPath path) { return path == SimdPath::avx512 ? avx512::grains : nullptr; }
KickKeKernel kick_ke_kernel(SimdPath path) { return path == SimdPath::avx512 ? avx512::kick_ke : nullptr; }

template <bool Frictional, bool Audit>
GatherKernel<Frictional, Audit> gather_kernel(SimdPath path) {
  return path == SimdPath::avx512 ? avx512::gather_grains<Frictional, Audit> : nullptr;
}
template GatherKernel<false, true> gather_kernel<false, true>(SimdPath);
template GatherKernel<true, true> gather_kernel<true, true>(SimdPath);
template GatherKernel<false, false> gather_kernel<false, false>(SimdPath);
template GatherKernel<true, false> gather_kernel<true, false>(SimdPath);

SimdPath cpu_simd_path() {
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl"))
    return SimdPath::avx512;
  if (__builtin_cpu_supports("avx2")) return SimdPath::avx2;
  return SimdPath::scalar;
}

const char* name(SimdPath path) {
  switch (path) {
    case SimdPath::avx512:
      return "avx512";
    case SimdPath::avx2:
      return "avx2";
    case SimdPath::scalar:
      break;
  }
  return "scalar";
}

}  // namespace dem::pairs
