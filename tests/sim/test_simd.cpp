// The SIMD pair kernels (AVX-512, AVX2; Hooke law) against the scalar one: a dense pile, frictional and
// frictionless, run for a few hundred steps with each kernel must give bitwise the same positions, velocities,
// spins, contact history and energy audit. The run has grain–grain and grain–bed contacts, sliding contacts at
// the Coulomb cap and contacts opening, each checked to occur. The variant without the energy audit
// (run.energy_audit = false) must give bitwise the trajectory of the audited scalar run with every kernel.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "dem/integrator.hpp"
#include "dem/setup.hpp"
#include "test_support.hpp"

using namespace dem;

namespace {

// A dense pile: 432 grains on a jittered simple cubic lattice of spacing 0.995 d (12 layers of 6 × 6, six
// touching neighbours each), the lowest layer pressed into the rough bed, with random velocities and spins: its
// contacts slide at the Coulomb cap, open and close. `side` grains per row (cell side·0.995 d) and `layers`.
Scene pile_scene(double mu, int side = 6, int layers = 12) {
  Scene sc;
  sc.n = side * side * layers;
  sc.cell_x = sc.cell_y = 0.995 * side;
  sc.mu = mu;
  validate(sc);
  return sc;
}

State dense_pile(const Scene& sc) {
  State s;
  s.n = sc.n;
  s.box = Box{sc.cell_x, sc.cell_y};
  s.bed = make_bed(s.box, 3);
  auto noise = [](double x) {  // deterministic pseudo-random number in [−0.5, 0.5)
    const double y = 43758.5453 * std::sin(12.9898 * x);
    return y - std::floor(y) - 0.5;
  };
  const int side = static_cast<int>(std::lround(sc.cell_x / 0.995));
  for (int g = 0; g < sc.n; ++g) {
    const double h = 0.995;
    const Vec3 lattice{h * (g % side), h * (g / side % side), 0.93 + h * (g / (side * side))};
    const double x = g + 0.5;
    s.pos.push_back(lattice + 0.01 * Vec3{noise(x), noise(x + 0.1), noise(x + 0.2)});
    s.vel.push_back(0.3 * Vec3{noise(x + 0.3), noise(x + 0.4), noise(x + 0.5)});
    if (!sc.frictionless()) s.omega.push_back(4.0 * Vec3{noise(x + 0.6), noise(x + 0.7), noise(x + 0.8)});
  }
  return s;
}

// Any two arrays of the same element type (std::vector, GrainArray).
template <class T, class A, class B>
bool same_bits(const std::vector<T, A>& a, const std::vector<T, B>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// What a run exercised: grain-grain and grain-bed contacts, sliding contacts (at the Coulomb cap with Δs_t ≠ 0) and
// contacts that opened since the previous step.
struct Seen {
  std::int64_t bed = 0, sliding = 0, opened = 0, grain = 0;
  std::set<std::pair<std::uint32_t, std::uint32_t>> touching;  // at the previous step
  void count(const std::vector<Contact>& contacts, int n, double mu) {
    std::set<std::pair<std::uint32_t, std::uint32_t>> now;
    for (const Contact& c : contacts) {
      now.insert({c.i, c.j});
      if (c.j >= static_cast<std::uint32_t>(n)) ++bed;
      else ++grain;
      if (mu > 0 && norm2(c.ft) >= mu * mu * c.fn * c.fn * (1 - 1e-9) && norm2(c.xi) > 0) ++sliding;
    }
    for (const auto& c : touching) opened += now.count(c) == 0;
    touching = std::move(now);
  }
};

// Runs `steps` steps with the scalar kernel and with `kernel`, comparing everything after every step. False when
// this CPU lacks `kernel`.
bool expect_kernel_matches_scalar(double mu, PairKernel kernel, const char* name, int steps, Seen& seen) {
  const Scene sc = pile_scene(mu);
  auto ref = make_simulation(sc, dense_pile(sc), SimOptions{.pair_kernel = PairKernel::scalar});
  auto sim = make_simulation(sc, dense_pile(sc), SimOptions{.pair_kernel = kernel});
  EXPECT_STREQ(ref->pair_kernel(), "scalar");
  if (std::string(sim->pair_kernel()) != name) return false;
  for (int step = 0; step < steps; ++step) {
    ref->step();
    sim->step();
    const State &a = ref->state(), &b = sim->state();
    if (testing::Test::HasFailure()) return true;  // report the first step that differs
    EXPECT_TRUE(same_bits(a.pos, b.pos)) << "positions, step " << a.step;
    EXPECT_TRUE(same_bits(a.vel, b.vel)) << "velocities, step " << a.step;
    EXPECT_TRUE(same_bits(a.omega, b.omega)) << "spins, step " << a.step;
    EXPECT_TRUE(same_bits(a.id, b.id));
    EXPECT_TRUE(same_bits(a.history.keys, b.history.keys)) << "history keys, step " << a.step;
    EXPECT_TRUE(same_bits(a.history.xi, b.history.xi)) << "history, step " << a.step;
    const Energies ea = ref->energies(), eb = sim->energies();
    EXPECT_TRUE(same_bits(ea.kinetic, eb.kinetic)) << "step " << a.step;
    EXPECT_TRUE(same_bits(ea.elastic, eb.elastic)) << "step " << a.step;
    EXPECT_TRUE(same_bits(a.dissipated.normal_dashpot, b.dissipated.normal_dashpot)) << "step " << a.step;
    EXPECT_TRUE(same_bits(a.dissipated.tangential_dashpot, b.dissipated.tangential_dashpot)) << "step " << a.step;
    EXPECT_TRUE(same_bits(a.dissipated.coulomb, b.dissipated.coulomb)) << "step " << a.step;
    EXPECT_EQ(ref->contact_count(), sim->contact_count());
    EXPECT_TRUE(same_bits(ref->max_overlap(), sim->max_overlap()));
    EXPECT_TRUE(same_bits(ref->bed_force_z(), sim->bed_force_z()));
    const std::vector<Contact> contacts = sim->contacts();  // the per-pair results: f_n, F_t, Δs_t
    EXPECT_TRUE(same_bits(ref->contacts(), contacts)) << "contacts, step " << a.step;
    seen.count(contacts, sc.n, mu);
  }
  return true;
}

void check_both_kernels(double mu) {
  int ran = 0;
  for (const auto& [kernel, name] : {std::pair{PairKernel::avx512, "avx512"}, std::pair{PairKernel::avx2, "avx2"}}) {
    SCOPED_TRACE(name);
    Seen seen;
    if (!expect_kernel_matches_scalar(mu, kernel, name, 300, seen)) continue;
    ++ran;
    EXPECT_GT(seen.grain, 100000);
    EXPECT_GT(seen.bed, 100);
    EXPECT_GT(seen.opened, 100);
    if (mu > 0) {
      EXPECT_GT(seen.sliding, 1000);
    }
    std::printf("%s, mu = %g: contact-steps %lld grain-grain, %lld grain-bed, %lld sliding; %lld openings\n", name, mu,
                static_cast<long long>(seen.grain), static_cast<long long>(seen.bed),
                static_cast<long long>(seen.sliding), static_cast<long long>(seen.opened));
  }
  if (ran == 0) GTEST_SKIP() << "this CPU has neither AVX-512 nor AVX2";
}

// A dilute falling gas: most groups of candidate pairs have no contact at all (the kernels' shortcut for them).
TEST(SimdKernel, DiluteGasBitwiseEqualToScalar) {
  Scene sc;
  sc.n = 400;
  sc.cell_x = sc.cell_y = 6;
  sc.phi_initial = 0.13;
  sc.initial_ke = 2.0;
  validate(sc);
  int ran = 0;
  for (const PairKernel kernel : {PairKernel::avx512, PairKernel::avx2}) {
    auto ref = make_simulation(sc, make_initial_state(sc), SimOptions{.pair_kernel = PairKernel::scalar});
    auto sim = make_simulation(sc, make_initial_state(sc), SimOptions{.pair_kernel = kernel});
    if (std::string(sim->pair_kernel()) == "scalar") continue;
    ++ran;
    std::int64_t contacts = 0;
    for (int step = 0; step < 2000; ++step) {
      ref->step();
      sim->step();
      contacts += sim->contact_count();
    }
    SCOPED_TRACE(sim->pair_kernel());
    EXPECT_GT(contacts, 100);
    EXPECT_TRUE(same_bits(ref->state().pos, sim->state().pos));
    EXPECT_TRUE(same_bits(ref->state().vel, sim->state().vel));
    EXPECT_TRUE(same_bits(ref->state().omega, sim->state().omega));
    EXPECT_TRUE(same_bits(ref->state().history.xi, sim->state().history.xi));
    EXPECT_TRUE(same_bits(ref->state().dissipated.coulomb, sim->state().dissipated.coulomb));
    EXPECT_TRUE(same_bits(ref->state().dissipated.tangential_dashpot, sim->state().dissipated.tangential_dashpot));
    EXPECT_TRUE(same_bits(ref->state().dissipated.normal_dashpot, sim->state().dissipated.normal_dashpot));
    EXPECT_TRUE(same_bits(ref->energies().elastic, sim->energies().elastic));
  }
  if (ran == 0) GTEST_SKIP() << "this CPU has neither AVX-512 nor AVX2";
}

TEST(SimdKernel, FrictionalPileBitwiseEqualToScalar) { check_both_kernels(0.5); }

// The grain loops (steps 1–2 and 5, pairs::grain_kernel) do 8 grains at a time and the rest scalar; the piles above
// have multiples of 8 grains. Here N = 13 grains drift apart without gravity, grain `fast` at 2 d/√(d/g) and the
// others at 1.2, so `fast` alone triggers every rebuild: the neighbour list once it has moved skin/2 = 0.05 d
// (every 250 steps), the active list once it has moved 0.005 d (every 25). Each slot takes its turn (0–7 are
// vectorised, 8–12 the scalar rest); the state and the KE (step 5 and the KE sum in one pass without the audit)
// after every step and the steps of both rebuilds (the reference positions, the build count) must be the scalar
// loops', frictional with and without the audit, frictionless without (the figures' variant).
State drifting_grains(const Scene& sc, int fast) {
  State s;
  s.n = sc.n;
  s.box = Box{sc.cell_x, sc.cell_y};
  s.bed = make_bed(s.box, 3);
  for (int g = 0; g < sc.n; ++g) {
    s.pos.push_back(Vec3{1.6 * (g % 4), 1.6 * (g / 4), 3.0});  // 0.6 d apart: they never meet
    const double a = 0.7 * g, speed = g == fast ? 2.0 : 1.2;
    s.vel.push_back(speed * Vec3{std::cos(a), std::sin(a), 0.0});
    if (!sc.frictionless()) s.omega.push_back(Vec3{0.1 * g, -0.2, 0.3});
  }
  return s;
}

TEST(SimdKernel, GrainLoopsAndRebuildTestsMatchScalarForAnyN) {
  int ran = 0;
  for (const auto& [mu, audit] : {std::pair{0.5, true}, std::pair{0.5, false}, std::pair{0.0, false}})
    for (int fast = 0; fast < 13; ++fast) {
      Scene sc;
      sc.n = 13;
      sc.cell_x = sc.cell_y = 6.4;
      sc.mu = mu;
      sc.energy_audit = audit;
      validate(sc);
      auto ref =
          make_simulation(sc, drifting_grains(sc, fast), SimOptions{.gravity = 0, .pair_kernel = PairKernel::scalar});
      auto sim =
          make_simulation(sc, drifting_grains(sc, fast), SimOptions{.gravity = 0, .pair_kernel = PairKernel::avx512});
      if (std::string(sim->pair_kernel()) != "avx512") continue;
      ++ran;
      SCOPED_TRACE(testing::Message() << "mu = " << mu << ", audit " << audit << ", fast grain " << fast);
      int rebuilds = 0;
      GrainArray last = ref->neighbors().pos_at_build;
      for (int step = 0; step < 300; ++step) {
        ref->step();
        sim->step();
        ASSERT_TRUE(same_bits(ref->state().pos, sim->state().pos)) << "step " << step;
        ASSERT_TRUE(same_bits(ref->state().vel, sim->state().vel)) << "step " << step;
        ASSERT_TRUE(same_bits(ref->state().omega, sim->state().omega)) << "step " << step;
        ASSERT_TRUE(same_bits(ref->kinetic_energy(), sim->kinetic_energy())) << "step " << step;
        ASSERT_TRUE(same_bits(ref->neighbors().pos_at_build, sim->neighbors().pos_at_build)) << "step " << step;
        ASSERT_EQ(ref->timing().active_builds, sim->timing().active_builds) << "step " << step;
        if (!same_bits(last, ref->neighbors().pos_at_build)) ++rebuilds;
        last = ref->neighbors().pos_at_build;
      }
      EXPECT_EQ(rebuilds, 1);  // after 224 steps (skin/2 = 0.05 d at 2 d/τ, δt = 1.118e-4 τ)
      if (!audit) {
        // One at construction, one each 50 steps, and one after the neighbour-list rebuild.
        EXPECT_GE(ref->timing().active_builds, 1 + 300 / 25);
      }
    }
  if (ran == 0) GTEST_SKIP() << "this CPU has no AVX-512";
}

TEST(SimdKernel, FrictionlessPileBitwiseEqualToScalar) { check_both_kernels(0.0); }

// Without the audit, steps 1–2 leave out the neighbour-list test while the active list's displacement bound proves
// it false (integrator.cpp, build_active). The rebuild steps must be those of the full test (the audited run):
// (a) grains drifting until one has gone skin/2 (the test is skipped for most steps, then done in full once the
// bound lapses); (b) a grain jumping 0.06 d in the first step, right after a build: the skipped test is then done
// exactly in the step the active list lapses, and must find the rebuild there, not a step later.
TEST(ActiveList, SkippedNeighbourTestKeepsTheRebuildSteps) {
  for (const bool jump : {false, true}) {
    Scene sc;
    sc.n = 13;
    sc.cell_x = sc.cell_y = 6.4;
    State s0 = drifting_grains(sc, 3);
    if (jump) s0.vel[5] = Vec3{0, 0, 600.0};  // 0.06 d per step, upwards: meets nothing
    sc.energy_audit = true;
    validate(sc);
    auto full = make_simulation(sc, s0, SimOptions{.gravity = 0});
    sc.energy_audit = false;
    auto skip = make_simulation(sc, s0, SimOptions{.gravity = 0});
    SCOPED_TRACE(jump ? "jump" : "drift");
    const std::int64_t builds0 = full->neighbors().builds;
    ASSERT_EQ(builds0, skip->neighbors().builds);
    const int steps = jump ? 3 : 300;
    for (int step = 1; step <= steps; ++step) {
      full->step();
      skip->step();
      ASSERT_EQ(full->neighbors().builds, skip->neighbors().builds) << "step " << step;
      ASSERT_TRUE(same_bits(std::as_const(*full).state().pos, std::as_const(*skip).state().pos)) << "step " << step;
      if (jump && step == 1) {
        EXPECT_EQ(full->neighbors().builds, builds0 + 1) << "the jump needs a rebuild at once";
      }
    }
    EXPECT_EQ(full->timing().nl_tests_skipped, 0);
    if (jump) {
      EXPECT_GE(skip->timing().nl_tests_skipped, 1);
    } else {
      EXPECT_EQ(full->neighbors().builds, builds0 + 1);  // grain 3 reaches skin/2 after 224 steps
      EXPECT_GT(skip->timing().nl_tests_skipped, 150);
    }
  }
}

// Without the energy audit (Scene::energy_audit = false): the same dense pile, Hooke and Hertz, frictional and
// frictionless, with each kernel this CPU has (Hertz: scalar only), against the audited run of the scalar kernel.
// Everything the trajectory consists of must be bitwise equal after every step: positions, velocities, spins,
// storage order, contact history, contacts (f_n, F_t, Δs_t), contact count, max overlap, KE. The audited run must
// have integrated some dissipation, the unaudited none (it really is the other variant). `threads` = 2 uses a
// pile of N = 1152 ≥ the serial threshold, with cell sorting forced on, so the parallel loops and the permutation
// run too (100 steps instead of 300: 2-thread barriers crawl when the machine's other core is busy). The unaudited
// pair loop visits only its active list (integrator.cpp, build_active), rebuilt here every few steps.
struct AuditCase {
  double mu;
  LawKind law;
  int threads;
};

Scene audit_scene(const AuditCase& c, bool audit) {
  Scene sc = c.threads > 1 ? pile_scene(c.mu, 12, 8) : pile_scene(c.mu);
  sc.law = c.law;
  if (c.law == LawKind::hertz) {  // Hertz needs γ_n (README, contact.gamma_n); about ε = 0.88's value for Hooke
    sc.gamma_n = 50.0;
    sc.restitution.reset();
  }
  sc.energy_audit = audit;
  validate(sc);
  return sc;
}

class AuditOff : public testing::TestWithParam<AuditCase> {};

TEST_P(AuditOff, TrajectoryBitwiseEqualToAuditedScalarRun) {
  const AuditCase c = GetParam();
  const int threads_before = omp_get_max_threads();
  omp_set_num_threads(c.threads);
  const Scene on = audit_scene(c, true), off = audit_scene(c, false);
  const std::int64_t sort_min = c.threads > 1 ? 0 : SimOptions{}.sort_min;
  int ran = 0;
  for (const auto& [kernel, name] : {std::pair{PairKernel::scalar, "scalar"}, std::pair{PairKernel::avx2, "avx2"},
                                     std::pair{PairKernel::avx512, "avx512"}}) {
    auto ref = make_simulation(on, dense_pile(on), SimOptions{.sort_min = sort_min, .pair_kernel = PairKernel::scalar});
    // A small fixed active skin (SimOptions::active_skin, not adapted: active_skin_max): the active list is rebuilt
    // every few steps, and each build must leave the trajectory alone.
    auto sim = make_simulation(
        off, dense_pile(off),
        SimOptions{.sort_min = sort_min, .pair_kernel = kernel, .active_skin = 0.002, .active_skin_max = 0.002});
    if (std::string(sim->pair_kernel()) != name) continue;  // this CPU lacks it, or Hertz (scalar only)
    SCOPED_TRACE(name);
    ++ran;
    EXPECT_TRUE(ref->energy_audit());
    EXPECT_FALSE(sim->energy_audit());
    Seen seen;
    const int steps = c.threads > 1 ? 100 : 300;
    for (int step = 0; step < steps; ++step) {
      ref->step();
      sim->step();
      const State &a = ref->state(), &b = sim->state();
      EXPECT_TRUE(same_bits(a.pos, b.pos)) << "positions, step " << a.step;
      EXPECT_TRUE(same_bits(a.vel, b.vel)) << "velocities, step " << a.step;
      EXPECT_TRUE(same_bits(a.omega, b.omega)) << "spins, step " << a.step;
      EXPECT_TRUE(same_bits(a.id, b.id)) << "storage order, step " << a.step;
      EXPECT_TRUE(same_bits(a.history.keys, b.history.keys)) << "history keys, step " << a.step;
      EXPECT_TRUE(same_bits(a.history.xi, b.history.xi)) << "history, step " << a.step;
      EXPECT_TRUE(same_bits(ref->kinetic_energy(), sim->kinetic_energy())) << "step " << a.step;
      EXPECT_EQ(ref->contact_count(), sim->contact_count()) << "step " << a.step;
      EXPECT_TRUE(same_bits(ref->max_overlap(), sim->max_overlap())) << "step " << a.step;
      EXPECT_TRUE(same_bits(ref->bed_force_z(), sim->bed_force_z())) << "step " << a.step;
      const std::vector<Contact> contacts = sim->contacts();
      EXPECT_TRUE(same_bits(ref->contacts(), contacts)) << "contacts, step " << a.step;
      if (testing::Test::HasFailure()) break;  // report the first step that differs
      seen.count(contacts, on.n, c.mu);
    }
    EXPECT_GT(ref->state().dissipated.total(), 0.0) << "the audited run integrates dissipation";
    EXPECT_GT(ref->energies().elastic, 0.0);
    EXPECT_EQ(sim->state().dissipated.total(), 0.0) << "the unaudited run integrates none";
    EXPECT_EQ(sim->energies().elastic, 0.0);
    EXPECT_GE(sim->timing().active_builds, steps / 20) << "the active list was rebuilt during the run";
    EXPECT_GT(seen.grain, 100000);
    EXPECT_GT(seen.bed, 100);
    EXPECT_GT(seen.opened, 100);
    if (c.mu > 0) {
      EXPECT_GT(seen.sliding, 1000);
    }
    std::printf(
        "%s, %s, mu = %g, %d thread(s): contact-steps %lld grain-grain, %lld grain-bed, %lld sliding; "
        "%lld openings\n",
        name, c.law == LawKind::hertz ? "hertz" : "hooke", c.mu, c.threads, static_cast<long long>(seen.grain),
        static_cast<long long>(seen.bed), static_cast<long long>(seen.sliding), static_cast<long long>(seen.opened));
  }
  omp_set_num_threads(threads_before);
  EXPECT_GE(ran, 1);
}

INSTANTIATE_TEST_SUITE_P(Variants, AuditOff,
                         testing::Values(AuditCase{0.5, LawKind::hooke, 1}, AuditCase{0.0, LawKind::hooke, 1},
                                         AuditCase{0.5, LawKind::hertz, 1}, AuditCase{0.0, LawKind::hertz, 1},
                                         AuditCase{0.5, LawKind::hooke, 2}, AuditCase{0.0, LawKind::hooke, 2},
                                         AuditCase{0.5, LawKind::hertz, 2}),
                         [](const testing::TestParamInfo<AuditCase>& i) {
                           return std::string(i.param.law == LawKind::hertz ? "Hertz" : "Hooke") +
                                  (i.param.mu > 0 ? "Frictional" : "Frictionless") + std::to_string(i.param.threads) +
                                  "Threads";
                         });

// The active list's bound, at its sharpest: two grains approaching head-on, each at the same speed, so their gap
// closes twice as fast as either moves. Started just inside d + active_skin (in the list from the start) and just
// outside it (the list must be rebuilt before they touch), the unaudited run must stay bitwise the audited scalar
// run's through the collision. A cut-off of d + active_skin/2 fails both.
TEST(ActiveList, HeadOnPairAtTheBoundIsCaughtInTime) {
  constexpr double skin = 0.01;  // SimOptions::active_skin
  for (const double gap : {0.75 * skin, 1.5 * skin}) {
    SCOPED_TRACE(gap);
    Scene on = test::scene_with(2e5, 0.88, 0.5), off = on;
    off.energy_audit = false;
    const double r0 = 1.0 + gap;
    const State s = test::two_grains({5 - r0 / 2, 5, 5}, {0.5, 0, 0}, {5 + r0 / 2, 5, 5}, {-0.5, 0, 0});
    auto ref = make_simulation(on, s, SimOptions{.gravity = 0, .pair_kernel = PairKernel::scalar});
    auto sim = make_simulation(off, s, SimOptions{.gravity = 0, .active_skin = skin});
    int touching = 0;
    for (int step = 0; step < 400 && !testing::Test::HasFailure(); ++step) {
      ref->step();
      sim->step();
      EXPECT_TRUE(same_bits(ref->state().pos, sim->state().pos)) << "positions, step " << step + 1;
      EXPECT_TRUE(same_bits(ref->state().vel, sim->state().vel)) << "velocities, step " << step + 1;
      EXPECT_TRUE(same_bits(ref->contacts(), sim->contacts())) << "contacts, step " << step + 1;
      touching += sim->contact_count() > 0;
    }
    EXPECT_GT(touching, 5) << "the grains collided";
    EXPECT_LT(sim->state().vel[0].x, 0.0) << "and bounced";
    if (gap > skin) {
      EXPECT_GE(sim->timing().active_builds, 2) << "the list was rebuilt in time";
    }
  }
}

// A simple cubic lattice of spacing 1.0 d (touching without overlap), side × side × layers grains 0.05 d above the
// bed, at rest, in a side × side cell: the scene with the energy audit, the same without it, and the state.
struct LatticePile {
  Scene on, off;
  State s;
};
LatticePile lattice_pile(double mu, int side, int layers) {
  LatticePile p{pile_scene(mu, side, layers), {}, {}};
  p.on.cell_x = p.on.cell_y = side;
  validate(p.on);
  p.off = p.on;
  p.off.energy_audit = false;
  validate(p.off);
  State& s = p.s;
  s.n = p.on.n;
  s.box = Box{p.on.cell_x, p.on.cell_y};
  s.bed = make_bed(s.box, 3);
  for (int g = 0; g < p.on.n; ++g) {
    s.pos.push_back(Vec3{0.5 + g % side, 0.5 + g / side % side, 1.05 + g / (side * side)});
    s.vel.push_back(Vec3{});
    if (mu > 0) s.omega.push_back(Vec3{});
  }
  return p;
}

// Hot grains (SimOptions::active_hot_steps): a pile at rest (a simple cubic lattice of spacing 1.0 d, touching
// without overlap, 0.05 d above the bed, zero velocities) with the 6 grains of one top-layer row lifted 0.3 d and
// thrown down at 3 √(gd) (3.4e-4 d per step: across active_skin/2 in 15 steps). They are listed with all their
// neighbour-list pairs and left out of the active list's displacement test. The unaudited run must stay bitwise the
// audited scalar run's while they crash into the pile, and rebuild its active list less often than with hot grains
// switched off (active_hot_steps = 0), which must stay bitwise the same too.
TEST(ActiveList, HotGrainsKeepTheTrajectoryAndSpareRebuilds) {
  for (const double mu : {0.5, 0.0}) {
    SCOPED_TRACE(mu);
    const int side = 6;
    auto [on, off, s] = lattice_pile(mu, side, 12);
    std::vector<std::size_t> thrown;
    for (int k = 0; k < side; ++k) thrown.push_back(static_cast<std::size_t>(on.n - 1 - k));  // one row on top
    ASSERT_LE(thrown.size(), static_cast<std::size_t>(on.n / 16)) << "few enough to be hot";
    for (auto k : thrown) {
      s.pos[k].z += 0.3;
      s.vel[k] = Vec3{0.2, -0.1, -3.0};
    }
    auto ref = make_simulation(on, s, SimOptions{.pair_kernel = PairKernel::scalar});
    // A fixed active skin in both (active_skin_max): the adaptive one would spare the cold run rebuilds too.
    const double skin = SimOptions{}.active_skin;
    auto hot = make_simulation(off, s, SimOptions{.active_skin_max = skin});
    auto cold = make_simulation(off, s, SimOptions{.active_skin_max = skin, .active_hot_steps = 0});
    bool same = true;
    for (int step = 1; step <= 1500 && same; ++step) {
      ref->step();
      hot->step();
      cold->step();
      const State &a = ref->state(), &b = hot->state();
      same = same_bits(a.pos, b.pos) && same_bits(a.vel, b.vel) && same_bits(a.omega, b.omega) &&
             same_bits(a.history.xi, b.history.xi) && same_bits(ref->contacts(), hot->contacts()) &&
             same_bits(a.pos, cold->state().pos) && same_bits(a.vel, cold->state().vel);
      EXPECT_TRUE(same) << "step " << step;
    }
    // The thrown grains hit the pile (falling freely they would be at v_z = −3.17 by now) ...
    const double vz = snapshot(std::as_const(*ref).state()).vel[thrown[0]].z;
    EXPECT_GT(vz, -1.5) << "the thrown grains were stopped by the pile";
    // ... and the hot grains spared rebuilds of the active list.
    EXPECT_LT(2 * hot->timing().active_builds, cold->timing().active_builds);
    std::printf(
        "mu = %g: active-list builds in 1500 steps: %lld with hot grains, %lld without; v_z of a thrown "
        "grain at the end %.3f\n",
        mu, static_cast<long long>(hot->timing().active_builds), static_cast<long long>(cold->timing().active_builds),
        vz);
  }
}

// The adaptive active skin (SimOptions::active_skin_max; integrator.cpp, adapt_active_skin): the lattice pile of the
// test above, 8 layers, with its top two layers (72 of 288 grains, more than 1/16: no hot grains) thrown down at
// 6 √(gd), so a list of the 0.01 d skin lasts fewer than 16 steps; at the first step after 300 with a list wider than
// 0.01 d standing, every grain is stopped (the same state edit in every run). The skin must widen during the crash
// and spare active-list builds against a fixed 0.01 d skin, the wide list must still stand 100 steps after the stop,
// and the skin be back at 0.01 d 1200 steps after it (a list that stood 256 steps is followed by a narrower one);
// the trajectory must stay bitwise the audited scalar run's, and the fixed-skin run's, after every step; and with the
// grains sorted, pipelined steps with the adaptive skin bitwise the three passes with the fixed one.
TEST(ActiveList, AdaptiveSkinWidensNarrowsAndKeepsTheTrajectory) {
  for (const double mu : {0.5, 0.0}) {
    SCOPED_TRACE(mu);
    const int side = 6;
    auto [on, off, s] = lattice_pile(mu, side, 8);
    const int thrown = 2 * side * side;
    for (int k = on.n - thrown; k < on.n; ++k) {
      s.pos[k].z += 0.3;
      s.vel[k] = Vec3{0.6 * ((k % 3) - 1), 0.8 * ((k % 2) - 0.5), -6.0};  // sideways too: friction matters
    }
    const double skin = SimOptions{}.active_skin;
    // And, sorted (a different summation order, so compared with each other): the adaptive skin with every step that
    // can be pipelined pipelined, against the fixed skin in three passes.
    std::unique_ptr<Simulation> sims[5] = {
        make_simulation(on, s, SimOptions{.pair_kernel = PairKernel::scalar}), make_simulation(off, s),
        make_simulation(off, s, SimOptions{.active_skin_max = skin}),
        make_simulation(off, s, SimOptions{.sort_min = 0, .pipeline_min = 0}),
        make_simulation(off, s, SimOptions{.sort_min = 0, .active_skin_max = skin, .pipeline_min = 1 << 30})};
    Simulation &ref = *sims[0], &adaptive = *sims[1], &fixed = *sims[2], &piped = *sims[3], &three = *sims[4];
    double widest = 0, widest_piped = 0;
    std::int64_t adaptive_builds_crash = 0, fixed_builds_crash = 0;
    bool same = true;
    // The stop comes at the first step after 300 at which the adaptive run's standing list is wider than 0.01 d, so
    // that only the narrowing of a list that stood kActiveLong (256) steps can bring it back (at rest no
    // neighbour-list rebuild ends it).
    const int crash_min = 300, crash_max = 900, rest = 1200;
    int stop = 0;
    double skin_after_stop = 0;
    for (int step = 1; step <= (stop ? stop + rest : crash_max) && same; ++step) {
      if (!stop && step > crash_min && adaptive.timing().active_skin > skin) {
        stop = step;
        adaptive_builds_crash = adaptive.timing().active_builds;
        fixed_builds_crash = fixed.timing().active_builds;
        // Stop every grain (the same edit in all five): from here on the lists stand for hundreds of steps.
        for (auto& sim : sims) {
          State& e = sim->state();
          for (auto& v : e.vel) v = Vec3{};
          for (auto& w : e.omega) w = Vec3{};
        }
      }
      for (auto& sim : sims) sim->step();
      const State &a = std::as_const(ref).state(), &b = std::as_const(adaptive).state(),
                  &c = std::as_const(fixed).state();
      same = same_bits(a.pos, b.pos) && same_bits(a.vel, b.vel) && same_bits(a.omega, b.omega) &&
             same_bits(a.history.xi, b.history.xi) && same_bits(ref.contacts(), adaptive.contacts()) &&
             same_bits(a.pos, c.pos) && same_bits(a.vel, c.vel) && same_bits(a.omega, c.omega) &&
             same_bits(a.history.xi, c.history.xi) && same_bits(ref.contacts(), fixed.contacts());
      const State &p = std::as_const(piped).state(), &t = std::as_const(three).state();
      same = same && same_bits(p.pos, t.pos) && same_bits(p.vel, t.vel) && same_bits(p.omega, t.omega) &&
             same_bits(p.id, t.id) && same_bits(p.history.xi, t.history.xi) &&
             same_bits(piped.contacts(), three.contacts());
      EXPECT_TRUE(same) << "step " << step;
      widest = std::max(widest, adaptive.timing().active_skin);
      widest_piped = std::max(widest_piped, piped.timing().active_skin);
      if (stop && step == stop + 100) skin_after_stop = adaptive.timing().active_skin;
    }
    ASSERT_GT(stop, 0) << "the adaptive run had a list wider than 0.01 d standing between steps " << crash_min
                       << " and " << crash_max;
    EXPECT_GE(widest, 2 * skin) << "the skin widened during the crash";
    EXPECT_LT(adaptive_builds_crash, fixed_builds_crash) << "and spared active-list builds";
    EXPECT_GT(skin_after_stop, skin) << "at rest the wide list stands";
    EXPECT_EQ(adaptive.timing().active_skin, skin) << "until it has stood 256 steps, and is narrowed then";
    EXPECT_EQ(fixed.timing().active_skin, skin);
    EXPECT_GE(widest_piped, 2 * skin);
    EXPECT_GT(piped.timing().pipelined_steps, (stop + rest) / 4) << "many steps ran pipelined";
    EXPECT_EQ(three.timing().pipelined_steps, 0);
    std::printf(
        "mu = %g: widest active skin %.4g d; stopped at step %d; active-list builds before the stop %lld adaptive, "
        "%lld fixed; in all %lld and %lld; skin 100 steps after the stop %.4g d, at the end %.4g d; sorted: %lld of "
        "%d steps pipelined\n",
        mu, widest, stop, static_cast<long long>(adaptive_builds_crash), static_cast<long long>(fixed_builds_crash),
        static_cast<long long>(adaptive.timing().active_builds), static_cast<long long>(fixed.timing().active_builds),
        skin_after_stop, adaptive.timing().active_skin, static_cast<long long>(piped.timing().pipelined_steps),
        stop + rest);
  }
}

// The whole-step pipeline (SimOptions::pipeline_min; integrator.cpp, pipelined_step) against the three passes it
// replaces: a pile of 16 × 16 × 12 = 3072 grains, sorted, without the audit, frictional and frictionless, with the
// default kernel and the scalar one, on 1 and 2 threads, and the Hertz law (scalar pair loop, SIMD grain loops).
// Everything the trajectory consists of must be bitwise equal after every step (read through the const state(), which
// leaves the pipeline's bound alone), a quarter of the steps at least must have run pipelined, and the active list must
// have been rebuilt in between (unpipelined steps, after which the pipeline resumes).
struct PipeCase {
  double mu;
  PairKernel kernel;
  int threads;
  LawKind law = LawKind::hooke;
};
class Pipeline : public testing::TestWithParam<PipeCase> {};

TEST_P(Pipeline, BitwiseEqualToTheThreePasses) {
  const PipeCase c = GetParam();
  const int threads_before = omp_get_max_threads();
  omp_set_num_threads(c.threads);
  Scene sc = pile_scene(c.mu, 16, 12);
  sc.energy_audit = false;
  sc.law = c.law;
  if (c.law == LawKind::hertz) {  // Hertz needs γ_n (README, contact.gamma_n); about ε = 0.88's value for Hooke
    sc.gamma_n = 50.0;
    sc.restitution.reset();
  }
  validate(sc);
  const SimOptions three{.sort_min = 0, .pair_kernel = c.kernel, .pipeline_min = 1 << 30};
  // A fixed active skin (active_skin_max): an adapted, wider one gives this fast pile a few hot grains, and steps
  // with hot grains are not pipelined (ActiveList.AdaptiveSkin* checks the adaptation).
  const SimOptions piped{
      .sort_min = 0, .pair_kernel = c.kernel, .active_skin_max = SimOptions{}.active_skin, .pipeline_min = 0};
  auto ref_owner = make_simulation(sc, dense_pile(sc), three);
  auto sim_owner = make_simulation(sc, dense_pile(sc), piped);
  const Simulation &ref = *ref_owner, &sim = *sim_owner;
  const int steps = 400;
  for (int step = 0; step < steps; ++step) {
    ref_owner->step();
    sim_owner->step();
    const State &a = ref.state(), &b = sim.state();
    EXPECT_TRUE(same_bits(a.pos, b.pos)) << "positions, step " << a.step;
    EXPECT_TRUE(same_bits(a.vel, b.vel)) << "velocities, step " << a.step;
    EXPECT_TRUE(same_bits(a.omega, b.omega)) << "spins, step " << a.step;
    EXPECT_TRUE(same_bits(a.id, b.id)) << "storage order, step " << a.step;
    EXPECT_TRUE(same_bits(a.history.xi, b.history.xi)) << "history, step " << a.step;
    EXPECT_TRUE(same_bits(ref.kinetic_energy(), sim.kinetic_energy())) << "step " << a.step;
    EXPECT_EQ(ref.contact_count(), sim.contact_count()) << "step " << a.step;
    EXPECT_TRUE(same_bits(ref.max_overlap(), sim.max_overlap())) << "step " << a.step;
    if (step % 50 == 49) {
      const std::vector<Contact> ca = ref.contacts(), cb = sim.contacts();
      EXPECT_TRUE(same_bits(ca, cb)) << "contacts, step " << a.step;
    }
    if (testing::Test::HasFailure()) break;  // report the first step that differs
  }
  omp_set_num_threads(threads_before);
  EXPECT_EQ(ref.timing().pipelined_steps, 0);
  // The frictionless pile rebuilds its active list every ~3 steps here (its grains are fast): about half its steps
  // can be pipelined; the frictional pile about 70%.
  EXPECT_GT(sim.timing().pipelined_steps, steps / 4) << "many steps ran pipelined";
  EXPECT_GE(sim.timing().active_builds, 3) << "the active list was rebuilt during the run";
  std::printf("%s, mu = %g, %d thread(s): %lld of %d steps pipelined, %lld active-list builds\n", sim.pair_kernel(),
              c.mu, c.threads, static_cast<long long>(sim.timing().pipelined_steps), steps,
              static_cast<long long>(sim.timing().active_builds));
}

INSTANTIATE_TEST_SUITE_P(Variants, Pipeline,
                         testing::Values(PipeCase{0.5, PairKernel::automatic, 1},
                                         PipeCase{0.0, PairKernel::automatic, 1}, PipeCase{0.5, PairKernel::scalar, 1},
                                         PipeCase{0.0, PairKernel::scalar, 1}, PipeCase{0.5, PairKernel::automatic, 2},
                                         PipeCase{0.0, PairKernel::automatic, 2},
                                         PipeCase{0.5, PairKernel::automatic, 1, LawKind::hertz}),
                         [](const testing::TestParamInfo<PipeCase>& i) {
                           return std::string(i.param.law == LawKind::hertz ? "Hertz" : "") +
                                  (i.param.mu > 0 ? "Frictional" : "Frictionless") +
                                  (i.param.kernel == PairKernel::scalar ? "Scalar" : "Widest") +
                                  std::to_string(i.param.threads) + "Threads";
                         });

// Without the audit the observations carry no residual (NaN; the output omits the dataset) and the scene says so
// in its canonical text; the default scene's text has no such line, so its SHA-256 (the run identity) is the one it
// had before the key existed.
TEST(AuditOffRun, ObservationsHaveNoResidualAndTheSceneTextNamesTheKey) {
  Scene sc = pile_scene(0.5);
  EXPECT_EQ(sc.to_toml().find("energy_audit"), std::string::npos);
  sc.energy_audit = false;
  EXPECT_NE(sc.to_toml().find("energy_audit = false\n"), std::string::npos);
  EXPECT_FALSE(scene_from_text(sc.to_toml(), "text").energy_audit);
  sc.max_steps = 50;
  sc.observe_every = 10;
  sc.max_overlap = 0.2;  // the lowest layer starts pressed into the bed
  auto sim = make_simulation(sc, dense_pile(sc));
  auto rec = begin_run(*sim);
  ASSERT_TRUE(run_to_rest(*sim, sc, sc.max_steps, rec, {}));
  ASSERT_GE(rec.observations.size(), 5u);
  for (const Observation& o : rec.observations) {
    EXPECT_TRUE(std::isnan(o.energy_residual));
    EXPECT_GT(o.contacts, 0);
    EXPECT_GT(o.max_overlap, 0.0);
  }
}

}  // namespace
