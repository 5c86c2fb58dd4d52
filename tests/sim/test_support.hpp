// Helpers shared by the simulator tests.
#pragma once
#include <string>

#include "dem/scene.hpp"
#include "dem/state.hpp"

namespace dem::test {

// A valid scene with the given contact parameters (restitution ε, or γ_n when eps < 0).
inline Scene scene_with(double kn, double eps, double mu, double dt_factor = 0.05) {
  Scene s;
  s.n = 2;
  s.cell_x = s.cell_y = 10;
  s.kn = kn;
  if (eps >= 0) {
    s.restitution = eps;
    s.gamma_n.reset();
  } else {
    s.gamma_n = 0.0;
    s.restitution.reset();
  }
  s.mu = mu;
  s.dt_factor = dt_factor;
  validate(s);
  return s;
}

// Two free grains in the 10 d × 10 d cell of scene_with(): positions and velocities of grains 0 and 1.
inline State two_grains(Vec3 p0, Vec3 v0, Vec3 p1, Vec3 v1) {
  State s;
  s.box = Box{10, 10};
  s.n = 2;
  s.pos = {p0, p1};
  s.vel = {v0, v1};
  return s;
}

inline std::string bin_dir() { return SILBERT_BIN_DIR; }

}  // namespace dem::test
