// Energy audit: E_kin + E_el − W_gravity + D stays equal to its initial value; the residual is second order in
// the time step (the dissipation is integrated with the full-step velocities the integrator implies).
#include <gtest/gtest.h>

#include <cstdio>

#include "dem/integrator.hpp"
#include "dem/setup.hpp"
#include "test_support.hpp"

using namespace dem;

namespace {

double settled_residual(double mu, double eps, double dt_factor) {
  Scene sc;
  sc.n = 150;
  sc.cell_x = sc.cell_y = 5;
  sc.phi_initial = 0.3;
  sc.mu = mu;
  sc.restitution = eps;
  sc.dt_factor = dt_factor;
  sc.seed = 3;
  validate(sc);
  auto sim = make_simulation(sc, make_initial_state(sc));
  auto rec = begin_run(*sim);
  EXPECT_TRUE(run_to_rest(*sim, sc, 5'000'000, rec, {}));
  EXPECT_EQ(rec.stop_reason, "ke_stop");
  // The residual is also sampled along the way; it must stay small throughout, not only at the end.
  for (const auto& o : rec.observations) EXPECT_LT(std::fabs(o.energy_residual), 2e-3);
  return energy_residual(*sim, rec);
}

TEST(EnergyAudit, ResidualIsSecondOrderInTheStep) {
  for (double mu : {0.0, 0.5}) {
    const double r1 = settled_residual(mu, 0.26, 0.05);
    const double r2 = settled_residual(mu, 0.26, 0.025);
    std::printf("mu=%.1f eps=0.26: residual %+.3e at the default step, %+.3e at half of it (ratio %.2f)\n", mu, r1, r2,
                r1 / r2);
    EXPECT_LT(std::fabs(r1), 1e-3);
    EXPECT_GT(r1 / r2, 3.0) << "second order expected (ratio 4)";
    EXPECT_LT(r1 / r2, 5.5) << "second order expected (ratio 4)";
  }
}

// Oblique collision without gravity: what the contact takes from the motion is accounted for, up to the
// velocity-Verlet error of the force's kink at first contact (~1e-3 of the energy at the default step, the
// same bound as the elastic test in test_collision.cpp; it averages out over the many phases of a pile).
TEST(EnergyAudit, BinaryCollisionBalances) {
  for (double eps : {0.26, 0.88}) {
    const Scene sc = test::scene_with(2e5, eps, 0.5);
    const State s = test::two_grains({4.495, 5.0, 5}, {0.5, 0.2, 0}, {5.505, 5.05, 5}, {-0.5, 0, 0.1});
    auto sim = make_simulation(sc, s, SimOptions{0.0, false});
    auto rec = begin_run(*sim);
    for (int k = 0; k < 3000; ++k) sim->step();
    const auto e = sim->energies();
    EXPECT_GT(e.dissipated, 0.01) << "the collision happened";
    EXPECT_LT(std::fabs(energy_residual(*sim, rec)), 2e-3) << "eps=" << eps;
  }
}

}  // namespace
