// The simulation state: everything that determines the future of a run. It is plain data (structure of
// arrays), so it can be written out and read back exactly (checkpoint/restart, `--from`).
#pragma once
#include <cstdint>
#include <vector>

#include "dem/grain_array.hpp"
#include "dem/vec3.hpp"

namespace dem {

struct Box {
  double lx = 20, ly = 20;  // periodic in x and y; z is open above the bed
};

// Tangential contact history Δs_t, keyed by the pair (i, j), i < j (j ≥ N is bed sphere j − N).
// Stored sorted by key. The key set is the neighbour list's candidate pairs (ξ = 0 for pairs not
// touching); rekey() carries ξ over when the list is rebuilt, so history survives rebuilds and the
// list itself holds no state.
struct ContactHistory {
  std::vector<std::uint64_t> keys;
  std::vector<Vec3> xi;

  static std::uint64_t key(std::uint32_t i, std::uint32_t j) { return (static_cast<std::uint64_t>(i) << 32) | j; }
  // Replace the key set by `new_keys` (sorted), keeping ξ of surviving keys and zero for new ones.
  void rekey(const std::vector<std::uint64_t>& new_keys) {
    std::vector<Vec3> nxi(new_keys.size());
    std::size_t a = 0;
    for (std::size_t b = 0; b < new_keys.size(); ++b) {
      while (a < keys.size() && keys[a] < new_keys[b]) ++a;
      if (a < keys.size() && keys[a] == new_keys[b]) nxi[b] = xi[a];
    }
    keys = new_keys;
    xi = std::move(nxi);
  }
};

// Energy dissipated since the start of the run (mgd), integrated every step (see integrator.hpp).
struct EnergyLedger {
  double normal_dashpot = 0;      // Σ f m_eff γ_n v_n² δt
  double tangential_dashpot = 0;  // tangential work not stored in the spring, while sticking
  double coulomb = 0;             // the same while sliding (|F_t| capped at μ|F_n|)
  double total() const { return normal_dashpot + tangential_dashpot + coulomb; }
};

struct State {
  std::uint32_t grain_of(std::size_t slot) const { return id.empty() ? static_cast<std::uint32_t>(slot) : id[slot]; }
  std::int64_t n = 0;  // grains
  // Grain number of each storage slot when the simulation keeps grains sorted by cell for memory locality
  // (N ≥ SimOptions::sort_min); empty means slot = grain number. Outputs are always in grain numbers.
  std::vector<std::uint32_t> id;
  Box box;
  GrainArray pos = grain_array(grain_slot::pos), vel = grain_array(grain_slot::vel);  // grains
  GrainArray omega = grain_array(grain_slot::omega);  // spins; empty in the frictionless variant
  std::vector<Vec3> bed;                              // frozen bed sphere centres
  std::int64_t step = 0;
  double time = 0;
  ContactHistory history;  // empty in the frictionless variant
  bool ke_armed = false;   // the ke_stop criterion is active (see run_to_rest)
  EnergyLedger dissipated;
};

}  // namespace dem
