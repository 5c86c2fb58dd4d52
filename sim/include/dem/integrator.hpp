// Time integration: velocity Verlet in the form of LAMMPS `fix nve/sphere`, composed with the pair loop of
// the contact law (contact_law.hpp). One call to Simulation::step() does, in this order:
//
//   1. half kick   v ← v + (δt/2)(F/m − g ẑ),   ω ← ω + (δt/2) T/I          (I = m d²/10)
//   2. drift       x ← x + δt v
//   3. neighbour list rebuilt if some grain moved more than skin/2 since the last build (x, y wrapped then;
//      contact history re-keyed, so it survives the rebuild); without the energy audit, the active list (pairs
//      within d + active_skin, SimOptions) rebuilt after that or if some grain moved more than active_skin/2, or,
//      while the skin wanted is wider than SimOptions::active_skin, once a list has stood 256 steps (the skin adapts
//      to how lists end: SimOptions::active_skin_max).
//      (Without the audit the skin/2 test is left out of step 2 while the active list's displacement bound
//      proves it false, and done exactly when that bound lapses: the same rebuild steps. Hot grains, fast at the
//      active list's build, have all their pairs listed and are not displacement-tested for it; while there are
//      any, the skin/2 test is done in full. SimOptions::active_hot_steps.)
//   4. forces      pair loop at the new positions with the half-step velocities v, ω (so the dashpots and
//                  the Δs_t increment see half-step velocities, as in LAMMPS); Δs_t ← Δs_t + v_tr δt;
//                  dissipated energy integrated with the same velocities
//   5. half kick   as 1, with the new forces;  KE per grain (translational + rotational) summed here.
//                  (Without the audit step 4 does this for each block of 256 grains right after summing its
//                  forces, in the SIMD gather or after the scalar one: the same operations, so the same bits;
//                  its time then counts as forces in StepTiming.)
//   6. step ← step + 1, t ← step·δt
//
// Pipelined steps (no audit, N ≥ SimOptions::pipeline_min, grains sorted, no hot grains): when the last step's
// figures bound every grain's displacement from its active-list reference after this step's drift below
// active_skin/2 (largest |x − x_active| + δt × largest |v + (δt/2)(F/m − g ẑ)|, with a rounding margin), step 3
// can build nothing, and steps 1–2, 4 and 5 run as one sweep in storage order over stages of four 256-grain blocks:
// drift the grains the stage's pairs reach, compute its pairs (i < j, so its blocks' pairs are then all done), gather
// and kick its blocks (on 2 threads: two ranges, and the blocks with partners in the other range after a barrier). Each
// grain and each pair gets the same operations on the same values as in the three passes, so the same bits whatever the
// thread count (tests/sim/test_simd.cpp, Pipeline); the drift's own rebuild tests still run and must come out false
// (std::logic_error otherwise). What holds after the step is the same.
//
// After step(): positions, velocities, spins, forces and Δs_t all belong to time t; the forces are those of
// step 4 (evaluated with half-step velocities). Before the first step, forces are evaluated once at t = 0
// without a history increment (LAMMPS "setup"). What the integrator carries from one step to the next
// beyond the State is the force and torque of the last evaluation and the neighbour-list reference
// positions (Carry): a checkpoint stores them, so a resumed run is bitwise identical.
//
// Determinism: every pair is computed by exactly one thread and its force stored per pair; each grain then
// sums its pairs in a fixed order (its own row, then the transposed list). Energies are summed in fixed
// blocks (256 grains, 1024 pairs; within a block grain or pair k adds to lane k mod 8 and the 8 lanes are added
// in order, the same for the scalar and the SIMD loops: pairs::KeLanes, PairSums) and the block sums added in
// order. No atomics, so
// results depend neither on the thread count nor on the kernel (PairKernel).
//
// Energy audit: E_kin + E_el − W_g + D = E_kin(0) + E_el(0), with W_g = m g Σ(z_0 − z) the work of gravity,
// E_el = Σ k_n δ²/2 (Hertz: (2/5) k_n δ^{5/2}) + Σ f k_t |Δs_t|²/2, and D the dissipated energy (EnergyLedger).
// The dashpot work is taken as F_d·v(t+δt) δt (the pair loop's half-step part plus a per-grain correction
// (δt²/2) a·F_d), consistent with what velocity Verlet does to the kinetic energy, so the residual is second
// order in δt (measured in tests/sim/test_energy.cpp: ratio 4.0 for a halved step).
//
// Frictionless variant: Simulation<false, L> stores no Δs_t and no spins, and evaluates no tangential force.
// Without the energy audit (scene key run.energy_audit = false, a compile-time variant like the frictionless
// one) nothing of the audit is computed: no elastic or dissipated energy, no dashpot parts of the pair forces,
// no per-grain correction. Positions, velocities, spins, Δs_t, contacts and max overlap are bitwise those of the
// audited run (the same operations in the same order; tests/sim/test_simd.cpp).
#pragma once
#include <algorithm>
#include <csignal>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/neighbor.hpp"
#include "dem/scene.hpp"
#include "dem/state.hpp"

namespace dem {

// Diagnostic raised by a numerical guard.
struct GuardError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Observation {
  std::int64_t step;
  double time;
  double ke;               // mean KE per grain, mgd
  std::int64_t contacts;   // touching pairs
  double max_overlap;      // d
  double energy_residual;  // relative residual of the energy balance (NaN without the energy audit)
};

// One contact of the current state (from the last force evaluation).
struct Contact {
  std::uint32_t i, j;  // i < j; j ≥ N: bed sphere j − N
  double overlap;
  Vec3 normal;  // n_ij
  double fn;    // signed, damping included
  Vec3 ft;      // on i
  Vec3 xi;      // Δs_t (zero when frictionless)
};

// What velocity Verlet carries between steps besides the State.
struct Carry {
  std::vector<Vec3> force, torque, pos_at_build;
};

struct StepTiming {
  // Wall seconds since construction: forces and integration sampled (1 step in 16, ×16); neighbor is the time of
  // every step that built a list (neighbour or active), timed in full.
  double neighbor = 0, forces = 0, integration = 0;
  std::int64_t steps = 0;
  std::int64_t active_builds = 0;     // builds of the active list (no-audit variant; integrator.cpp)
  std::int64_t nl_tests_skipped = 0;  // steps whose neighbour-list test the active list's bound made unnecessary
  std::int64_t pipelined_steps = 0;   // steps run as one pipelined sweep (no-audit variant; integrator.cpp), timed
                                      // wholly as forces
  double active_skin = 0;             // d, of the active list standing now (no-audit variant; SimOptions)
};

struct Energies {
  double kinetic = 0;     // total, mgd
  double elastic = 0;     // stored in contacts (0 without the energy audit: not computed)
  double potential = 0;   // m g Σ z
  double dissipated = 0;  // EnergyLedger::total() (0 without the energy audit)
};

// Type-erased simulation: the law, the friction variant and the energy-audit variant are chosen once, in
// make_simulation().
class Simulation {
 public:
  virtual ~Simulation() = default;
  virtual void step() = 0;
  // For editing the state: edits belong between this call and the next step() (the integrator re-reads what it
  // caches: the active list's Δs_t and displacement bounds). An edit through a State& kept from an earlier call
  // bypasses that: it can leave a list stale, and a pipelined step then throws std::logic_error (its bound no
  // longer holds) with the step half done. The const overload is for reading.
  virtual State& state() = 0;
  virtual const State& state() const = 0;
  virtual double kinetic_energy() const = 0;  // mean per grain (trans. + rot.), after the last step
  virtual Energies energies() const = 0;
  virtual std::int64_t contact_count() const = 0;
  virtual double max_overlap() const = 0;
  virtual std::uint32_t max_overlap_grain() const = 0;
  virtual double bed_force_z() const = 0;  // total downward force of the grains on the bed, mg
  virtual std::vector<Contact> contacts() const = 0;
  virtual const NeighborList& neighbors() const = 0;
  virtual StepTiming timing() const = 0;
  virtual Carry carry() const = 0;
  virtual double dt() const = 0;
  virtual bool frictional() const = 0;
  // Whether the energy audit is computed (scene key run.energy_audit).
  virtual bool energy_audit() const = 0;
  // Rebuild the neighbour list now (re-keys the contact history; forces are left as they were).
  virtual void rebuild_neighbors() = 0;
  // Re-evaluate forces at the current state without incrementing Δs_t (after editing the state).
  virtual void refresh_forces() = 0;
  // The pair kernel in use: "scalar", "avx2" or "avx512" (see PairKernel).
  virtual const char* pair_kernel() const = 0;
};

// Which pair-loop kernel runs. The SIMD kernels (Hooke law; Hertz always runs the scalar one) compute every pair
// with the same IEEE operations in the same order as the scalar kernel, so trajectories and energy audits are
// bitwise identical whichever runs. automatic: the widest this CPU runs, unless the environment variable
// DEM_SIMD says otherwise (off = scalar, avx2). A kernel the CPU lacks falls back to the next narrower one.
enum class PairKernel { automatic, scalar, avx2, avx512 };

// Options that are not part of a scene (tests and diagnostics only).
struct SimOptions {
  double gravity = 1.0;        // g in units of g: 0 isolates binary collisions in tests
  bool force_general = false;  // run the general (frictional) path even at μ = 0
  // Grains are re-sorted by cell at every neighbour-list rebuild when N ≥ sort_min (memory locality).
  std::int64_t sort_min = 4096;
  PairKernel pair_kernel = PairKernel::automatic;
  // Without the energy audit the pair loop visits only the pairs closer than d + active_skin (capped at the skin)
  // when its list was built, rebuilt once a grain has moved active_skin/2 (step 3). Speed only: the trajectory is
  // the same for any value.
  double active_skin = 0.01;
  // The active skin adapts between active_skin and active_skin_max (capped at skin/2) to how its lists end
  // (integrator.cpp, adapt_active_skin): twice as wide after a list that a grain's displacement ended within 16 steps
  // (a falling or landing pile), half as wide after one that a neighbour-list rebuild ended or that stood 256 steps;
  // narrowed at a build to what keeps the neighbour-list test bounded. active_skin_max = active_skin: fixed. Speed
  // only.
  double active_skin_max = 1e300;
  // Hot grains: a grain fast enough at the active list's build to move active_skin/2 within active_hot_steps steps
  // has all its neighbour-list pairs put in the active list and is left out of the active list's displacement test
  // (a relaxing pile's few bouncing grains would otherwise rebuild it every few steps); none when more than 1/16 of
  // the grains are that fast (a falling gas). 0: no hot grains. Speed only, like active_skin.
  double active_hot_steps = 40;
  // Without the audit, piles of at least this many grains (sorted: sort_min) run each step for which no list is due
  // as one pipelined sweep over the grains instead of three passes (integrator.cpp, pipelined_step). Speed only:
  // the trajectory is bitwise the same for any value.
  std::int64_t pipeline_min = 8192;
};
// `carry` (from a checkpoint) restores the forces and list reference positions instead of evaluating
// forces afresh; positions are then not re-wrapped.
std::unique_ptr<Simulation> make_simulation(const Scene& scene, State initial, SimOptions options = {},
                                            const Carry* carry = nullptr);

// A frame of the trajectory (x, y wrapped into the cell), in grain numbers (whatever the storage order).
struct Frame {
  std::int64_t step;
  double time;
  std::vector<Vec3> pos, vel, omega;
};
Frame snapshot(const State& s);

// Everything run_to_rest accumulates; part of a checkpoint.
struct RunRecord {
  std::int64_t first_step = 0;  // step at which this run started (0, or that of a --from state)
  std::vector<Observation> observations;
  std::vector<Frame> frames;
  double wall_seconds = 0;      // accumulated over resumes
  double energy0 = 0;           // E_kin + E_el at first_step (energy balance reference)
  double potential0 = 0;        // m g Σ z at first_step
  double ke_peak = 0;           // largest KE per grain seen
  bool settling_began = false;  // KE fell below 10³ ke_stop after peaking above 10⁵ ke_stop (KE-growth guard)
  double z_limit = 0;           // escape guard: z_max(0) + 100 d + 10 max_i KE_i(0)/(m g)
  std::string stop_reason;      // "ke_stop", "max_steps", or "" while running
};

struct RunHooks {
  std::function<void(const std::string&)> progress;                     // ~every 10 s
  std::function<bool()> checkpoint_due;                                 // polled every 1024 steps
  std::function<void(const Simulation&, const RunRecord&)> checkpoint;  // write one
  const volatile std::sig_atomic_t* stop_flag = nullptr;                // set by SIGTERM/SIGINT
};

// The KE-growth guard's limit, KE per grain in mgd: 10⁶ ke_stop, but never below 10⁻² mgd. The guard is there for
// energy a too-long step creates, which grows without bound. A pile near rest also has real bursts: a late
// rearrangement releases gravitational energy whatever k_n is. In the project's cached runs with ke_stop ≤ 1e-8
// (N = 500 … 8000, k_n ≤ 2e6, sampled every 1000 steps) the KE per grain after settling began reached 2·10⁻⁴ mgd,
// and rose up to 2400-fold from a trough (k_n = 2e6: 1.4e-8 → 3.3e-5 mgd). So 10⁶ ke_stop alone would stop the
// stiff runs, whose ke_stop is scaled down (1e-11 at k_n = 2e9: a limit of 1e-5 mgd). At the default ke_stop = 1e-8
// both terms are 10⁻².
inline double ke_growth_limit(double ke_stop) { return std::max(1e6 * ke_stop, 1e-2); }

// Starts a record for a run beginning at the simulation's current state.
RunRecord begin_run(const Simulation& sim);

// Runs until KE per grain < ke_stop (once armed: after it first exceeded 10 ke_stop, or at once for a --from
// state) or until step − first_step = max_steps. Samples observables every observe_every steps, frames every
// frame_every steps (and first/last). Returns true when finished, false when stopped by *stop_flag (the
// caller then checkpoints). Guards (GuardError): NaN/Inf; overlap > max_overlap; a grain below the bed
// (z < −d) or far above the pile (z > record.z_limit); KE growing above ke_growth_limit(ke_stop) after settling
// began.
bool run_to_rest(Simulation& sim, const Scene& scene, std::int64_t max_steps, RunRecord& record, const RunHooks& hooks);

// Relative residual of the energy balance for the record's reference; NaN without the energy audit.
double energy_residual(const Simulation& sim, const RunRecord& record);

}  // namespace dem
