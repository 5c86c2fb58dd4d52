// The Hooke pair kernel, written once with GCC vector extensions over a vector `vd` of kW doubles (one pair per
// lane). pair_kernels_simd.cpp includes this file twice, inside an AVX-512 (kW = 8) and an AVX2 (kW = 4) target
// region, after that ISA's types (vd, vl, vu, vi), vsqrt(), gather_xyz(), store_lanes(), any() and all(). It is
// scalar_pairs<Frictional, LawKind::hooke> (pair_kernels.hpp) operation for operation: the same IEEE adds,
// multiplies, divides and square roots in the same order (no FMA: this library is compiled with
// -ffp-contract=off), the branches of the scalar code turned into lane selects. So every pair force, Δs_t and
// energy term is bitwise the scalar one, and the energy sums too: lane l of the accumulators of sub-group h
// holds the pairs k ≡ h·kW + l (mod kLanes), as in scalar_pairs. Audit = false leaves out the energy terms and
// the audit-only parts of the records (fdn, ftan; PairForce), as scalar_pairs<…, false> does.

// kW Vec3, one per lane.
struct V3 {
  vd x, y, z;
};
inline V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(vd s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline V3 operator*(double s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline vd dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline vd select(vl m, vd a, vd b) { return m ? a : b; }
inline V3 select(vl m, const V3& a, const V3& b) { return {m ? a.x : b.x, m ? a.y : b.y, m ? a.z : b.z}; }
inline vd fabs(vd x) { return reinterpret_cast<vd>(reinterpret_cast<vl>(x) & 0x7fffffffffffffffLL); }

// Element offsets 3·slot of the lanes, in memory: the gathers read them as scalars (one vector store instead of a
// lane extraction per load, and the i and j offsets serve three arrays each).
struct Slots {
  alignas(32) std::int32_t at[kW];
};
inline Slots slots(vi slot3) {
  Slots s;
  std::memcpy(s.at, &slot3, sizeof s.at);
  return s;
}
// Grains at slots `slot3`/3 of a grain-indexed array (positions, velocities, spins, bed; Δs_t by pair).
inline V3 gather3(const Vec3* base, const Slots& slot3) {
  V3 v;
  gather_xyz(reinterpret_cast<const double*>(base), slot3.at, v.x, v.y, v.z);
  return v;
}
// kW consecutive pairs of a pair-indexed array: 3·kW contiguous doubles in three vectors c0, c1, c2; lane l of
// component c is double 3l + c. Two two-input shuffles per component (vpermt2pd with AVX-512).
constexpr int flat(int lane, int c) { return 3 * lane + c; }
template <int C, std::size_t... L>
inline vd deinterleave(vd c0, vd c1, vd c2, std::index_sequence<L...>) {
  const vd t = __builtin_shufflevector(c0, c1, (flat(L, C) < 2 * kW ? flat(L, C) : -1)...);
  return __builtin_shufflevector(t, c2, (flat(L, C) < 2 * kW ? int(L) : flat(L, C) - kW)...);
}
// Element e of output vector Q is double Q·kW + e: component (Q·kW + e) mod 3 of lane (Q·kW + e) / 3.
constexpr int comp_of(int q, int e) { return (q * kW + e) % 3; }
constexpr int lane_of(int q, int e) { return (q * kW + e) / 3; }
template <int Q, std::size_t... E>
inline vd interleave(const V3& v, std::index_sequence<E...>) {
  const vd t = __builtin_shufflevector(v.x, v.y,
                                       (comp_of(Q, E) == 0   ? lane_of(Q, E)
                                        : comp_of(Q, E) == 1 ? kW + lane_of(Q, E)
                                                             : -1)...);
  return __builtin_shufflevector(t, v.z, (comp_of(Q, E) == 2 ? kW + lane_of(Q, E) : int(E))...);
}
inline V3 load3(const Vec3* at) {
  const double* d = reinterpret_cast<const double*>(at);
  vd c0, c1, c2;
  std::memcpy(&c0, d, sizeof c0);
  std::memcpy(&c1, d + kW, sizeof c1);
  std::memcpy(&c2, d + 2 * kW, sizeof c2);
  constexpr auto lanes = std::make_index_sequence<kW>();
  return {deinterleave<0>(c0, c1, c2, lanes), deinterleave<1>(c0, c1, c2, lanes), deinterleave<2>(c0, c1, c2, lanes)};
}
inline void store3(Vec3* at, const V3& v) {
  constexpr auto lanes = std::make_index_sequence<kW>();
  const vd c0 = interleave<0>(v, lanes), c1 = interleave<1>(v, lanes), c2 = interleave<2>(v, lanes);
  double* d = reinterpret_cast<double*>(at);
  std::memcpy(d, &c0, sizeof c0);
  std::memcpy(d + kW, &c1, sizeof c1);
  std::memcpy(d + 2 * kW, &c2, sizeof c2);
}

// Records, f_n and Δs_t are by position, so the kW lanes of positions k … k + kW − 1 store them contiguously.
template <int C>
inline void store_records(double* out, const vd (&c)[C]) {
  store_lanes(out, c, [](int l) { return std::size_t{C} * static_cast<std::size_t>(l); });
}

// Energy accumulators of kW lanes (see PairSums).
struct Lanes {
  vd elastic, d_normal, d_tangential, d_coulomb, max_overlap;
  vl contacts;
};

// Positions k … k + kW − 1.
template <bool Frictional, bool Audit>
[[gnu::always_inline]] inline void hooke_group(const PairArgs<Frictional, Audit>& a, std::size_t k, Lanes& acc) {
  constexpr double radius = units::radius;
  constexpr double f = 1.0;  // law_factor<hooke>
  const ContactParams& p = a.p;
  const double dt = a.dt;
  [[maybe_unused]] const double ddt = a.update ? dt : 0.0;  // the setup evaluation integrates no dissipation
  const double lx = a.box.lx, ly = a.box.ly;
  const vd zero = {}, one = zero + 1.0, m_grain = zero + 0.5 * units::mass, m_bed = zero + units::mass;
  const V3 zero3 = {zero, zero, zero};
  vu i, j;
  std::memcpy(&i, a.ii + k, sizeof i);
  std::memcpy(&j, a.jj + k, sizeof j);
  constexpr std::size_t rec = sizeof(a.out[0]) / sizeof(double);  // doubles per PairForce record
  double* const out = reinterpret_cast<double*>(a.out);
  const vi bed32 = j >= a.n;
  const vl is_bed = __builtin_convertvector(bed32, vl);
  // Element offsets 3·slot into the Vec3 arrays; the lanes that do not use an array read its element 0.
  const vi i3 = reinterpret_cast<vi>(i * 3u);
  const vi j3 = reinterpret_cast<vi>(j * 3u) & ~bed32;
  const Slots si = slots(i3), sj = slots(j3);
  V3 pj = gather3(a.pos, sj);
  if (any(bed32)) pj = select(is_bed, gather3(a.bed, slots(reinterpret_cast<vi>((j - a.n) * 3u) & bed32)), pj);
  V3 d = gather3(a.pos, si) - pj;
  // min_image()
  d.x = d.x > 0.5 * lx ? d.x - lx : (d.x < -0.5 * lx ? d.x + lx : d.x);
  d.y = d.y > 0.5 * ly ? d.y - ly : (d.y < -0.5 * ly ? d.y + ly : d.y);
  const vd r2 = dot(d, d);
  const vl open = r2 >= one;  // not touching: all outputs zero, Δs_t dropped
  if (all(open)) {            // common in a dilute gas: only zeros and the energy of opening contacts (as below)
    if constexpr (Frictional) {
      if constexpr (Audit) {
        const V3 xi = load3(a.xi + k);
        const vd xi2 = dot(xi, xi);
        if (a.update) acc.d_coulomb = xi2 != zero ? acc.d_coulomb + 0.5 * f * p.kt * xi2 : acc.d_coulomb;
      }
      store3(a.xi + k, zero3);
    }
    std::memset(static_cast<void*>(a.out + k), 0, kW * sizeof(a.out[0]));
    std::memset(a.fn + k, 0, kW * sizeof(double));
    return;
  }
  acc.contacts -= ~open;
  const vd r = vsqrt(r2);
  const V3 nrm = (1.0 / r) * d;
  const vd delta = units::diameter - r;
  const vd m_eff = select(is_bed, m_bed, m_grain);
  const V3 vi_ = gather3(a.vel, si);
  const V3 v = select(is_bed, vi_, vi_ - gather3(a.vel, sj));
  const vd vn = dot(v, nrm);
  const vd fn = f * (p.kn * delta - m_eff * p.gamma_n * vn);                                       // Eq. 2
  acc.max_overlap = open ? acc.max_overlap : (acc.max_overlap < delta ? delta : acc.max_overlap);  // std::max
  [[maybe_unused]] V3 fdn;
  if constexpr (Audit) {
    const vd fdamp = -f * m_eff * p.gamma_n * vn;  // dashpot part of Eq. 2
    fdn = select(open, zero3, fdamp * nrm);
    acc.d_normal = open ? acc.d_normal : acc.d_normal - fdamp * vn * ddt;
    acc.elastic = open ? acc.elastic : acc.elastic + 0.5 * p.kn * delta * delta;
  }
  const vd fn_out = open ? zero : fn;
  std::memcpy(a.fn + k, &fn_out, sizeof fn_out);
  if constexpr (Frictional) {
    const V3 vt = v - vn * nrm;
    const V3 oi = gather3(a.omega, si);
    const V3 w = select(is_bed, radius * oi, radius * (oi + gather3(a.omega, sj)));
    const V3 vtr = vt - cross(w, nrm);  // relative surface velocity at the contact
    V3 xi = load3(a.xi + k);
    [[maybe_unused]] vd xi2_old, u_old;
    if constexpr (Audit) {
      xi2_old = dot(xi, xi);
      u_old = 0.5 * f * p.kt * xi2_old;  // spring energy of the previous step (f_old = f = 1)
    }
    // tangential_force(): Eq. 3 with the Coulomb cap
    if (a.update) xi = xi + dt * vtr;
    const vd xin = dot(xi, nrm);
    if (a.update) xi = xi - xin * nrm;
    const V3 damp = (m_eff * p.gamma_t) * vtr;
    V3 ft = -f * (p.kt * xi + damp);
    const vd ft2 = dot(ft, ft);
    const vd cap = p.mu * fabs(fn);
    const vl capped = ft2 > cap * cap;
    if (any(capped)) {  // a square root and two divisions saved where no contact of the group slides
      const vl xi_nonzero = dot(xi, xi) != zero;
      const V3 ft_capped = (cap / vsqrt(ft2)) * ft;
      ft = select(capped, select(xi_nonzero, ft_capped, zero3), ft);
      if (p.kt > 0) xi = select(capped & xi_nonzero, (-1.0 / p.kt) * ((1.0 / f) * ft_capped + damp), xi);
    }
    if constexpr (Audit) {  // energy terms
      const vd u_new = 0.5 * f * p.kt * dot(xi, xi);
      acc.elastic = open ? acc.elastic : acc.elastic + u_new;
      const vd lost = -dot(ft, vtr) * ddt - (a.update ? u_new - u_old : zero);
      const vl sliding = dot(ft, ft) >= cap * cap * (1 - 1e-12);
      acc.d_coulomb = ~open & sliding ? acc.d_coulomb + lost : acc.d_coulomb;
      acc.d_tangential = ~open & ~sliding ? acc.d_tangential + lost : acc.d_tangential;
      // An opening contact drops Δs_t and the spring energy 0.5 f_old k_t |Δs_t|² = u_old it stored.
      if (a.update) acc.d_coulomb = open & (xi2_old != zero) ? acc.d_coulomb + u_old : acc.d_coulomb;
    }
    store3(a.xi + k, select(open, zero3, xi));
    const V3 fp = select(open, zero3, fn * nrm + ft), tq = select(open, zero3, -radius * cross(nrm, ft));
    if constexpr (Audit) {
      const V3 ftan = select(open, zero3, ft);
      const vd rec12[12] = {fp.x, fp.y, fp.z, fdn.x, fdn.y, fdn.z, tq.x, tq.y, tq.z, ftan.x, ftan.y, ftan.z};
      store_records(out + rec * k, rec12);  // PairForce<true, true>: f, fdn, tq, ftan
    } else {
      const vd rec6[6] = {fp.x, fp.y, fp.z, tq.x, tq.y, tq.z};
      store_records(out + rec * k, rec6);  // PairForce<true, false>: f, tq
    }
  } else {
    const V3 fp = select(open, zero3, fn * nrm);
    if constexpr (Audit) {
      const vd rec6[6] = {fp.x, fp.y, fp.z, fdn.x, fdn.y, fdn.z};
      store_records(out + rec * k, rec6);  // PairForce<false, true>: f, fdn
    } else {
      store3(reinterpret_cast<Vec3*>(a.out + k), fp);  // PairForce<false, false>: f, kW contiguous Vec3
    }
  }
}

// Software prefetch of positions k … k + kLanes − 1, kPairPrefetch positions ahead of the kernel. The partners'
// positions, velocities and spins are read at scattered addresses, and the records and f_n are written to lines
// the cache does not hold; once the arrays outgrow the last-level cache
// (N = 200000: 565000 active pairs, 27 MB of records) each of these waits for memory, and the hardware
// prefetcher follows none of them far enough ahead (bench: dense200k 1.22e7 → 1.8e7 particle-steps/s, dense20k
// +5%). Prefetches change no result. always_inline: otherwise GCC takes this prefetch-only function for a const
// one and drops the calls.
constexpr std::size_t kPairPrefetch = 32;
template <bool Frictional, bool Audit>
[[gnu::always_inline]] inline void prefetch_pairs(const PairArgs<Frictional, Audit>& a, std::size_t k) {
  constexpr std::size_t bytes = kLanes * sizeof(a.out[0]);
  const char* o = reinterpret_cast<const char*>(a.out + k);
  for (std::size_t c = 0; c < bytes; c += 64) __builtin_prefetch(o + c, 1);
  __builtin_prefetch(a.fn + k, 1);
  for (std::size_t l = 0; l < kLanes; ++l) {
    const std::uint32_t j = a.jj[k + l];
    if (j < a.n) {
      __builtin_prefetch(a.pos + j);
      __builtin_prefetch(a.vel + j);
      if constexpr (Frictional) __builtin_prefetch(a.omega + j);
    }
  }
}

template <bool Frictional, bool Audit>
std::size_t hooke_pairs(const PairArgs<Frictional, Audit>& a, std::size_t k0, std::size_t k1, PairSums& ps) {
  constexpr std::size_t groups = kLanes / kW;  // sub-groups h of kW pairs per kLanes pairs
  Lanes acc[groups];
  for (std::size_t h = 0; h < groups; ++h) {
    if constexpr (Audit) {
      std::memcpy(&acc[h].elastic, ps.elastic + h * kW, sizeof(vd));
      std::memcpy(&acc[h].d_normal, ps.d_normal + h * kW, sizeof(vd));
      std::memcpy(&acc[h].d_tangential, ps.d_tangential + h * kW, sizeof(vd));
      std::memcpy(&acc[h].d_coulomb, ps.d_coulomb + h * kW, sizeof(vd));
    }
    acc[h].max_overlap = vd{} + ps.max_overlap;
    acc[h].contacts = vl{};
  }
  const std::size_t kend = k0 + (k1 - k0) / kLanes * kLanes;
  for (std::size_t k = k0; k < kend; k += kLanes) {
    if (k + kPairPrefetch + kLanes <= kend) prefetch_pairs(a, k + kPairPrefetch);
    for (std::size_t h = 0; h < groups; ++h) hooke_group<Frictional, Audit>(a, k + h * kW, acc[h]);
  }
  for (std::size_t h = 0; h < groups; ++h) {
    if constexpr (Audit) {
      std::memcpy(ps.elastic + h * kW, &acc[h].elastic, sizeof(vd));
      std::memcpy(ps.d_normal + h * kW, &acc[h].d_normal, sizeof(vd));
      std::memcpy(ps.d_tangential + h * kW, &acc[h].d_tangential, sizeof(vd));
      std::memcpy(ps.d_coulomb + h * kW, &acc[h].d_coulomb, sizeof(vd));
    }
    for (int l = 0; l < kW; ++l) {
      ps.contacts += acc[h].contacts[l];
      ps.max_overlap = std::max(ps.max_overlap, acc[h].max_overlap[l]);  // max: any order
    }
  }
  return kend;
}
