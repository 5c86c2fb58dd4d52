// The pair loop of the contact law (Eqs. 2–3, contact_law.hpp), private to integrator.cpp: the arrays it
// reads and writes, its per-block partial sums, the scalar kernel, and the SIMD kernels of pair_kernels_simd.cpp
// (Hooke law only), which compute exactly the same IEEE operations in the same order, one pair per vector lane.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/neighbor.hpp"
#include "dem/units.hpp"

namespace dem::pairs {

// Pair k of a block adds its energy terms to lane k mod kLanes; the lanes are added in lane order at the end of
// the block (reduce()). The SIMD kernels hold one lane per vector element (8 with AVX-512, 2 × 4 with
// AVX2), so every kernel sums in this same order and the energy audit is identical whichever path runs. The
// trajectory does not depend on these sums. Without the energy audit only contacts and max_overlap are filled
// (they are observables and the overlap guard).
constexpr std::size_t kLanes = 8;

struct PairSums {
  double elastic[kLanes] = {}, d_normal[kLanes] = {}, d_tangential[kLanes] = {}, d_coulomb[kLanes] = {};
  std::int64_t contacts = 0;
  double max_overlap = 0;
};

// The block totals, lanes added in order.
struct PairTotals {
  double elastic = 0, d_normal = 0, d_tangential = 0, d_coulomb = 0;
  std::int64_t contacts = 0;
  double max_overlap = 0;
};
inline PairTotals reduce(const PairSums& s) {
  PairTotals t;
  for (std::size_t l = 0; l < kLanes; ++l) {
    t.elastic += s.elastic[l];
    t.d_normal += s.d_normal[l];
    t.d_tangential += s.d_tangential[l];
    t.d_coulomb += s.d_coulomb[l];
  }
  t.contacts = s.contacts;
  t.max_overlap = s.max_overlap;
  return t;
}

// Per-pair results that the gather loop sums per grain, interleaved so that one pair's lie together (the
// transposed list reads them in random order): the force on i (Eq. 1), when frictional the torque (on i and on j
// alike), and with the energy audit (Audit) the normal dashpot part of the force and the tangential force, which
// only the audit's per-grain correction (compute_ke) reads. Without the audit the records are half the size
// (frictional: 6 doubles instead of 12; frictionless: 3 instead of 6), and so is the gather's traffic.
template <bool Frictional, bool Audit>
struct PairForce;
template <>
struct PairForce<false, true> {
  Vec3 f, fdn;
};
template <>
struct PairForce<true, true> {
  Vec3 f, fdn, tq, ftan;
};
template <>
struct PairForce<false, false> {
  Vec3 f;
};
template <>
struct PairForce<true, false> {
  Vec3 f, tq;
};

// Everything the pair loop reads and writes, as raw arrays indexed by grain slot or by position p. The loop runs
// over positions p: with the energy audit p is the pair k itself (every pair of the neighbour list, in order);
// without it, p runs over the active list (pairs that can touch before its next build, integrator.cpp). Results
// and Δs_t are by position (without the audit Δs_t is the active list's copy of the State's, integrator.cpp).
template <bool Frictional, bool Audit>
struct PairArgs {
  const std::uint32_t* ii;  // owner i of position p
  const std::uint32_t* jj;  // partner of position p: grain j < n, or bed sphere j − n
  const Vec3* pos;
  const Vec3* vel;
  const Vec3* omega;  // frictional only
  const Vec3* bed;
  std::uint32_t n;
  Box box;
  ContactParams p;
  double dt;
  bool update;                        // increment Δs_t and integrate dissipation (false for the setup evaluation)
  PairForce<Frictional, Audit>* out;  // by position p
  double* fn;                         // signed normal force (Eq. 2), by position p
  Vec3* xi;                           // Δs_t (frictional only), by position p
};

// Positions [k0, k1) of one block starting at a multiple of kLanes, one at a time. Without the audit (Audit = false)
// the energy terms are left out; what the trajectory depends on (f, torque, f_n, Δs_t) is computed by the same
// operations either way, so it is bitwise the same.
template <bool Frictional, LawKind L, bool Audit>
void scalar_pairs(const PairArgs<Frictional, Audit>& a, std::size_t k0, std::size_t k1, PairSums& ps) {
  constexpr double radius = units::radius;
  constexpr double m_grain = 0.5 * units::mass, m_bed = units::mass;  // m_eff
  const ContactParams& p = a.p;
  const double dt = a.dt;
  [[maybe_unused]] const double ddt = a.update ? dt : 0.0;  // the setup evaluation integrates no dissipation
  const bool update = a.update;
  for (std::size_t q = k0; q < k1; ++q) {
    [[maybe_unused]] const std::size_t l = q % kLanes;  // the energy lanes (with the audit position = pair)
    const std::uint32_t i = a.ii[q], j = a.jj[q];
    const bool is_bed = j >= a.n;
    const Vec3 pj = is_bed ? a.bed[j - a.n] : a.pos[j];
    const Vec3 d = min_image(a.pos[i] - pj, a.box);
    const double r2 = norm2(d);
    if (r2 >= 1.0) {
      a.out[q] = {};
      a.fn[q] = 0;
      if constexpr (Frictional) {
        // Δs_t is dropped when the contact opens: the spring energy it stored at the last step is lost.
        if constexpr (Audit) {
          if (update && norm2(a.xi[q]) != 0.0) {
            double f_old = 1.0;
            if constexpr (L == LawKind::hertz) {
              const Vec3 v = is_bed ? a.vel[i] : a.vel[i] - a.vel[j];
              f_old = law_factor<L>(std::max(0.0, units::diameter - norm(d - dt * v)));
            }
            ps.d_coulomb[l] += 0.5 * f_old * p.kt * norm2(a.xi[q]);
          }
        }
        a.xi[q] = Vec3{};
      }
      continue;
    }
    const double r = std::sqrt(r2);
    const Vec3 nrm = (1.0 / r) * d;
    const double delta = units::diameter - r;
    const double m_eff = is_bed ? m_bed : m_grain;
    const Vec3 v = is_bed ? a.vel[i] : a.vel[i] - a.vel[j];
    const double vn = dot(v, nrm);
    const double f = law_factor<L>(delta);
    const double fn = f * (p.kn * delta - m_eff * p.gamma_n * vn);  // Eq. 2
    ++ps.contacts;
    ps.max_overlap = std::max(ps.max_overlap, delta);
    if constexpr (Audit) {
      const double fdamp = -f * m_eff * p.gamma_n * vn;  // dashpot part of Eq. 2
      a.out[q].fdn = fdamp * nrm;
      ps.d_normal[l] -= fdamp * vn * ddt;
      if constexpr (L == LawKind::hertz) {
        ps.elastic[l] += 0.4 * p.kn * delta * delta * f;  // (2/5) k_n δ^{5/2}
      } else {
        ps.elastic[l] += 0.5 * p.kn * delta * delta;
      }
    }
    a.fn[q] = fn;
    if constexpr (Frictional) {
      const Vec3 vt = v - vn * nrm;
      const Vec3 w = is_bed ? radius * a.omega[i] : radius * (a.omega[i] + a.omega[j]);
      const Vec3 vtr = vt - cross(w, nrm);  // relative surface velocity at the contact
      // Spring energy stored at the previous step. Hertz: with the stiffness f k_t of that step, where
      // the separation was d − δt v exactly (the drift moved the pair by δt times this relative velocity).
      [[maybe_unused]] double u_old = 0;
      if constexpr (Audit) {
        double f_old = f;
        if constexpr (L == LawKind::hertz) f_old = law_factor<L>(std::max(0.0, units::diameter - norm(d - dt * v)));
        u_old = 0.5 * f_old * p.kt * norm2(a.xi[q]);
      }
      const Vec3 ft = tangential_force(p, nrm, vtr, fn, f, m_eff, dt, update, a.xi[q]);  // Eq. 3
      if constexpr (Audit) {
        const double u_new = 0.5 * f * p.kt * norm2(a.xi[q]);
        ps.elastic[l] += u_new;
        // Tangential work on the relative motion not stored in the spring is dissipated.
        const double lost = -dot(ft, vtr) * ddt - (update ? u_new - u_old : 0.0);
        const double ft2 = norm2(ft), cap = p.mu * std::fabs(fn);
        if (ft2 >= cap * cap * (1 - 1e-12)) ps.d_coulomb[l] += lost;
        else ps.d_tangential[l] += lost;
        a.out[q].ftan = ft;
      }
      a.out[q].f = fn * nrm + ft;
      a.out[q].tq = -radius * cross(nrm, ft);  // same for i and j (equal radii)
    } else {
      a.out[q].f = fn * nrm;
    }
  }
}

// The deterministic gather: each grain sums the records of its pairs in a fixed order, its own row (pairs
// (i, j), in pair order) and then the transposed list (pairs (j, i), in pair order); the second member of a pair
// gets −f, −fdn, −ftan and the same torque. No atomics, so the sums do not depend on the thread count. Each sum
// is its own sequence of adds, so leaving out fdn and ftan (no audit) does not change f or the torque.
struct GrainArgs;
template <bool Frictional, bool Audit>
struct GatherArgs {
  const PairForce<Frictional, Audit>* out;  // records, the last one zero (see gather_list)
  const std::uint32_t* record_of;           // record of pair k (the last one when it has none); nullptr: k
  const std::uint32_t* row_start;           // NeighborList
  const std::uint32_t* rev_start;
  const std::uint32_t* rev_pair;
  std::size_t nrev;                 // size of rev_pair
  const std::uint32_t* list;        // gather_list()
  const std::uint32_t* list_start;  // [n + 1]: first entry of each grain
  Vec3* force;                      // per grain
  Vec3* fdn;                        // audit only
  Vec3* torque;                     // frictional only
  Vec3* ftan;                       // frictional and audit only
  // No audit, AVX-512 gather: step 5 for each block of kKeBlock grains right after its forces are summed (while
  // they are in L1), the block's KE (kick_ke_kernel) to ke[block]; nullptr: the integrator does step 5 after.
  const GrainArgs* kick = nullptr;
  double* ke = nullptr;
  double* u2_next = nullptr;  // with kick: per block, the kick's u2_next (scalar_kick_ke), from 0; nullptr: none
};

// The order of scalar_gather as one flat list, for the SIMD gather (one loop without data-dependent branches): for
// each grain its own row, then its transposed list; entry = pair k | kRev (subtracted) | kLast (the grain's last
// entry). A grain without pairs gets one entry for the zero record m. Rebuilt with the neighbour list (the audited
// variant, records by pair).
constexpr std::uint32_t kRev = 1u << 30, kLast = 1u << 31, kPairOf = kRev - 1;
void gather_list(const NeighborList& nl, std::size_t n, std::vector<std::uint32_t>& list,
                 std::vector<std::uint32_t>& list_start, bool parallel = false);
// The same order for the active list (no audit): entries name its records 0 … na−1 (in pair order, pair p between
// i[p] and j[p]), the zero record is na, and the neighbour-list pairs outside the list are left out: leaving a zero
// out of a sum changes no bit of it (the running sum starts at +0 and so is never −0, and x + (±0) = x for
// x ≠ −0). A counting sort by grain over the na listed pairs; `own` is scratch.
void gather_list_active(const std::uint32_t* i, const std::uint32_t* j, std::uint32_t na, std::size_t n,
                        std::vector<std::uint32_t>& list, std::vector<std::uint32_t>& list_start,
                        std::vector<std::uint32_t>& own);
// The transposed list reads the records in random order: prefetch that many entries ahead, both cache lines of a
// record. Far enough ahead for the memory latency once the records outgrow the last-level cache (bench, 1 thread,
// interleaved runs: dense200k +8% for 48 entries and both lines over 16 and the first line, another +3% for 96;
// dense20k and dense2k unchanged).
constexpr std::size_t kGatherPrefetch = 96;

// Grains [i0, i1).
template <bool Frictional, bool Audit>
void scalar_gather(const GatherArgs<Frictional, Audit>& g, std::size_t i0, std::size_t i1) {
  for (std::size_t i = i0; i < i1; ++i) {
    Vec3 fsum{}, tsum{}, dsum{}, tansum{};
    auto record = [&g](std::uint32_t k) -> const PairForce<Frictional, Audit>& {
      return g.out[g.record_of ? g.record_of[k] : k];
    };
    for (std::uint32_t k = g.row_start[i]; k < g.row_start[i + 1]; ++k) {
      const auto& o = record(k);
      fsum += o.f;
      if constexpr (Audit) dsum += o.fdn;
      if constexpr (Frictional) {
        tsum += o.tq;
        if constexpr (Audit) tansum += o.ftan;
      }
    }
    for (std::uint32_t q = g.rev_start[i]; q < g.rev_start[i + 1]; ++q) {
      if (q + kGatherPrefetch < g.nrev) {
        const auto* ahead = &record(g.rev_pair[q + kGatherPrefetch]);
        __builtin_prefetch(ahead);
        __builtin_prefetch(reinterpret_cast<const char*>(ahead + 1) - 1);
      }
      const auto& o = record(g.rev_pair[q]);
      fsum -= o.f;
      if constexpr (Audit) dsum -= o.fdn;
      if constexpr (Frictional) {
        tsum += o.tq;
        if constexpr (Audit) tansum -= o.ftan;
      }
    }
    g.force[i] = fsum;
    if constexpr (Audit) g.fdn[i] = dsum;
    if constexpr (Frictional) {
      g.torque[i] = tsum;
      if constexpr (Audit) g.ftan[i] = tansum;
    }
  }
}

enum class SimdPath { scalar, avx2, avx512 };  // in increasing order of width

// The grain loops of the integrator (integrator.hpp, steps 1–2 and 5) for grains [i0, i1), element by element:
// v ← v + (δt/2)(F/m) − (δt/2) g ẑ, and in `drift` also x ← x + δt v and the two rebuild tests |x − x_build|² >
// lim2 (bit 0 of the result) and |x − x_active|² > lim2_active (bit 1; only with pos_at_active); ω ← ω + (δt/2)
// τ/I when omega is set. The AVX-512 versions (grain_kernel) do the same IEEE operations on the flat arrays of
// doubles, subtracting +0 from the x and y components where the scalar code subtracts (δt/2) g from z only
// (x − (+0) = x for every x, −0 included), so the state is bitwise the same.
struct GrainArgs {
  Vec3* pos;
  Vec3* vel;
  Vec3* omega;  // nullptr: frictionless
  const Vec3* force;
  const Vec3* torque;
  const Vec3* pos_at_build;   // nullptr: the neighbour-list test is known to be false (integrator.cpp)
  const Vec3* pos_at_active;  // nullptr: no active list
  double h, dt, hg, inv_m, h_inv_i, lim2, lim2_active;  // hg = (δt/2) g, h_inv_i = (δt/2)/I
};
// The half kick of grain i; returns its new velocity.
inline Vec3 half_kick(const GrainArgs& a, std::size_t i) {
  Vec3 v = a.vel[i] + a.h * (a.inv_m * a.force[i]);
  v.z -= a.hg;
  a.vel[i] = v;
  if (a.omega) a.omega[i] += a.h_inv_i * a.torque[i];
  return v;
}
// With `d2_active` (drift and pos_at_active set), *d2_active is raised to the largest |x − x_active|² (the
// integrator's displacement bound for pipelined steps; a NaN reference, a hot grain's, leaves it alone).
inline int scalar_grains(const GrainArgs& a, bool drift, std::size_t i0, std::size_t i1, double* d2_active = nullptr) {
  int moved = 0;
  double d2max = d2_active ? *d2_active : 0.0;
  for (std::size_t i = i0; i < i1; ++i) {
    const Vec3 v = half_kick(a, i);
    if (!drift) continue;
    a.pos[i] += a.dt * v;
    if (a.pos_at_build && norm2(a.pos[i] - a.pos_at_build[i]) > a.lim2) moved |= 1;
    if (a.pos_at_active) {
      const double d2 = norm2(a.pos[i] - a.pos_at_active[i]);
      if (d2 > a.lim2_active) moved |= 2;
      if (d2 > d2max) d2max = d2;
    }
  }
  if (d2_active) *d2_active = d2max;
  return moved;
}
// The AVX-512 version of scalar_grains (same result), or nullptr.
using GrainKernel = int (*)(const GrainArgs&, bool drift, std::size_t i0, std::size_t i1, double* d2_active);
GrainKernel grain_kernel(SimdPath path);
// The kinetic-energy sum, one rule for every path (integrator.cpp: compute_ke, and step 5 in the SIMD or scalar
// gather): grains in blocks of kKeBlock; within a block, grain i adds ½ m |v_i|² to lane i mod 8 of one set of eight
// accumulators and ½ I |ω_i|² (frictional) to lane i mod 8 of another, in grain order from +0; the block's sum adds
// the eight translational lanes, then the eight rotational ones, in lane order from +0; the total adds the blocks'
// sums in block order. So it is fixed by the grains alone (whatever the thread count), and a SIMD loop keeps one
// vector per set, with no chain of dependent adds through the grains.
constexpr std::size_t kKeBlock = 256;
struct KeLanes {
  double t[8] = {}, w[8] = {};
  void add(std::size_t i, const Vec3& v) { t[i & 7] += 0.5 * units::mass * norm2(v); }
  void add_spin(std::size_t i, const Vec3& omega) { w[i & 7] += 0.5 * units::inertia * norm2(omega); }
  double sum() const {
    double s = 0;
    for (double x : t) s += x;
    for (double x : w) s += x;
    return s;
  }
};
// Step 5 and the kinetic energy in one pass, over grains [i0, i1) of one KE block (i0 a multiple of 8): the half
// kick of scalar_grains (drift = false), each grain's terms after its kick added to `acc`. The AVX-512 version
// (kick_ke_kernel) does 8 grains at a time, lane for lane the same, and returns acc.sum().
// With `u2_next`, *u2_next is raised to the largest |v + (δt/2)(F/m) − (δt/2) g ẑ|² after the kick: the speed² of
// the next step's drift (the integrator's displacement bound; the AVX-512 version computes the same).
inline void scalar_kick_ke(const GrainArgs& a, std::size_t i0, std::size_t i1, KeLanes& acc,
                           double* u2_next = nullptr) {
  double u2max = u2_next ? *u2_next : 0.0;
  for (std::size_t i = i0; i < i1; ++i) {
    acc.add(i, half_kick(a, i));
    if (a.omega) acc.add_spin(i, a.omega[i]);
    if (u2_next) {
      Vec3 u = a.vel[i] + a.h * (a.inv_m * a.force[i]);
      u.z -= a.hg;
      u2max = std::max(u2max, norm2(u));
    }
  }
  if (u2_next) *u2_next = u2max;
}
inline double scalar_kick_ke(const GrainArgs& a, std::size_t i0, std::size_t i1, double* u2_next = nullptr) {
  KeLanes acc;
  scalar_kick_ke(a, i0, i1, acc, u2_next);
  return acc.sum();
}
using KickKeKernel = double (*)(const GrainArgs&, std::size_t i0, std::size_t i1, double* u2_next);
KickKeKernel kick_ke_kernel(SimdPath path);

// SIMD kernels for the Hooke law (pair_kernels_simd.cpp). They do positions [k0, k0 + kLanes·⌊(k1 − k0)/kLanes⌋)
// and return where they stopped; the caller finishes the block with scalar_pairs().
template <bool Frictional, bool Audit>
using HookeKernel = std::size_t (*)(const PairArgs<Frictional, Audit>&, std::size_t k0, std::size_t k1, PairSums&);
// The kernel of `path` for this variant, or nullptr when `path` is scalar.
template <bool Frictional, bool Audit>
HookeKernel<Frictional, Audit> hooke_kernel(SimdPath path);
// The AVX-512 gather (the same adds in the same order, one record per vector), or nullptr for scalar_gather.
template <bool Frictional, bool Audit>
using GatherKernel = void (*)(const GatherArgs<Frictional, Audit>&, std::size_t i0, std::size_t i1);
template <bool Frictional, bool Audit>
GatherKernel<Frictional, Audit> gather_kernel(SimdPath path);
// The widest path this CPU (and OS) runs.
SimdPath cpu_simd_path();
const char* name(SimdPath path);

}  // namespace dem::pairs
