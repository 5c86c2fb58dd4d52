// Stiff and extreme cases (issue 7): each settles with no guard tripping, no grain lost or below the bed,
// an energy-balance residual of at most 1e-3, and reports its largest overlap. Plus the case for double
// precision: the k_n = 2e9 overlaps (~1e-8 d) are resolved by double positions, not by float ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <ostream>

#include "dem/integrator.hpp"
#include "dem/setup.hpp"
#include "test_support.hpp"

using namespace dem;

namespace {

struct Extreme {
  const char* name;
  double kn, eps, mu, phi_i, initial_ke;
  bool hertz;
  double gamma_n;  // Hertz only
};

// Without this GoogleTest prints the struct as raw bytes (the name pointer and padding included), and
// gtest_discover_tests puts that dump into the CTest names, which then change from build to build.
void PrintTo(const Extreme& c, std::ostream* os) { *os << c.name; }

Scene scene_of(const Extreme& c) {
  Scene sc;
  sc.n = 40;
  sc.cell_x = sc.cell_y = 3;
  sc.kn = c.kn;
  sc.mu = c.mu;
  sc.phi_initial = c.phi_i;
  sc.initial_ke = c.initial_ke;
  sc.seed = 17;
  if (c.hertz) {
    sc.law = LawKind::hertz;
    sc.gamma_n = c.gamma_n;
    sc.restitution.reset();
  } else {
    sc.restitution = c.eps;
  }
  sc.max_steps = 100'000'000;
  validate(sc);
  return sc;
}

struct Settled {
  std::unique_ptr<Simulation> sim;
  RunRecord rec;
};

Settled settle(const Extreme& c) {
  const Scene sc = scene_of(c);
  Settled s{make_simulation(sc, make_initial_state(sc)), {}};
  s.rec = begin_run(*s.sim);
  EXPECT_NO_THROW(EXPECT_TRUE(run_to_rest(*s.sim, sc, sc.max_steps, s.rec, {}))) << c.name;
  return s;
}

class ExtremeCase : public ::testing::TestWithParam<Extreme> {};

TEST_P(ExtremeCase, SettlesWithinGuardsAndBalancesEnergy) {
  const auto& c = GetParam();
  const auto s = settle(c);
  const Scene sc = scene_of(c);
  EXPECT_EQ(s.rec.stop_reason, "ke_stop") << c.name;
  const auto& st = s.sim->state();
  ASSERT_EQ(st.pos.size(), 40u);
  for (const auto& p : st.pos) {
    EXPECT_GT(p.z, 0.0) << c.name << ": grain below the bed";
    EXPECT_LT(p.z, 20.0) << c.name << ": grain not in the pile";
  }
  const double res = energy_residual(*s.sim, s.rec);
  std::printf("%-18s steps %10lld  max overlap %.3e d  energy residual %+.2e  dissipated n/t/c %.3g %.3g %.3g mgd\n",
              c.name, static_cast<long long>(st.step), s.sim->max_overlap(), res, st.dissipated.normal_dashpot,
              st.dissipated.tangential_dashpot, st.dissipated.coulomb);
  EXPECT_LE(std::fabs(res), 1e-3) << c.name;
  EXPECT_LT(s.sim->max_overlap(), sc.max_overlap);
}

INSTANTIATE_TEST_SUITE_P(Table, ExtremeCase,
                         ::testing::Values(Extreme{"kn2e9_eps026", 2e9, 0.26, 0.5, 0.3, 0, false, 0},
                                           Extreme{"kn2e9_eps088", 2e9, 0.88, 0.5, 0.3, 0, false, 0},
                                           Extreme{"hertz_kn2e9", 2e9, 0, 0.5, 0.3, 0, true, 5000},
                                           Extreme{"mu10", 2e5, 0.88, 10, 0.3, 0, false, 0},
                                           Extreme{"eps026", 2e5, 0.26, 0.5, 0.3, 0, false, 0},
                                           Extreme{"phi002", 2e5, 0.88, 0.5, 0.02, 0, false, 0},
                                           Extreme{"phi030", 2e5, 0.88, 0.5, 0.30, 0, false, 0},
                                           Extreme{"ke100", 2e5, 0.88, 0.5, 0.13, 100, false, 0},
                                           Extreme{"frictionless_kn2e9", 2e9, 0.26, 0.0, 0.3, 0, false, 0}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

// The KE-growth guard (integrator.hpp, ke_growth_limit). A late rearrangement of a pile near rest is not energy
// creation, even at the scaled-down ke_stop of the stiffest runs (1e-11, whose 10^6 ke_stop was the limit until
// 2026-12-13): here the top grain of a settled pile is lifted 0.3 d and falls back, 7.5e-3 mgd per grain. Energy
// appearing above 1e-2 mgd per grain after settling began still stops the run.
TEST(Guards, ALateBurstAtATinyKeStopIsNotAnErrorButRunawayEnergyIs) {
  const auto settled = settle(Extreme{"pile", 2e5, 0.88, 0.5, 0.3, 0, false, 0});
  Scene sc = scene_of(Extreme{"pile", 2e5, 0.88, 0.5, 0.3, 0, false, 0});
  sc.ke_stop = 1e-11;
  sc.max_steps = 100'000;
  validate(sc);
  const State& at_rest = settled.sim->state();
  const auto top = static_cast<std::size_t>(
      std::max_element(at_rest.pos.begin(), at_rest.pos.end(), [](Vec3 a, Vec3 b) { return a.z < b.z; }) -
      at_rest.pos.begin());
  {
    State lifted = at_rest;
    lifted.pos[top].z += 0.3;
    auto sim = make_simulation(sc, std::move(lifted));
    RunRecord rec = begin_run(*sim);
    rec.settling_began = true;  // as after a long relaxation
    bool finished = false;
    EXPECT_NO_THROW(finished = run_to_rest(*sim, sc, sc.max_steps, rec, {}));
    EXPECT_TRUE(finished);
    EXPECT_GT(rec.ke_peak, 1e6 * sc.ke_stop) << "the burst must exceed the old limit";
    EXPECT_LT(rec.ke_peak, ke_growth_limit(sc.ke_stop));
  }
  {
    State kicked = at_rest;
    kicked.vel[top] = Vec3{0, 0, 3};  // 4.5 mgd, 0.11 mgd per grain
    auto sim = make_simulation(sc, std::move(kicked));
    RunRecord rec = begin_run(*sim);
    rec.settling_began = true;
    EXPECT_THROW(run_to_rest(*sim, sc, sc.max_steps, rec, {}), GuardError);
  }
}

// Double precision is needed: at k_n = 2e9 overlaps are ~1e-8 d at heights of several d, where a float
// resolves only ~5e-7 d. Recomputing the overlaps from float positions gets most of them wrong by more
// than their own size, while double positions resolve them to ~1e-15 d.
TEST(Precision, StiffOverlapsNeedDoublePositions) {
  const auto s = settle(Extreme{"kn2e9_eps026", 2e9, 0.26, 0.5, 0.3, 0, false, 0});
  const auto contacts = s.sim->contacts();
  const auto& st = s.sim->state();
  ASSERT_GT(contacts.size(), 40u);
  std::size_t float_wrong = 0;
  double max_delta = 0;
  for (const auto& c : contacts) {
    const Vec3 pi = st.pos[c.i];
    const Vec3 pj = c.j < st.n ? st.pos[c.j] : st.bed[c.j - st.n];
    auto overlap_of = [&](auto cast) {
      Vec3 a{cast(pi.x), cast(pi.y), cast(pi.z)}, b{cast(pj.x), cast(pj.y), cast(pj.z)};
      Vec3 d = min_image(a - b, st.box);
      return 1.0 - norm(d);
    };
    const double d_double = overlap_of([](double x) { return x; });
    const double d_float = overlap_of([](double x) { return static_cast<double>(static_cast<float>(x)); });
    EXPECT_NEAR(d_double, c.overlap, 1e-14);
    if (std::fabs(d_float - d_double) > d_double) ++float_wrong;
    max_delta = std::max(max_delta, d_double);
  }
  std::printf("k_n = 2e9: %zu contacts, max overlap %.2e d; float positions misjudge %zu of them by more than 100%%\n",
              contacts.size(), max_delta, float_wrong);
  EXPECT_LT(max_delta, 1e-6);
  EXPECT_GT(float_wrong, contacts.size() / 2);
}

}  // namespace
