// Integration: a small pile settles; the bed carries its weight; the frictionless variant matches the
// general path at μ = 0.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include "dem/h5io.hpp"
#include "dem/integrator.hpp"
#include "dem/setup.hpp"
#include "test_support.hpp"

using namespace dem;

namespace {

Scene pile_scene(double mu) {
  Scene sc;
  sc.n = 300;
  sc.cell_x = sc.cell_y = 6;
  sc.mu = mu;
  sc.restitution = 0.5;  // drains energy fast: keeps the test short
  sc.seed = 11;
  validate(sc);
  return sc;
}

TEST(Pile, SettlesAndTheBedCarriesItsWeight) {
  for (double mu : {0.0, 0.5}) {
    const Scene sc = pile_scene(mu);
    auto sim = make_simulation(sc, make_initial_state(sc));
    auto rec = begin_run(*sim);
    ASSERT_TRUE(run_to_rest(*sim, sc, 2'000'000, rec, {}));
    ASSERT_EQ(rec.stop_reason, "ke_stop") << "mu=" << mu;
    EXPECT_LT(std::fabs(energy_residual(*sim, rec)), 1e-3) << "energy balance, mu=" << mu;
    EXPECT_LT(sim->kinetic_energy(), sc.ke_stop);
    // Vertical force on the bed, averaged over 10^4 further steps, equals N m g within 1e-3.
    double sum = 0;
    const int steps = 10000;
    for (int k = 0; k < steps; ++k) {
      sim->step();
      sum += sim->bed_force_z();
    }
    const double weight = static_cast<double>(sc.n);
    EXPECT_NEAR(sum / steps / weight, 1.0, 1e-3) << "mu=" << mu;
    for (const auto& p : sim->state().pos) ASSERT_GT(p.z, 0.0) << "a grain passed through the bed";
  }
}

// The compile-time frictionless variant and the general path with μ = 0 give the same trajectory
// (the general path adds exactly-zero tangential forces and torques).
TEST(Pile, FrictionlessVariantMatchesGeneralPathAtMuZero) {
  Scene sc = pile_scene(0.0);
  sc.phi_initial = 0.3;  // lands sooner
  auto fast = make_simulation(sc, make_initial_state(sc));
  auto general = make_simulation(sc, make_initial_state(sc), SimOptions{1.0, true});
  ASSERT_FALSE(fast->frictional());
  ASSERT_TRUE(general->frictional());
  for (int k = 0; k < 60000; ++k) {
    fast->step();
    general->step();
  }
  ASSERT_GT(fast->contact_count(), 300);
  double max_dev = 0;
  for (std::size_t i = 0; i < fast->state().pos.size(); ++i)
    max_dev = std::max(max_dev, norm(fast->state().pos[i] - general->state().pos[i]));
  EXPECT_LT(max_dev, 1e-12);
  for (const auto& w : general->state().omega) EXPECT_EQ(norm2(w), 0.0);
}

// A sheared frictional pile: rebuilding the list (which also re-sorts the pairs) must not change Δs_t.
TEST(ContactHistory, SurvivesRebuildsInAPile) {
  Scene sc = test::scene_with(2e5, 0.88, 0.5);
  sc.n = 150;
  sc.phi_initial = 0.3;
  sc.cell_x = sc.cell_y = 5;
  validate(sc);
  auto sim = make_simulation(sc, make_initial_state(sc));
  for (int k = 0; k < 60000; ++k) sim->step();
  const auto before = sim->contacts();
  std::size_t nonzero = 0;
  for (const auto& c : before) nonzero += norm2(c.xi) > 0;
  ASSERT_GT(nonzero, 20u);
  const auto builds = sim->neighbors().builds;
  sim->rebuild_neighbors();
  EXPECT_EQ(sim->neighbors().builds, builds + 1);
  const auto after = sim->contacts();
  ASSERT_EQ(before.size(), after.size());
  for (std::size_t c = 0; c < before.size(); ++c) {
    EXPECT_EQ(before[c].i, after[c].i);
    EXPECT_EQ(before[c].j, after[c].j);
    EXPECT_EQ(before[c].xi.x, after[c].xi.x);
    EXPECT_EQ(before[c].xi.y, after[c].xi.y);
    EXPECT_EQ(before[c].xi.z, after[c].xi.z);
  }
}

}  // namespace

namespace {

// Spatial sorting (grains renumbered in cell order at each rebuild) changes only the summation order: a 10^4-step
// trajectory of a dense pile agrees with the unsorted one to rounding (1e-9 d), and is exact across a
// checkpoint/restart and across thread counts.
// A pile that has landed and is still creeping (KE per grain below 1e-4 mgd): a fixed dense workload.
State dense_pile(std::int64_t n, double cell) {
  Scene sc = pile_scene(0.5);
  sc.n = n;
  sc.cell_x = sc.cell_y = cell;
  sc.phi_initial = 0.3;
  sc.ke_stop = 1e-4;
  validate(sc);
  auto sim = make_simulation(sc, make_initial_state(sc), SimOptions{1.0, false, 1 << 30});
  auto rec = begin_run(*sim);
  run_to_rest(*sim, sc, 1'000'000, rec, {});
  return sim->state();
}

Scene sorted_scene(std::int64_t n, double cell) {
  Scene sc = pile_scene(0.5);
  sc.n = n;
  sc.cell_x = sc.cell_y = cell;
  sc.phi_initial = 0.3;
  validate(sc);
  return sc;
}

TEST(Sorting, TrajectoryAgreesWithUnsortedToRounding) {
  const State start = dense_pile(300, 6);
  const Scene sc = sorted_scene(300, 6);
  auto plain = make_simulation(sc, start, SimOptions{1.0, false, 1 << 30});
  auto sorted = make_simulation(sc, start, SimOptions{1.0, false, 1});
  for (int k = 0; k < 10000; ++k) {
    plain->step();
    sorted->step();
  }
  ASSERT_FALSE(sorted->state().id.empty()) << "sorting never happened";
  ASSERT_GT(sorted->neighbors().builds, 1);
  const Frame a = snapshot(plain->state()), b = snapshot(sorted->state());
  double dev = 0, moved = 0;
  for (std::size_t i = 0; i < a.pos.size(); ++i) {
    dev = std::max(dev, norm(a.pos[i] - b.pos[i]));
    moved = std::max(moved, norm(a.pos[i] - snapshot(start).pos[i]));
  }
  std::printf("sorted vs unsorted after 1e4 steps: max deviation %.2e d (grains moved up to %.3f d)\n", dev, moved);
  EXPECT_LT(dev, 1e-9);
  EXPECT_GT(moved, 1e-3) << "the pile must move for the check to mean anything";
  // Contacts are reported in grain numbers either way.
  const auto ca = plain->contacts(), cb = sorted->contacts();
  ASSERT_EQ(ca.size(), cb.size());
  for (std::size_t c = 0; c < ca.size(); ++c) {
    EXPECT_EQ(ca[c].i, cb[c].i);
    EXPECT_EQ(ca[c].j, cb[c].j);
    EXPECT_NEAR(ca[c].xi.x, cb[c].xi.x, 1e-9);
  }
}

TEST(Sorting, ExactAcrossCheckpointAndThreadCounts) {
  const State start = dense_pile(1200, 8);
  const Scene sc = sorted_scene(1200, 8);
  const SimOptions sorted_opts{1.0, false, 1};
  auto frames_after = [&](int threads, bool restart) {
    omp_set_num_threads(threads);
    auto sim = make_simulation(sc, start, sorted_opts);
    auto rec = begin_run(*sim);
    for (int k = 0; k < 3000; ++k) sim->step();
    if (restart) {
      const std::string ck = testing::TempDir() + "/sorted_ck_" + std::to_string(::getpid()) + ".h5";
      write_checkpoint(ck, *sim, rec, sc.to_toml(), sc.sha256());
      auto c = read_checkpoint(ck);
      std::remove(ck.c_str());
      sim = make_simulation(sc, std::move(c.state), sorted_opts, &c.carry);
    }
    for (int k = 0; k < 3000; ++k) sim->step();
    return snapshot(sim->state());
  };
  const Frame ref = frames_after(1, false);
  for (auto [threads, restart] : {std::pair{2, false}, std::pair{1, true}, std::pair{2, true}}) {
    const Frame f = frames_after(threads, restart);
    ASSERT_EQ(ref.pos.size(), f.pos.size());
    EXPECT_EQ(0, std::memcmp(ref.pos.data(), f.pos.data(), ref.pos.size() * sizeof(Vec3)))
        << "threads=" << threads << " restart=" << restart;
    EXPECT_EQ(0, std::memcmp(ref.omega.data(), f.omega.data(), ref.omega.size() * sizeof(Vec3)));
  }
  omp_set_num_threads(omp_get_num_procs());
}

// A resume rebuilds the neighbour list from the list's reference positions (integrator.cpp, the resume branch of
// the constructor), so the resumed run's list is the interrupted run's, pair for pair, and so are the energy audit's
// sums, whose lanes follow the pair index. Built from the current positions (before 2026-12-14) the list could hold
// other pairs near the cutoff: no force changed (they do not touch), but energy_elastic one step after a resume
// differed in its last bit (settle, N = 600, resumed at step 88333 of a falling pile). Here a falling gas, where
// pairs cross the cutoff between rebuilds all the time, is resumed from its state and carry every 10 steps.
TEST(Resume, RebuildsTheListItWasUsingAndItsEnergySums) {
  Scene sc = pile_scene(0.5);
  sc.n = 600;
  sc.phi_initial = 0.13;
  validate(sc);
  auto sim = make_simulation(sc, make_initial_state(sc));
  ASSERT_TRUE(sim->energy_audit());
  for (int k = 0; k < 30000; ++k) sim->step();  // the gas falls onto the bed
  const auto builds0 = sim->neighbors().builds;
  int resumes = 0;
  for (int k = 0; k < 4000; ++k) {
    sim->step();
    if (k % 10 != 0) continue;
    const Simulation& now = *sim;
    const Carry c = now.carry();
    auto resumed = make_simulation(sc, now.state(), {}, &c);
    ++resumes;
    ASSERT_EQ(now.neighbors().keys, resumed->neighbors().keys) << "step " << k << ": not the same pairs in order";
    sim->step();
    resumed->step();
    ++k;
    const double ea = sim->energies().elastic, eb = resumed->energies().elastic;
    ASSERT_EQ(0, std::memcmp(&ea, &eb, sizeof ea)) << "step " << k << ": elastic " << ea << " against " << eb;
    const auto& pa = now.state().pos;
    const auto& pb = static_cast<const Simulation&>(*resumed).state().pos;
    ASSERT_EQ(0, std::memcmp(pa.data(), pb.data(), pa.size() * sizeof(Vec3))) << "step " << k;
  }
  EXPECT_EQ(resumes, 400);
  std::printf("%d resumes, %lld list builds in their 4000 steps\n", resumes,
              static_cast<long long>(sim->neighbors().builds - builds0));
  EXPECT_GT(sim->neighbors().builds - builds0, 20) << "the lists must be rebuilt often for the check to mean anything";
}

}  // namespace
