#include "dem/integrator.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string_view>

#include "dem/units.hpp"
#include "pair_kernels.hpp"

namespace dem {
namespace {

constexpr std::size_t kGrainBlock = pairs::kKeBlock;  // fixed summation blocks (KE, audit corrections)
constexpr std::size_t kPairBlock = 1024;              // a multiple of pairs::kLanes
constexpr std::size_t kParallelMin = 1024;            // grains below which step() runs serially
constexpr std::size_t kGatherBlock = kGrainBlock;     // grains per work item of the gather: a KE block (fused kick)
constexpr std::size_t kGrainChunk = 1024;             // grains per work item of steps 1–2 and 5
// Gather blocks per stage of the pipelined step (pipelined_step): 1024 grains and their ~4000 pairs, whose data
// and records stay in L2 from drift to gather; one block (256 grains) per stage cut the pair kernel's runs short.
constexpr std::size_t kPipeBlocks = 4;
static_assert(kPairBlock % pairs::kLanes == 0);

using pairs::PairSums;

// The kernel for options.pair_kernel on this CPU (see PairKernel); environment variable DEM_SIMD.
pairs::SimdPath choose_simd_path(PairKernel want) {
  using pairs::SimdPath;
  SimdPath path = SimdPath::avx512;
  if (want == PairKernel::automatic) {
    const char* env = std::getenv("DEM_SIMD");
    const std::string_view e = env ? env : "";
    if (e == "off" || e == "scalar") path = SimdPath::scalar;
    else if (e == "avx2") path = SimdPath::avx2;
  } else if (want == PairKernel::scalar) {
    path = SimdPath::scalar;
  } else if (want == PairKernel::avx2) {
    path = SimdPath::avx2;
  }
  return std::min(path, pairs::cpu_simd_path());
}

// Audit: the energy audit (integrator.hpp) is computed; without it the pair records, the gather and the KE loop
// carry only what the trajectory needs (pairs::PairForce), and the trajectory is bitwise the same.
template <bool Frictional, LawKind L, bool Audit>
class SimulationImpl final : public Simulation {
 public:
  SimulationImpl(const Scene& scene, State s, SimOptions o, const Carry* carry)
      : s_(std::move(s)), p_(scene.contact_params()), gravity_(o.gravity) {
    dt_ = scene.dt();
    skin_ = scene.skin;
    active_skin_min_ = active_skin_want_ = active_skin_ = std::min(o.active_skin, skin_);
    // At most skin/2 (a choice): the neighbour-list test is left out of step 2, and a step pipelined, only while the
    // active list's bound D + active_skin/2 stays below skin/2 (build_active), which leaves a wider list little room.
    active_skin_max_ = std::max(active_skin_min_, std::min(o.active_skin_max, 0.5 * skin_));
    active_hot_steps_ = o.active_hot_steps;
    pipeline_min_ = o.pipeline_min;
    n_ = static_cast<std::size_t>(s_.n);
    // Small systems run serially: a parallel region costs a futex round trip (~5 µs), more than the work.
    par_ = omp_get_max_threads() > 1 && n_ >= kParallelMin;
    sort_ = static_cast<std::int64_t>(n_) >= o.sort_min && n_ > 1;
    if constexpr (L == LawKind::hooke) {
      simd_ = choose_simd_path(o.pair_kernel);
      kernel_ = pairs::hooke_kernel<Frictional, Audit>(simd_);
      gather_ = pairs::gather_kernel<Frictional, Audit>(simd_);
    }
    grain_kernel_ = pairs::grain_kernel(choose_simd_path(o.pair_kernel));  // any law
    kick_ke_kernel_ = pairs::kick_ke_kernel(choose_simd_path(o.pair_kernel));
    force_.assign(n_, Vec3{});
    if constexpr (Frictional) {
      if (s_.omega.size() != n_) s_.omega.assign(n_, Vec3{});
      torque_.assign(n_, Vec3{});
      sort_history();
    } else {
      s_.omega.clear();
      s_.history = ContactHistory{};
    }
    if (carry) {
      // Resume: the list is rebuilt without wrapping positions (a wrap changes rounding downstream), from its
      // reference positions (the positions it was built from in the interrupted run, so the next rebuild happens
      // at the same step), and the carried forces used for the next half kick. Pair forces are re-evaluated only
      // for the contact report. Built from the reference positions, not the current ones, the list is the one
      // the interrupted run was using, pair for pair: a list of the current positions can hold other pairs near
      // the cutoff, which changes no force (they do not touch) but shifts the audit's lane sums (pair index mod
      // kLanes), so the elastic energy after the resume differed in its last bit until the next rebuild.
      {
        const std::vector<Vec3> now(s_.pos.begin(), s_.pos.end());
        assign_from(s_.pos, carry->pos_at_build);
        nl_.build(s_, skin_, false);  // positions only (neighbor.cpp); sets nl_.pos_at_build to the reference
        assign_from(s_.pos, now);
      }
      resize_pairs();
      if constexpr (Frictional) s_.history.rekey(nl_.keys);
      const State keep = s_;
      compute_forces(false);
      s_.history = keep.history;  // the setup evaluation may have applied the Coulomb reset
      history_in_state_ = true;   // (to its active copy too: re-read before the first step)
      xi_active_valid_ = false;
      s_.dissipated = keep.dissipated;
      assign_from(force_, carry->force);
      if constexpr (Frictional) assign_from(torque_, carry->torque);
    } else {
      rebuild();
      compute_forces(false);
    }
    ke_ = compute_ke();
  }

  void step() override {
    // Wall-clock split sampled every 16th step: clock reads can be system calls on virtual machines.
    using clock = std::chrono::steady_clock;
    const bool timed = (s_.step & 15) == 0;
    clock::time_point t0, t1, t2, t3;
    if (timed) t0 = clock::now();
    const double h = 0.5 * dt_;
    const double g = gravity_;
    const double inv_m = 1.0 / units::mass, inv_i = 1.0 / units::inertia;
    const double lim2 = 0.25 * skin_ * skin_, lim2_active = 0.25 * active_skin_ * active_skin_;
    // While the skin wanted is wider than SimOptions::active_skin, a list that has stood kActiveLong steps is rebuilt
    // now, narrower (adapt_active_skin): a pile that has come to rest would otherwise keep a wide list's extra pairs.
    if constexpr (!Audit)
      if (active_skin_want_ > active_skin_min_ && s_.step - active_built_step_ >= kActiveLong) active_stale_ = true;
    const bool skip_nl_test = !Audit && nl_test_bounded_ && !active_stale_;
    const pairs::GrainArgs ga{s_.pos.data(),
                              s_.vel.data(),
                              Frictional ? s_.omega.data() : nullptr,
                              force_.data(),
                              torque_.data(),
                              skip_nl_test ? nullptr : nl_.pos_at_build.data(),
                              Audit ? nullptr : pos_at_active_.data(),
                              h,
                              dt_,
                              h * g,
                              inv_m,
                              h * inv_i,
                              lim2,
                              lim2_active};
    // Without the audit, when the displacement bound proves that no list is due this step (bound_allows_pipeline),
    // steps 1–5 run as one pipelined sweep over the grains (pipelined_step): the same operations on the same
    // values, so the same bits, with each grain's data read from memory about once instead of three times.
    if constexpr (!Audit) {
      if (skip_nl_test && pipe_ready_ && bound_allows_pipeline()) {
        if constexpr (Frictional)
          if (!xi_active_valid_) load_xi_active();
        pipelined_step(ga);
        ke_ = sum_ke_blocks();
        advance_clock();
        if (timed) timing_.forces += 16 * std::chrono::duration<double>(clock::now() - t0).count();
        ++timing_.nl_tests_skipped;
        ++timing_.pipelined_steps;
        return;
      }
    }
    // 1. half kick, 2. drift (and the rebuild criteria: bit 0 the neighbour list, bit 1 the active list)
    int moved = grain_loop(ga, true);
    // The skipped neighbour-list test is done exactly once the active list's bound no longer holds (bit 1).
    if (skip_nl_test && (moved & 2) && nl_.needs_rebuild(s_, skin_)) moved |= 1;
    timing_.nl_tests_skipped += skip_nl_test;
    // Step 3 is timed whenever it builds a list (rare, and too uneven for 1-in-16 sampling: a relaxing pile
    // rebuilds every few tens of steps), and its checks are negligible when it builds none.
    bool builds = (moved & 1) != 0;
    if constexpr (!Audit) builds = builds || (moved & 2) || active_stale_;
    if (timed || builds) t1 = clock::now();
    // 3. neighbour list, and without the audit the active list
    if (moved & 1) rebuild();
    if constexpr (!Audit)
      if ((moved & 2) || active_stale_) {
        adapt_active_skin((moved & 2) != 0);
        build_active();
      }
    if (timed || builds) t2 = clock::now();
    if (builds) timing_.neighbor += std::chrono::duration<double>(t2 - t1).count();
    // 4. forces (without the audit: and step 5 block by block, see compute_forces)
    compute_forces(true, Audit ? nullptr : &ga);
    if (timed) t3 = clock::now();
    // 5. half kick (without the audit done in step 4, with the KE of each block)
    if constexpr (Audit) {
      grain_loop(ga, false);
      ke_ = compute_ke(true);
    } else {
      ke_ = sum_ke_blocks();
    }
    // 6.
    advance_clock();
    if (timed) {
      const auto t4 = clock::now();
      timing_.integration += 16 * std::chrono::duration<double>((t1 - t0) + (t4 - t3)).count();
      timing_.forces += 16 * std::chrono::duration<double>(t3 - t2).count();
    }
  }

  // The caller may change the state (history included): the active list's Δs_t is written back and re-read
  // before the next pair loop, and the neighbour-list test is done in full until the active list is rebuilt.
  State& state() override {
    history_to_state();
    xi_active_valid_ = false;
    nl_test_bounded_ = false;  // positions may be edited
    bound_u2_ = NAN;           // and velocities and forces: the pipeline's bound is unknown until the next step
    return s_;
  }
  const State& state() const override {
    history_to_state();
    return s_;
  }
  double kinetic_energy() const override { return ke_; }
  Energies energies() const override {
    Energies e;
    e.kinetic = ke_ * static_cast<double>(n_);
    e.elastic = elastic_;
    double pe = 0;
    for (const auto& p : s_.pos) pe += units::mass * gravity_ * p.z;
    e.potential = pe;
    e.dissipated = s_.dissipated.total();
    return e;
  }
  std::int64_t contact_count() const override { return contacts_; }
  double max_overlap() const override { return max_overlap_; }
  std::uint32_t max_overlap_grain() const override {
    for (std::size_t k = 0; k < nl_.size(); ++k)
      if (overlap_of(k) == max_overlap_) return s_.grain_of(nl_.i_of[k]);
    return 0;
  }
  double bed_force_z() const override {
    double f = 0;
    for (std::size_t k = 0; k < nl_.size(); ++k)
      if (nl_.j[k] >= n_) f += record(k).f.z;
    return f;
  }
  std::vector<Contact> contacts() const override {
    history_to_state();
    std::vector<Contact> out;
    for (std::size_t k = 0; k < nl_.size(); ++k) {
      const auto [d, r2] = separation(k);
      if (r2 >= 1.0) continue;
      const double r = std::sqrt(r2);
      Contact c;
      c.i = nl_.i_of[k];
      c.j = nl_.j[k];
      c.overlap = units::diameter - r;
      c.normal = (1.0 / r) * d;
      c.fn = fn_of(k);
      c.ft = record(k).f - c.fn * c.normal;
      if constexpr (Frictional) c.xi = s_.history.xi[k];
      // Report in grain numbers, (i < j), whatever the storage order.
      c.i = s_.grain_of(c.i);
      if (c.j < n_) {
        c.j = s_.grain_of(c.j);
        if (c.i > c.j) {
          std::swap(c.i, c.j);
          c.normal = -c.normal;
          c.ft = -c.ft;
          c.xi = -c.xi;
        }
      }
      out.push_back(c);
    }
    if (!s_.id.empty())
      std::sort(out.begin(), out.end(),
                [](const Contact& l, const Contact& r) { return l.i != r.i ? l.i < r.i : l.j < r.j; });
    return out;
  }
  const NeighborList& neighbors() const override { return nl_; }
  StepTiming timing() const override {
    StepTiming t = timing_;
    t.active_skin = Audit ? 0.0 : active_skin_;
    return t;
  }
  Carry carry() const override { return Carry{to_vector(force_), to_vector(torque_), to_vector(nl_.pos_at_build)}; }
  double dt() const override { return dt_; }
  bool frictional() const override { return Frictional; }
  bool energy_audit() const override { return Audit; }
  void rebuild_neighbors() override {
    const auto fp = out_;
    const auto fn = fn_;
    const auto old_keys = nl_.keys;
    const auto old_record_of = record_of_;
    rebuild(false);
    if constexpr (!Audit) build_active();  // records by position in the new active list
    // Carry the per-pair forces over too, so that contacts() still reports the last evaluation. Every touching pair
    // has a record before and after (without the audit: it is in both active lists).
    std::size_t a = 0;
    for (std::size_t b = 0; b < nl_.size(); ++b) {
      while (a < old_keys.size() && old_keys[a] < nl_.keys[b]) ++a;
      if (a < old_keys.size() && old_keys[a] == nl_.keys[b]) {
        const std::size_t from = Audit ? a : old_record_of[a], to = Audit ? b : record_of_[b];
        if (from < fn.size() && to < fn_.size()) {
          out_[to] = fp[from];
          fn_[to] = fn[from];
        }
      }
    }
  }
  void refresh_forces() override {
    rebuild();
    compute_forces(false);
    ke_ = compute_ke();
  }
  const char* pair_kernel() const override { return pairs::name(simd_); }

 private:
  std::pair<Vec3, double> separation(std::size_t k) const {
    const std::uint32_t i = nl_.i_of[k], a = nl_.j[k];
    const Vec3 pj = a < n_ ? s_.pos[a] : s_.bed[a - n_];
    const Vec3 d = min_image(s_.pos[i] - pj, s_.box);
    return {d, norm2(d)};
  }
  // The result record and f_n of pair k: indexed by pair with the audit, by active-list position without it (the
  // zero record, f_n = 0, for a pair outside the list).
  const pairs::PairForce<Frictional, Audit>& record(std::size_t k) const { return out_[Audit ? k : record_of_[k]]; }
  double fn_of(std::size_t k) const {
    const std::size_t r = Audit ? k : record_of_[k];
    return r < fn_.size() ? fn_[r] : 0.0;
  }
  double overlap_of(std::size_t k) const {
    const double r2 = separation(k).second;
    return r2 < 1.0 ? units::diameter - std::sqrt(r2) : 0.0;
  }

  // History read from a file may come in any order; rekey() needs it sorted by key.
  void sort_history() {
    auto& h = s_.history;
    std::vector<std::size_t> order(h.keys.size());
    for (std::size_t a = 0; a < order.size(); ++a) order[a] = a;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return h.keys[a] < h.keys[b]; });
    ContactHistory sorted;
    for (auto a : order) {
      sorted.keys.push_back(h.keys[a]);
      sorted.xi.push_back(h.xi[a]);
    }
    h = std::move(sorted);
  }

  void resize_pairs() {
    const std::size_t m = nl_.size();
    // The last record stays zero (pairs::gather_list). Without the audit, records by active position (build_active).
    if constexpr (Audit) out_.assign(m + 1, {});
    // The SIMD gather pays where rows are long (dense piles); with few pairs per grain (a falling gas) it costs
    // more than the scalar one (same results). Without the audit: decided on the active list (build_active).
    use_gather_ = Audit && gather_ && m >= 2 * n_;
    if (use_gather_) pairs::gather_list(nl_, n_, gather_list_, gather_start_, par_);
    active_stale_ = true;
    if constexpr (Audit) fn_.assign(m, 0.0);
    if constexpr (Audit) {
      fdn_grain_.assign(n_, Vec3{});
      if constexpr (Frictional) ftan_grain_.assign(n_, Vec3{});
    }
    sums_.assign((m + kPairBlock - 1) / kPairBlock, PairSums{});
  }

  void rebuild(bool allow_sort = true) {
    history_to_state();  // the sort and rekey() work on the State's history
    xi_active_valid_ = false;
    if (sort_ && allow_sort) sort_grains();
    nl_.build(s_, skin_, true);
    resize_pairs();
    if constexpr (Frictional) s_.history.rekey(nl_.keys);
  }

  // Renumbers the storage slots in cell order (z-major, cells of side ≥ 1 + skin), so that neighbours sit
  // close in memory. Depends on positions only (deterministic, thread-count independent). Everything indexed by
  // slot moves with the grain; the history keys are re-mapped (ξ_ji = −ξ_ij when a pair's order flips).
  void sort_grains() {
    const std::vector<std::uint64_t> key = cell_order_keys(s_, skin_);
    std::vector<std::uint32_t> order(n_);  // new slot → old slot
    // By key, ties (same cell) by old slot: a total order, so the sort is deterministic. A counting sort over the
    // cells (stable: old slots in increasing order within a cell) is that order in O(N + cells); a grain flung far
    // above the pile makes the cell range huge, and then the comparison sort does it.
    const std::uint64_t kmax = n_ > 0 ? *std::max_element(key.begin(), key.end()) : 0;
    if (kmax < 8 * static_cast<std::uint64_t>(n_) + 4096) {
      std::vector<std::uint32_t> at(kmax + 2, 0);
      for (std::size_t i = 0; i < n_; ++i) ++at[key[i] + 1];
      for (std::uint64_t k = 0; k <= kmax; ++k) at[k + 1] += at[k];
      for (std::size_t i = 0; i < n_; ++i) order[at[key[i]]++] = static_cast<std::uint32_t>(i);
    } else {
      for (std::size_t i = 0; i < n_; ++i) order[i] = static_cast<std::uint32_t>(i);
      std::sort(order.begin(), order.end(),
                [&](std::uint32_t a, std::uint32_t c) { return key[a] != key[c] ? key[a] < key[c] : a < c; });
    }
    bool identity = true;
    for (std::size_t i = 0; i < n_ && identity; ++i) identity = order[i] == i;
    if (identity) return;
    std::vector<std::uint32_t> inv(n_);
    for (std::size_t i = 0; i < n_; ++i) inv[order[i]] = static_cast<std::uint32_t>(i);
    auto permute = [&](auto& v) {
      if (v.size() != n_) return;
      auto old = v;
      for (std::size_t i = 0; i < n_; ++i) v[i] = old[order[i]];
    };
    if (s_.id.empty()) {
      s_.id.resize(n_);
      for (std::size_t i = 0; i < n_; ++i) s_.id[i] = static_cast<std::uint32_t>(i);
    }
    permute(s_.pos);
    permute(s_.vel);
    permute(s_.omega);
    permute(s_.id);
    permute(force_);
    permute(torque_);
    permute(nl_.pos_at_build);
    if constexpr (Frictional) {
      auto& hist = s_.history;
      std::vector<std::pair<std::uint64_t, Vec3>> moved;
      moved.reserve(hist.keys.size());
      for (std::size_t k = 0; k < hist.keys.size(); ++k) {
        if (norm2(hist.xi[k]) == 0.0) continue;  // only touching pairs carry history
        auto a = static_cast<std::uint32_t>(hist.keys[k] >> 32), c = static_cast<std::uint32_t>(hist.keys[k]);
        a = inv[a];
        Vec3 xi = hist.xi[k];
        if (c < n_) {
          c = inv[c];
          if (a > c) {
            std::swap(a, c);
            xi = -xi;
          }
        }
        moved.emplace_back(ContactHistory::key(a, c), xi);
      }
      std::sort(moved.begin(), moved.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
      hist.keys.clear();
      hist.xi.clear();
      for (const auto& [k, xi] : moved) {
        hist.keys.push_back(k);
        hist.xi.push_back(xi);
      }
    }
  }

  // The active skin of the next active list, from how the last one ended (no audit). One that a grain's displacement
  // ended within kActiveShort steps (a falling or landing pile: grains at up to ~10 √(gd) cross active_skin/2 =
  // 0.005 d in a few steps, and a build costs more than a step's pair loop) is followed by one twice as wide, up to
  // SimOptions::active_skin_max; one that something else ended (a neighbour-list rebuild), or that stood kActiveLong
  // steps, by one half as wide, down to SimOptions::active_skin: its width was not what limited it, and a wider list
  // only adds pairs to every step (dense20k and relax20k, 1 thread: 2–4% slower at 0.02 d, 9% at 0.04 d). Counted in
  // steps, so the same at any thread count; and the trajectory does not depend on the skin at all (build_active),
  // only the time does. build_active then narrows it to what keeps the neighbour-list test bounded.
  static constexpr std::int64_t kActiveShort = 16, kActiveLong = 256;
  void adapt_active_skin(bool expired) {
    const std::int64_t life = s_.step - active_built_step_;
    if (expired && life < kActiveShort) active_skin_want_ = std::min(2 * active_skin_want_, active_skin_max_);
    else if (!expired || life >= kActiveLong) active_skin_want_ = std::max(0.5 * active_skin_want_, active_skin_min_);
  }

  // The active list (no-audit variant only): the pairs of the neighbour list closer than d + active_skin when it
  // is built. Until some grain has moved more than active_skin/2 since then, no other pair can touch, so the pair
  // loop can skip them: what it would compute for them is what they get here, the zero record (f = 0, torque 0,
  // f_n = 0) and Δs_t = 0 (an open contact). So the trajectory does not depend on when the list is built (a resumed
  // run may build it at other steps): it is bitwise the audited run's (tests/sim/test_simd.cpp, AuditOff). Records
  // are by position in the list, so the pair loop stores them contiguously and the gather reads only these. Built
  // from positions only: the same whatever the thread count. Rebuilt in step 3 and whenever the neighbour list
  // changed.
  void build_active() {
    history_to_state();
    const std::size_t m = nl_.size();
    // Positions are kept in 32 bits (record_of_) and the gather list's entries below 2^30 (pairs::kRev).
    if (m >= pairs::kRev) throw std::length_error("neighbour list too long for the active list (>= 2^30 pairs)");
    // D² = max_i |x_i − pos_at_build_i|², computed once, when first asked for: by a skin wider than
    // SimOptions::active_skin (adapt_active_skin), allowed only where the neighbour-list test stays bounded with it
    // (D + active_skin/2 below skin/2, with a margin of 1e-6 relative, more than the bound's own), and by that bound
    // (below, without hot grains).
    const bool have_d = nl_.pos_at_build.size() == n_;
    double d2 = -1;
    auto max_d2 = [&] {
      if (d2 < 0) {
        const Vec3* const at_build = nl_.pos_at_build.data();
        double m2 = 0;
#pragma omp parallel for schedule(static) reduction(max : m2) if (par_)
        for (std::size_t i = 0; i < n_; ++i) m2 = std::max(m2, norm2(s_.pos[i] - at_build[i]));
        d2 = m2;
      }
      return d2;
    };
    active_skin_ = active_skin_min_;
    if (have_d && active_skin_want_ > active_skin_min_)
      active_skin_ = std::clamp((skin_ - 2 * std::sqrt(max_d2())) * (1 - 1e-6), active_skin_min_, active_skin_want_);
    // A 1e-9 d margin over the displacement bound, for the rounding of both distance tests.
    const double c = 1.0 + active_skin_ + 1e-9, c2 = c * c;
    // Two passes over fixed chunks of the list (which pairs are in, then where they go), so the list is the same
    // whatever the thread count.
    constexpr std::size_t chunk = 4096;
    const std::size_t nchunks = (m + chunk - 1) / chunk;
    // Hot grains (SimOptions::active_hot_steps): |v| δt active_hot_steps > active_skin/2. Every pair with a hot
    // grain is listed, so the list stays a superset of the touching pairs however far a hot grain moves while the
    // neighbour list holds; the extra pairs are apart, add exact zeros to the gather and change no result.
    std::size_t nhot = 0;
    if (active_hot_steps_ > 0) {
      const double v_hot = 0.5 * active_skin_ / (active_hot_steps_ * dt_), v_hot2 = v_hot * v_hot;
      hot_.resize(n_);
#pragma omp parallel for schedule(static) reduction(+ : nhot) if (par_)
      for (std::size_t i = 0; i < n_; ++i) {
        hot_[i] = norm2(s_.vel[i]) > v_hot2 ? 1 : 0;
        nhot += hot_[i];
      }
    }
    // Only a few hot grains in a slow pile pay: when more than 1/16 of the grains are fast (a falling gas), listing
    // all their pairs and testing the neighbour list in full every step cost more than the rebuilds they spare.
    if (nhot > n_ / 16) nhot = 0;
    const std::uint8_t* const hot = hot_.data();
    const std::uint32_t* const ii = nl_.i_of.data();
    const std::uint32_t* const jj = nl_.j.data();
    const auto nn = static_cast<std::uint32_t>(n_);
    record_of_.resize(m);
    std::vector<std::uint32_t> start(nchunks + 1, 0);  // first position of each chunk
#pragma omp parallel for schedule(static) if (par_)
    for (std::size_t b = 0; b < nchunks; ++b) {
      std::uint32_t count = 0;
      for (std::size_t k = b * chunk; k < std::min(m, (b + 1) * chunk); ++k) {
        const bool in = (nhot > 0 && (hot[ii[k]] || (jj[k] < nn && hot[jj[k]]))) || separation(k).second < c2;
        record_of_[k] = in ? 0 : kNoRecord;
        count += in;
      }
      start[b + 1] = count;
    }
    for (std::size_t b = 0; b < nchunks; ++b) start[b + 1] += start[b];
    const std::uint32_t na = start[nchunks];
    active_.resize(na);
    active_i_.resize(na);
    active_j_.resize(na);
#pragma omp parallel for schedule(static) if (par_)
    for (std::size_t b = 0; b < nchunks; ++b) {
      std::uint32_t p = start[b];
      for (std::size_t k = b * chunk; k < std::min(m, (b + 1) * chunk); ++k) {
        if (record_of_[k] == kNoRecord) {
          record_of_[k] = na;  // the zero record
          if constexpr (Frictional) s_.history.xi[k] = Vec3{};
        } else {
          record_of_[k] = p;
          active_[p] = static_cast<std::uint32_t>(k);
          active_i_[p] = nl_.i_of[k];
          active_j_[p] = nl_.j[k];
          ++p;
        }
      }
    }
    if constexpr (Frictional) {
      xi_active_.resize(na);
      load_xi_active();
    }
    // Records by position; the last one (for pairs outside the list) stays zero.
    out_.assign(na + 1, {});
    fn_.assign(na, 0.0);
    pos_at_active_ = s_.pos;
    // A hot grain's reference is NaN: the displacement test of steps 1–2 (|x − x_ref|² > lim², an ordered
    // comparison in the scalar and the SIMD loops) is false for it, so it never triggers a rebuild of this list.
    if (nhot > 0)
      for (std::size_t i = 0; i < n_; ++i)
        if (hot[i]) pos_at_active_[i] = Vec3{NAN, NAN, NAN};
    // Until the active list is due again, every grain is within active_skin/2 of pos_at_active_, so within
    // D + active_skin/2 of the neighbour list's reference, D = max_i |pos_at_active_i − pos_at_build_i|. Where that
    // is below skin/2, the neighbour-list test of steps 1–2 cannot be true and is skipped (one stream fewer in the
    // loop): a relative margin of 1e-9 covers the rounding of all three distances, so the rebuild steps, and the
    // trajectory, are those of the full test. Hot grains have no such bound: with any, the test is done in full.
    if (have_d && nhot == 0) {  // pos_at_active_ = s_.pos here
      const double bound = std::sqrt(max_d2()) + 0.5 * active_skin_;
      nl_test_bounded_ = bound * (1 + 1e-9) < 0.5 * skin_;
    } else {
      nl_test_bounded_ = false;
    }
    use_gather_ = gather_ && active_.size() >= 2 * n_;
    if (use_gather_)
      pairs::gather_list_active(active_i_.data(), active_j_.data(), na, n_, gather_list_, gather_start_, scratch_);
    build_pipeline(nhot);
    bound_d2_ = 0;  // every grain is at its reference now
    active_stale_ = false;
    active_built_step_ = s_.step;
    ++timing_.active_builds;
  }

  // The schedule of pipelined_step for the active list just built (no audit). Needs grains in cell order (so that
  // a pair's two grains are close in storage order), no hot grains (whose pairs are not displacement-bounded), at
  // least as many listed pairs as grains (a pile, not a gas), and every pair (i, j) with i < j (the half list). Per
  // gather block b of kGatherBlock grains [g0, g1):
  //   drift_need_[b]   grains [0, drift_need_[b]) are drifted before the pairs of rows [g0, g1) are computed:
  //                    g1 and every partner j of rows below g1 (a running maximum);
  //   gather_low_[b]   the lowest i of a pair (i, j) with j in the block, or g0 (a block whose partners start in
  //                    an earlier thread's range waits for that range's sweep).
  // Since i < j, all pairs of a block's grains are in its own rows or earlier ones.
  // The blocks are split into one range per thread with about equal pairs + grains; each range's head zone
  // [g0, head) (the partners of earlier ranges' rows) must lie inside it.
  void build_pipeline(std::size_t nhot) {
    pipe_ready_ = false;
    if constexpr (!Audit) {
      if (!sort_ || nhot > 0 || static_cast<std::int64_t>(n_) < pipeline_min_) return;
      const std::size_t na = active_.size(), nb = (n_ + kGatherBlock - 1) / kGatherBlock;
      // A gas (fewer listed pairs than grains) rebuilds its active list every few steps and its steps are cheap
      // grain loops: there this schedule's cost is not repaid (bench dilute20k, 1 thread: 10% slower with it).
      if (na < n_) return;
      const auto nn = static_cast<std::uint32_t>(n_);
      block_pairs_.assign(nb + 1, 0);
      for (std::size_t p = 0; p < na; ++p) {
        if (p > 0 && active_i_[p] < active_i_[p - 1]) return;           // not in row order
        if (active_j_[p] < nn && active_j_[p] <= active_i_[p]) return;  // not a half list
        ++block_pairs_[active_i_[p] / kGatherBlock + 1];
      }
      for (std::size_t b = 0; b < nb; ++b) block_pairs_[b + 1] += block_pairs_[b];
      drift_need_.assign(nb, 0);
      gather_low_.assign(nb, 0);
      std::uint32_t run = 0;
      for (std::size_t b = 0; b < nb; ++b) {
        const auto g0 = static_cast<std::uint32_t>(b * kGatherBlock);
        run = std::max(run, static_cast<std::uint32_t>(std::min(n_, (b + 1) * kGatherBlock)));
        for (std::uint32_t p = block_pairs_[b]; p < block_pairs_[b + 1]; ++p)
          if (active_j_[p] < nn) run = std::max(run, active_j_[p] + 1);
        drift_need_[b] = run;
        gather_low_[b] = g0;
      }
      for (std::size_t p = 0; p < na; ++p) {
        const std::uint32_t j = active_j_[p];
        if (j >= nn) continue;
        const std::size_t b = j / kGatherBlock;
        gather_low_[b] = std::min(gather_low_[b], active_i_[p]);
      }
      const std::size_t nt = par_ ? static_cast<std::size_t>(omp_get_max_threads()) : 1;
      if (nb < 2 * nt) return;
      // A block's work: its rows' pairs and its grains.
      auto cost = [&](std::size_t b) {
        return static_cast<double>(block_pairs_[b + 1] - block_pairs_[b]) +
               static_cast<double>(std::min(n_, (b + 1) * kGatherBlock) - b * kGatherBlock);
      };
      double total = 0;
      for (std::size_t b = 0; b < nb; ++b) total += cost(b);
      pipe_ranges_.assign(nt, PipeRange{});
      std::size_t b = 0;
      double acc = 0;
      for (std::size_t t = 0; t < nt; ++t) {
        PipeRange& r = pipe_ranges_[t];
        r.b0 = b;
        const double goal = total * static_cast<double>(t + 1) / static_cast<double>(nt);
        while (b < nb && (t + 1 == nt || acc < goal)) acc += cost(b++);
        r.b1 = b;
        if (r.b1 <= r.b0) return;
        const std::size_t g0 = r.b0 * kGatherBlock, g1 = std::min(n_, r.b1 * kGatherBlock);
        r.head = r.b0 == 0 ? g0 : std::max<std::size_t>(g0, drift_need_[r.b0 - 1]);
        if (r.head > g1) return;  // an earlier range's partners reach past this one
      }
      pipe_deferred_.clear();
      for (const PipeRange& r : pipe_ranges_)
        for (std::size_t c = r.b0; c < r.b1; ++c)
          if (gather_low_[c] < r.b0 * kGatherBlock) pipe_deferred_.push_back(c);
      pipe_ready_ = true;
    }
  }

  // Steps 1–5 of one step without the audit, as a sweep over the gather blocks instead of three passes over all
  // grains (step(); the caller has checked bound_allows_pipeline, so no list is due). Per thread, over its range in
  // stages of kPipeBlocks blocks: drift (steps 1–2) the grains up to drift_need_ of the stage's last block, compute
  // the pairs of the stage's rows (step 4), then gather and kick its blocks (step 5), whose pairs are all done then
  // (i < j). Every grain is drifted before
  // any pair reads it, and gathered and kicked only after the last pair that reads its velocity, so each quantity
  // is computed from the same values by the same operations as in the three passes: the same bits, at any thread
  // count. With T threads: phase 1, each range drifts its head zone (the partners of earlier ranges' rows);
  // phase 2, the sweep, leaving out the blocks with partners in an earlier range; phase 3, those blocks. The
  // sweep keeps a few thousand grains and their pair records in cache between drift, pairs and gather (the
  // working set of a pile of 2e5 grains is ~5x the last-level cache).
  void pipelined_step(const pairs::GrainArgs& ga) {
    if constexpr (!Audit) {
      const pairs::PairArgs<Frictional, Audit> args = pair_args(true);
      pairs::GatherArgs<Frictional, Audit> g = gather_args();
      const pairs::GatherKernel<Frictional, Audit> gather = use_gather_ ? gather_ : nullptr;
      const std::size_t nb = (n_ + kGatherBlock - 1) / kGatherBlock;
      ke_blocks_.resize(nb);
      u2_blocks_.resize(nb);
      g.u2_next = u2_blocks_.data();  // the SIMD gather's kick and gather_block's scalar one
      if (gather) {
        g.kick = &ga;
        g.ke = ke_blocks_.data();
      }
      const pairs::HookeKernel<Frictional, Audit> kernel = kernel_;
      const pairs::GrainKernel grains = grain_kernel_;
      const std::size_t nt = pipe_ranges_.size();
      std::int64_t contacts = 0;
      double max_overlap = 0, d2 = 0, u2 = 0;
      int moved = 0;
      // Ranges are dealt to the threads in turn (one each unless the runtime gives fewer threads than asked for);
      // each phase does all of a thread's ranges, and a barrier ends it.
#pragma omp parallel num_threads(nt) reduction(+ : contacts) reduction(max : max_overlap, d2, u2) \
    reduction(| : moved) if (nt > 1)
      {
        const std::size_t t0 = static_cast<std::size_t>(omp_get_thread_num());
        const std::size_t stride = static_cast<std::size_t>(omp_get_num_threads());
        auto drift = [&](std::size_t a, std::size_t e) {
          if (a >= e) return;
          moved |= grains ? grains(ga, true, a, e, &d2) : pairs::scalar_grains(ga, true, a, e, &d2);
        };
        auto gather_kick = [&](std::size_t b) {
          const std::size_t i0 = b * kGatherBlock, i1 = std::min(n_, i0 + kGatherBlock);
          u2_blocks_[b] = 0;
          gather_block(g, gather, &ga, i0, i1);
          u2 = std::max(u2, u2_blocks_[b]);
        };
        // Phase 1: the head zones, which earlier ranges' rows read.
        for (std::size_t t = t0; t < nt; t += stride) drift(pipe_ranges_[t].b0 * kGatherBlock, pipe_ranges_[t].head);
#pragma omp barrier
        // Phase 2: the sweep.
        PairSums ps;
        for (std::size_t t = t0; t < nt; t += stride) {
          const PipeRange& r = pipe_ranges_[t];
          const std::size_t g0 = r.b0 * kGatherBlock, g1 = std::min(n_, r.b1 * kGatherBlock);
          std::size_t drifted = r.head;
          for (std::size_t b = r.b0; b < r.b1; b += kPipeBlocks) {
            const std::size_t be = std::min(r.b1, b + kPipeBlocks);
            const std::size_t need = std::min<std::size_t>(drift_need_[be - 1], g1);
            drift(drifted, need);
            drifted = std::max(drifted, need);
            const std::size_t k0 = block_pairs_[b], k1 = block_pairs_[be];
            const std::size_t k = kernel ? kernel(args, k0, k1, ps) : k0;
            pairs::scalar_pairs<Frictional, L, Audit>(args, k, k1, ps);
            // Every pair of a block's grains is in its rows or earlier ones (i < j): all done now.
            for (std::size_t c = b; c < be; ++c)
              if (gather_low_[c] >= g0) gather_kick(c);  // else phase 3
          }
        }
        contacts += ps.contacts;
        max_overlap = std::max(max_overlap, ps.max_overlap);
#pragma omp barrier
        // Phase 3: the blocks with partners in earlier ranges, whose pairs are all done now, dealt to the threads in
        // turn (they would otherwise all fall to the ranges after the first).
        for (std::size_t k = t0; k < pipe_deferred_.size(); k += stride) gather_kick(pipe_deferred_[k]);
      }
      // The bound proved that no list is due; the drift's own tests must agree.
      if (moved != 0) throw std::logic_error("pipelined step: a list became due against the displacement bound");
      if constexpr (Frictional) history_in_state_ = false;
      contacts_ = contacts;
      max_overlap_ = max_overlap;
      bound_d2_ = d2;
      bound_u2_ = u2;
    }
  }

  // Step 4. With `kick` (no audit, update), also step 5: each block of kGrainBlock grains gets its half kick and
  // KE (ke_blocks_, pairs::KeLanes within the block) right after its forces are summed, while they are in L1 and
  // on the thread that summed them (the KE's blocks and adds are those of compute_ke).
  void compute_forces(bool update, const pairs::GrainArgs* kick = nullptr) {
    if constexpr (!Audit) {
      if (active_stale_) build_active();
      if constexpr (Frictional)
        if (!xi_active_valid_) load_xi_active();
    }
    // With the audit every pair of the list in order (its energy sums depend on the pair index); without it the
    // active list.
    const std::size_t m = Audit ? nl_.size() : active_.size();
    const pairs::PairArgs<Frictional, Audit> args = pair_args(update);
    const std::size_t nblocks = (m + kPairBlock - 1) / kPairBlock;
    PairSums* sums = sums_.data();
    const pairs::HookeKernel<Frictional, Audit> kernel = kernel_;
#pragma omp parallel for schedule(static) if (par_)
    for (std::size_t b = 0; b < nblocks; ++b) {
      PairSums ps;
      const std::size_t k0 = b * kPairBlock, kend = std::min(m, k0 + kPairBlock);
      // The SIMD kernel does whole groups of pairs::kLanes pairs, the scalar one the rest (same results).
      const std::size_t k = kernel ? kernel(args, k0, kend, ps) : k0;
      pairs::scalar_pairs<Frictional, L, Audit>(args, k, kend, ps);
      sums[b] = ps;
    }
    pairs::PairTotals total;
    for (std::size_t b = 0; b < nblocks; ++b) {
      const pairs::PairTotals t = pairs::reduce(sums[b]);
      total.elastic += t.elastic;
      total.d_normal += t.d_normal;
      total.d_tangential += t.d_tangential;
      total.d_coulomb += t.d_coulomb;
      total.contacts += t.contacts;
      total.max_overlap = std::max(total.max_overlap, t.max_overlap);
    }
    if constexpr (!Audit && Frictional) history_in_state_ = false;  // the pair loop updated the active copy
    contacts_ = total.contacts;
    max_overlap_ = total.max_overlap;
    if constexpr (Audit) {
      elastic_ = total.elastic;
      s_.dissipated.normal_dashpot += total.d_normal;
      s_.dissipated.tangential_dashpot += total.d_tangential;
      s_.dissipated.coulomb += total.d_coulomb;
    }
    // Deterministic gather (pairs::scalar_gather).
    pairs::GatherArgs<Frictional, Audit> g = gather_args();
    const pairs::GatherKernel<Frictional, Audit> gather = use_gather_ ? gather_ : nullptr;
    const std::size_t ngb = (n_ + kGatherBlock - 1) / kGatherBlock;
    // Step 5 in the gather: inside the SIMD gather, or after each block of the scalar one (kGatherBlock =
    // kGrainBlock: one KE block per gather block either way).
    const bool kicked = update && kick;
    if (kicked) ke_blocks_.resize(ngb);
    // Without the audit, the kicked blocks also give the next drift's largest speed (bound_allows_pipeline).
    const bool track = !Audit && kicked && pipe_ready_;
    if (track) {
      u2_blocks_.assign(ngb, 0.0);
      g.u2_next = u2_blocks_.data();
    }
    if (gather && kicked) {
      g.kick = kick;
      g.ke = ke_blocks_.data();
    }
#pragma omp parallel for schedule(static) if (par_)
    for (std::size_t b = 0; b < ngb; ++b)
      gather_block(g, gather, kicked ? kick : nullptr, b * kGatherBlock, std::min(n_, (b + 1) * kGatherBlock));
    if (track) {
      double u2 = 0;
      for (std::size_t b = 0; b < ngb; ++b) u2 = std::max(u2, u2_blocks_[b]);
      bound_u2_ = u2;
    } else {
      bound_u2_ = NAN;
    }
  }

  // Forces and torques of grains [i0, i1) (one gather block), and with `kick` their step 5 and KE block: in the SIMD
  // gather (g.kick set by the caller) or after the scalar one.
  void gather_block(const pairs::GatherArgs<Frictional, Audit>& g, pairs::GatherKernel<Frictional, Audit> gather,
                    const pairs::GrainArgs* kick, std::size_t i0, std::size_t i1) {
    if (gather) {
      gather(g, i0, i1);
      return;
    }
    pairs::scalar_gather<Frictional, Audit>(g, i0, i1);
    if (kick) {
      const std::size_t b = i0 / kGatherBlock;
      double* const u2 = g.u2_next ? g.u2_next + b : nullptr;
      ke_blocks_[b] = kick_ke_kernel_ ? kick_ke_kernel_(*kick, i0, i1, u2) : pairs::scalar_kick_ke(*kick, i0, i1, u2);
    }
  }

  pairs::PairArgs<Frictional, Audit> pair_args(bool update) {
    return {Audit ? nl_.i_of.data() : active_i_.data(),
            Audit ? nl_.j.data() : active_j_.data(),
            s_.pos.data(),
            s_.vel.data(),
            s_.omega.data(),
            s_.bed.data(),
            static_cast<std::uint32_t>(n_),
            s_.box,
            p_,
            dt_,
            update,
            out_.data(),
            fn_.data(),
            Audit ? s_.history.xi.data() : xi_active_.data()};
  }
  pairs::GatherArgs<Frictional, Audit> gather_args() {
    return {out_.data(),          Audit ? nullptr : record_of_.data(),
            nl_.row_start.data(), nl_.rev_start.data(),
            nl_.rev_pair.data(),  nl_.rev_pair.size(),
            gather_list_.data(),  gather_start_.data(),
            force_.data(),        fdn_grain_.data(),
            torque_.data(),       ftan_grain_.data()};
  }

  // Without the audit the pair loop reads and writes Δs_t by active-list position (contiguous vectors instead of
  // per-lane gathers and scatters), in xi_active_: a copy of the State's Δs_t of the listed pairs (the others are
  // zero: build_active). The State's copy is brought up to date before anything reads it (state(), contacts(),
  // the list rebuilds), and the active copy re-read after anything may have changed the State's.
  void load_xi_active() {
    if constexpr (!Audit && Frictional) {
      for (std::size_t p = 0; p < active_.size(); ++p) xi_active_[p] = s_.history.xi[active_[p]];
      xi_active_valid_ = true;
      history_in_state_ = true;
    }
  }
  void history_to_state() const {
    if constexpr (!Audit && Frictional) {
      if (history_in_state_) return;
      // Logically const: the State is given the values it stands for.
      Vec3* xi = const_cast<Vec3*>(s_.history.xi.data());
      for (std::size_t p = 0; p < active_.size(); ++p) xi[active_[p]] = xi_active_[p];
      history_in_state_ = true;
    }
  }

  // Steps 1–2 (drift) or 5 over all grains (pairs::scalar_grains), in fixed chunks; returns the rebuild bits.
  // Without the audit the drift also gives the largest |x − x_active|² (bound_d2_, for bound_allows_pipeline).
  int grain_loop(const pairs::GrainArgs& a, bool drift) {
    const std::size_t nchunks = (n_ + kGrainChunk - 1) / kGrainChunk;
    const pairs::GrainKernel kernel = grain_kernel_;
    const bool track = !Audit && drift && pipe_ready_ && a.pos_at_active;
    int moved = 0;
    double d2 = 0;
#pragma omp parallel for schedule(static) reduction(| : moved) reduction(max : d2) if (par_)
    for (std::size_t c = 0; c < nchunks; ++c) {
      const std::size_t i0 = c * kGrainChunk, i1 = std::min(n_, i0 + kGrainChunk);
      double* const d2p = track ? &d2 : nullptr;
      moved |= kernel ? kernel(a, drift, i0, i1, d2p) : pairs::scalar_grains(a, drift, i0, i1, d2p);
    }
    if (drift) bound_d2_ = track ? d2 : NAN;
    return moved;
  }

  // Whether the coming step can be pipelined: every grain then moves at most D + δt U from its active-list reference,
  // D² = bound_d2_ (largest |x − x_active|² after the last drift, 0 after a build) and U² = bound_u2_ (largest
  // |v_half|² of the coming drift, from the last kick), and where that is below active_skin/2 neither list is due
  // (the neighbour-list test is then skipped as well: skip_nl_test). The relative margin 1e-9 and the absolute
  // 1e-12 d cover the rounding of the drift and of the distance test (positions are O(10²) d, ulp ~ 1e-14 d).
  // NaN (unknown: after the setup evaluation, a state edit, a step that was not tracked) is never allowed.
  bool bound_allows_pipeline() const {
    const double b = std::sqrt(bound_d2_) + dt_ * std::sqrt(bound_u2_);
    return b * (1 + 1e-9) + 1e-12 < 0.5 * active_skin_;
  }

  // Step 6 (both paths of step()).
  void advance_clock() {
    ++s_.step;
    s_.time = static_cast<double>(s_.step) * dt_;
    ++timing_.steps;
  }

  // The blocks' KE sums in ke_blocks_ (step 5 in the gather, compute_forces), in block order; mean per grain.
  double sum_ke_blocks() const {
    const std::size_t nblocks = (n_ + kGrainBlock - 1) / kGrainBlock;
    double total = 0;
    for (std::size_t b = 0; b < nblocks; ++b) total += ke_blocks_[b];
    return n_ > 0 ? total / static_cast<double>(n_) : 0.0;
  }

  // Mean KE per grain at full-step velocities. With `audit`, also completes the dissipation of this step:
  // the pair loop integrated the dashpot work with half-step velocities, F·v(t+δt/2) δt; the work the
  // integrator actually does is F·v(t+δt) δt to second order, and v(t+δt) − v(t+δt/2) = (δt/2) a, so the
  // missing part is δt (δt/2) Σ_grains a·F_d (+ α·τ for the tangential force). Summed per grain here. Without
  // the audit (Audit = false) `audit` is ignored; the KE sum is the same sequence of adds either way.
  double compute_ke(bool audit = false) {
    const std::size_t nblocks = (n_ + kGrainBlock - 1) / kGrainBlock;
    ke_blocks_.resize(3 * nblocks);
    double* partial = ke_blocks_.data();
    const double inv_m = 1.0 / units::mass, inv_i = 1.0 / units::inertia, g = gravity_;
#pragma omp parallel for schedule(static) if (par_)
    for (std::size_t b = 0; b < nblocks; ++b) {
      pairs::KeLanes ke;
      double corr_n = 0, corr_t = 0;
      const std::size_t end = std::min(n_, (b + 1) * kGrainBlock);
      for (std::size_t i = b * kGrainBlock; i < end; ++i) {
        ke.add(i, s_.vel[i]);
        if constexpr (Frictional) ke.add_spin(i, s_.omega[i]);
        if constexpr (Audit) {
          if (audit) {
            Vec3 a = inv_m * force_[i];
            a.z -= g;
            corr_n += dot(a, fdn_grain_[i]);
            if constexpr (Frictional) corr_t += dot(a, ftan_grain_[i]) + inv_i * norm2(torque_[i]);
          }
        }
      }
      partial[3 * b] = ke.sum();
      partial[3 * b + 1] = corr_n;
      partial[3 * b + 2] = corr_t;
    }
    double total = 0, cn = 0, ct = 0;
    for (std::size_t b = 0; b < nblocks; ++b) {
      total += partial[3 * b];
      cn += partial[3 * b + 1];
      ct += partial[3 * b + 2];
    }
    if constexpr (Audit) {
      if (audit) {
        const double w = dt_ * 0.5 * dt_;
        s_.dissipated.normal_dashpot -= w * cn;
        s_.dissipated.tangential_dashpot -= w * ct;
      }
    }
    return n_ > 0 ? total / static_cast<double>(n_) : 0.0;
  }

  State s_;
  ContactParams p_;
  double gravity_ = units::gravity;
  double dt_ = 0, skin_ = 0.1;
  std::size_t n_ = 0;
  bool par_ = false, sort_ = false;
  pairs::SimdPath simd_ = pairs::SimdPath::scalar;
  pairs::HookeKernel<Frictional, Audit> kernel_ = nullptr;  // SIMD kernels, or nullptr (scalar)
  pairs::GatherKernel<Frictional, Audit> gather_ = nullptr;
  pairs::GrainKernel grain_kernel_ = nullptr;     // steps 1–2 and 5, or nullptr (scalar)
  pairs::KickKeKernel kick_ke_kernel_ = nullptr;  // step 5 with the KE (no audit), or nullptr (scalar)
  bool use_gather_ = false;                       // gather_ for the current neighbour list
  NeighborList nl_;
  // The active list (build_active; no-audit variant): pairs k, their i and j, the record of each pair, reference
  // positions.
  std::vector<std::uint32_t> active_, active_i_, active_j_;
  std::vector<std::uint32_t> record_of_;  // pair k → its position in the list (its record), or the zero record
  static constexpr std::uint32_t kNoRecord = 0xffffffffu;
  GrainArray pos_at_active_ = grain_array(grain_slot::pos_at_active);
  std::vector<Vec3> xi_active_;           // Δs_t by position (load_xi_active)
  bool xi_active_valid_ = false;          // xi_active_ holds the State's values (or newer ones)
  mutable bool history_in_state_ = true;  // the State's Δs_t is up to date
  double active_skin_ = 0.01;             // of the active list standing now (adapt_active_skin)
  double active_skin_min_ = 0.01, active_skin_max_ = 0.01, active_skin_want_ = 0.01;
  std::int64_t active_built_step_ = 0;  // s_.step at the last build_active
  double active_hot_steps_ = 40;
  std::vector<std::uint8_t> hot_;  // build_active: grain i is hot (all its pairs listed, not displacement-tested)
  bool active_stale_ = true;
  bool nl_test_bounded_ = false;  // the neighbour-list test is false while the active list stands (build_active)
  // The whole-step pipeline (build_pipeline, pipelined_step; no audit).
  struct PipeRange {
    std::size_t b0 = 0, b1 = 0, head = 0;  // gather blocks [b0, b1), head zone [b0·kGatherBlock, head)
  };
  std::int64_t pipeline_min_ = 8192;        // SimOptions::pipeline_min
  bool pipe_ready_ = false;                 // the schedule below is that of the current active list
  std::vector<std::uint32_t> block_pairs_;  // [nb + 1]: first active-list position of each gather block's rows
  std::vector<std::uint32_t> drift_need_, gather_low_;  // per gather block (build_pipeline)
  std::vector<PipeRange> pipe_ranges_;                  // one per thread
  std::vector<std::size_t> pipe_deferred_;              // the blocks of phase 3 (pipelined_step), in order
  // After each step: the largest |x − x_active|² and the largest speed² the coming drift will have; NaN: unknown.
  double bound_d2_ = NAN, bound_u2_ = NAN;
  GrainArray force_ = grain_array(grain_slot::force), torque_ = grain_array(grain_slot::torque);
  // Per pair (with the audit) or per active-list position: forces and torque (gathered per grain), and f_n.
  std::vector<pairs::PairForce<Frictional, Audit>> out_;
  std::vector<std::uint32_t> gather_list_, gather_start_;  // for the SIMD gather (pairs::gather_list, _active)
  std::vector<std::uint32_t> scratch_;                     // pairs::gather_list_active's cursors
  // Dissipative parts for the energy audit, gathered per grain (empty without the audit).
  std::vector<Vec3> fdn_grain_, ftan_grain_;
  std::vector<double> fn_;
  std::vector<PairSums> sums_;
  std::vector<double> ke_blocks_;
  std::vector<double>
      u2_blocks_;  // per gather block: the kick's bound on the next drift's speed² (GatherArgs::u2_next)
  double ke_ = 0, elastic_ = 0;
  StepTiming timing_;
  std::int64_t contacts_ = 0;
  double max_overlap_ = 0;
};

template <bool F, bool A>
std::unique_ptr<Simulation> make_with_friction(const Scene& sc, State s, SimOptions o, const Carry* c) {
  if (sc.law == LawKind::hertz) return std::make_unique<SimulationImpl<F, LawKind::hertz, A>>(sc, std::move(s), o, c);
  return std::make_unique<SimulationImpl<F, LawKind::hooke, A>>(sc, std::move(s), o, c);
}
template <bool A>
std::unique_ptr<Simulation> make_with_audit(const Scene& sc, State s, SimOptions o, const Carry* c) {
  if (sc.frictionless() && !o.force_general) return make_with_friction<false, A>(sc, std::move(s), o, c);
  return make_with_friction<true, A>(sc, std::move(s), o, c);
}

Vec3 wrapped(Vec3 p, const Box& b) {
  p.x -= b.lx * std::floor(p.x / b.lx);
  p.y -= b.ly * std::floor(p.y / b.ly);
  if (p.x >= b.lx) p.x = 0;
  if (p.y >= b.ly) p.y = 0;
  return p;
}

}  // namespace

// The one place where the law, the friction variant and the energy-audit variant are chosen.
std::unique_ptr<Simulation> make_simulation(const Scene& scene, State initial, SimOptions options, const Carry* carry) {
  if (scene.energy_audit) return make_with_audit<true>(scene, std::move(initial), options, carry);
  return make_with_audit<false>(scene, std::move(initial), options, carry);
}

Frame snapshot(const State& s) {
  Frame f{s.step, s.time, to_vector(s.pos), to_vector(s.vel), to_vector(s.omega)};
  if (!s.id.empty()) {
    for (std::size_t k = 0; k < s.id.size(); ++k) {
      f.pos[s.id[k]] = s.pos[k];
      f.vel[s.id[k]] = s.vel[k];
      if (!s.omega.empty()) f.omega[s.id[k]] = s.omega[k];
    }
  }
  for (auto& p : f.pos) p = wrapped(p, s.box);
  return f;
}

RunRecord begin_run(const Simulation& sim) {
  RunRecord r;
  const auto& st = sim.state();
  r.first_step = st.step;
  const auto e = sim.energies();
  r.energy0 = e.kinetic + e.elastic + e.dissipated;
  r.potential0 = e.potential;
  double zmax = 0, kmax = 0;
  for (std::size_t i = 0; i < st.pos.size(); ++i) {
    zmax = std::max(zmax, st.pos[i].z);
    kmax = std::max(kmax, 0.5 * units::mass * norm2(st.vel[i]));
  }
  r.z_limit = zmax + 100.0 * units::diameter + 10.0 * kmax / (units::mass * units::gravity);
  return r;
}

double energy_residual(const Simulation& sim, const RunRecord& r) {
  if (!sim.energy_audit()) return NAN;  // nothing of the balance is computed
  const auto e = sim.energies();
  const double gravity_work = r.potential0 - e.potential;
  const double lhs = e.kinetic + e.elastic + e.dissipated - gravity_work;
  const double scale = std::max({std::fabs(gravity_work), r.energy0, 1e-300});
  return (lhs - r.energy0) / scale;
}

bool run_to_rest(Simulation& sim, const Scene& scene, std::int64_t max_steps, RunRecord& rec, const RunHooks& hooks) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const double wall0 = rec.wall_seconds;
  auto last_report = t0;
  double last_ke = sim.kinetic_energy();
  double last_report_time = sim.state().time;
  std::int64_t last_report_step = sim.state().step;
  State& st = sim.state();
  auto observe = [&]() {
    rec.observations.push_back(
        {st.step, st.time, sim.kinetic_energy(), sim.contact_count(), sim.max_overlap(), energy_residual(sim, rec)});
  };
  auto fail = [&](const std::string& what, std::size_t grain, const std::string& advice) {
    std::ostringstream o;
    o << "numerical guard: " << what << " at step " << st.step << " (grain " << grain << "); " << advice;
    throw GuardError(o.str());
  };
  char dtbuf[64];
  std::snprintf(dtbuf, sizeof dtbuf, "try run.dt_factor <= %g", 0.5 * scene.dt_factor);
  const std::string dt_advice = dtbuf;
  auto check_guards = [&](bool full) {
    const double ke = sim.kinetic_energy();
    if (!std::isfinite(ke)) {
      std::size_t bad = 0;
      for (std::size_t i = 0; i < st.pos.size(); ++i)
        if (!std::isfinite(norm2(st.pos[i])) || !std::isfinite(norm2(st.vel[i]))) {
          bad = i;
          break;
        }
      fail("non-finite state", st.grain_of(bad), "the time step is probably too long: " + dt_advice);
    }
    if (sim.max_overlap() > scene.max_overlap) {
      std::ostringstream o;
      o << "overlap " << sim.max_overlap() << " d above run.max_overlap = " << scene.max_overlap;
      fail(o.str(), sim.max_overlap_grain(), "grains are too soft or the step too long: " + dt_advice);
    }
    if (rec.settling_began && ke > ke_growth_limit(scene.ke_stop)) {
      std::ostringstream o;
      o << "kinetic energy per grain grew to " << ke << " mgd after settling began (limit "
        << ke_growth_limit(scene.ke_stop) << " mgd: 10^6 ke_stop, at least 1e-2)";
      fail(o.str(), 0, "energy is being created: " + dt_advice);
    }
    if (!full) return;
    for (std::size_t i = 0; i < st.pos.size(); ++i) {
      if (st.pos[i].z < -units::diameter) {
        std::ostringstream o;
        o << "grain below the bed (z = " << st.pos[i].z << ")";
        fail(o.str(), st.grain_of(i), "it passed through the bed: " + dt_advice);
      }
      if (st.pos[i].z > rec.z_limit) {
        std::ostringstream o;
        o << "grain far above the pile (z = " << st.pos[i].z << " > " << rec.z_limit << ")";
        fail(o.str(), st.grain_of(i), "energy is being created: " + dt_advice);
      }
    }
  };
  if (rec.observations.empty()) observe();
  if (rec.frames.empty()) rec.frames.push_back(snapshot(st));
  rec.stop_reason.clear();
  bool finished = false;
  while (true) {
    if (st.step - rec.first_step >= max_steps) {
      rec.stop_reason = "max_steps";
      finished = true;
      break;
    }
    if (hooks.stop_flag && *hooks.stop_flag) break;
    sim.step();
    const std::int64_t since = st.step - rec.first_step;
    const bool sample = since % scene.observe_every == 0;
    check_guards(sample);
    const double ke = sim.kinetic_energy();
    if (!st.ke_armed && ke > 10.0 * scene.ke_stop) st.ke_armed = true;
    rec.ke_peak = std::max(rec.ke_peak, ke);
    if (rec.ke_peak > 1e5 * scene.ke_stop && ke < 1e3 * scene.ke_stop) rec.settling_began = true;
    const bool done = st.ke_armed && ke < scene.ke_stop;
    if (sample || done) observe();
    if (scene.frame_every > 0 && since % scene.frame_every == 0) rec.frames.push_back(snapshot(st));
    if (done) {
      rec.stop_reason = "ke_stop";
      finished = true;
      break;
    }
    if ((since & 1023) == 0) {
      const auto now = clock::now();
      rec.wall_seconds = wall0 + std::chrono::duration<double>(now - t0).count();
      if (hooks.checkpoint_due && hooks.checkpoint && hooks.checkpoint_due()) hooks.checkpoint(sim, rec);
      if (hooks.progress && now - last_report > std::chrono::seconds(10)) {
        const double wall = std::chrono::duration<double>(now - last_report).count();
        const double sps = static_cast<double>(st.step - last_report_step) / wall;
        // Time left from the exponential decay rate of KE since the last report.
        std::string eta = "?";
        const double dtime = st.time - last_report_time;
        if (ke < last_ke && dtime > 0 && ke > 0 && last_ke > 0) {
          const double rate = std::log(last_ke / ke) / dtime;
          const double t_left = std::log(ke / scene.ke_stop) / rate;
          if (t_left > 0) {
            char b[64];
            std::snprintf(b, sizeof b, "%.0f s", t_left / sim.dt() / sps);
            eta = b;
          }
        }
        char line[256];
        std::snprintf(line, sizeof line,
                      "step %lld  t %.3f  KE/grain %.3e  contacts %lld  %.0f steps/s  eta(ke_stop) %s",
                      static_cast<long long>(st.step), st.time, ke, static_cast<long long>(sim.contact_count()), sps,
                      eta.c_str());
        hooks.progress(line);
        last_report = now;
        last_ke = ke;
        last_report_time = st.time;
        last_report_step = st.step;
      }
    }
  }
  if (finished && rec.frames.back().step != st.step) rec.frames.push_back(snapshot(st));
  if (finished && rec.observations.back().step != st.step) observe();
  rec.wall_seconds = wall0 + std::chrono::duration<double>(clock::now() - t0).count();
  return finished;
}

}  // namespace dem
