// Time integration: velocity Verlet in the form of LAMMPS `fix nve/sphere`, composed with the pair loop of
// the contact law (contact_law.hpp). One call to Simulation::step() does, in this order:
//
//   1. half kick   v ← v + (δt/2)(F/m − g ẑ),   ω ← ω + (δt/2) T/I          (I = m d²/10)
//   2. drift       x ← x + δt v
//   3. neighbour list rebuilt if some grain moved more than skin/2 since the last build (x, y wrapped then;
//      contact history re-keyed, so it survives the rebuild)
//   4. forces      pair loop at the new positions with the half-step velocities v, ω (so the dashpots and
//                  the Δs_t increment see half-step velocities, as in LAMMPS); Δs_t ← Δs_t + v_tr δt
//   5. half kick   as 1, with the new forces;  KE per grain (translational + rotational) summed here
//   6. step ← step + 1, t ← t + δt
//
// After step(): positions, velocities, spins, forces and Δs_t all belong to time t; the forces are those of
// step 4 (evaluated with half-step velocities). Before the first step, forces are evaluated once at t = 0
// without a history increment (LAMMPS "setup").
//
// Determinism: every pair is computed by exactly one thread and its force stored per pair; each grain then
// sums its pairs in a fixed order (its own row, then the transposed list). Kinetic energy is summed in
// fixed blocks of 4096 grains. No atomics, so results do not depend on the thread count.
//
// Frictionless variant: Simulation<false, L> stores no Δs_t and no spins, and evaluates no tangential force.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/neighbor.hpp"
#include "dem/scene.hpp"
#include "dem/state.hpp"

namespace dem {

// Diagnostic raised by a numerical guard (NaN/Inf, excessive overlap).
struct GuardError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Observation {
  std::int64_t step;
  double time;
  double ke;             // mean KE per grain, mgd
  std::int64_t contacts; // touching pairs
  double max_overlap;    // d
};

// One contact of the current state (from the last force evaluation).
struct Contact {
  std::uint32_t i, j;    // i < j; j ≥ N: bed sphere j − N
  double overlap;
  Vec3 normal;           // n_ij
  double fn;             // signed, damping included
  Vec3 ft;               // on i
  Vec3 xi;               // Δs_t (zero when frictionless)
};

// Type-erased simulation: the law and the friction variant are chosen once, in make_simulation().
class Simulation {
 public:
  virtual ~Simulation() = default;
  virtual void step() = 0;
  virtual State& state() = 0;
  virtual const State& state() const = 0;
  virtual double kinetic_energy() const = 0;  // mean per grain, from the last step
  virtual std::int64_t contact_count() const = 0;
  virtual double max_overlap() const = 0;
  virtual std::uint32_t max_overlap_grain() const = 0;
  virtual double bed_force_z() const = 0;     // total downward force of the grains on the bed, mg
  virtual std::vector<Contact> contacts() const = 0;
  virtual const NeighborList& neighbors() const = 0;
  virtual double dt() const = 0;
  virtual bool frictional() const = 0;
  // Rebuild the neighbour list now (re-keys the contact history; forces are left as they were).
  virtual void rebuild_neighbors() = 0;
  // Re-evaluate forces at the current state without incrementing Δs_t (after editing the state).
  virtual void refresh_forces() = 0;
};

// Options that are not part of a scene (tests and diagnostics only).
struct SimOptions {
  double gravity = 1.0;        // g in units of g: 0 isolates binary collisions in tests
  bool force_general = false;  // run the general (frictional) path even at μ = 0
};
std::unique_ptr<Simulation> make_simulation(const Scene& scene, State initial, SimOptions options = {});

// Runs until KE per grain < ke_stop (once armed) or `max_steps` steps; samples observables every
// `observe_every` steps and calls `frame(step)` every `frame_every` steps (when > 0) and `progress` about
// every 10 s of wall time. Throws GuardError on NaN/Inf or an overlap above scene.max_overlap.
struct RunResult {
  std::string stop_reason;  // "ke_stop" or "max_steps"
  std::int64_t steps = 0;   // steps taken in this call
  double wall_seconds = 0;
  std::vector<Observation> observations;
};
RunResult run_to_rest(Simulation& sim, const Scene& scene, std::int64_t max_steps,
                      const std::function<void(const Simulation&)>& on_frame,
                      const std::function<void(const std::string&)>& progress);

}  // namespace dem
