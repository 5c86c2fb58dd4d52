// Cell list + Verlet list with a skin. Half list: pairs (i, j) with i < j among grains, plus grain–bed
// pairs (i, N + b); bed–bed pairs are never built. Rows are sorted by j, so the list is sorted by the
// ContactHistory key. The list is rebuilt only when some grain has moved more than skin/2 since the last
// build (then no pair can have come closer than the cut-off unnoticed).
#pragma once
#include <cstdint>
#include <vector>

#include "dem/grain_array.hpp"
#include "dem/state.hpp"

namespace dem {

struct NeighborList {
  double cutoff = 1.1;                   // d + skin
  std::vector<std::uint32_t> row_start;  // [N+1] into j
  std::vector<std::uint32_t> j;          // partner of pair k
  std::vector<std::uint32_t> i_of;       // owner of pair k
  std::vector<std::uint64_t> keys;       // ContactHistory key of pair k
  // Transpose for the deterministic gather: pairs in which grain g is the second member, in pair order.
  std::vector<std::uint32_t> rev_start;  // [N+1]
  std::vector<std::uint32_t> rev_pair;
  GrainArray pos_at_build = grain_array(grain_slot::pos_at_build);
  std::int64_t builds = 0;
  std::uint64_t candidates = 0;  // distance tests of the last build (the search's work)
  // build()'s row buffers, one per range of grains, kept so that rebuilds allocate nothing (no meaning between
  // builds; their size is their capacity, not the number of entries).
  std::vector<std::vector<std::uint32_t>> scratch;

  // Builds the list; with `wrap`, first wraps x, y of the grains into [0, L).
  void build(State& s, double skin, bool wrap = true);
  // True when some grain moved more than skin/2 since the last build.
  bool needs_rebuild(const State& s, double skin) const;
  std::size_t size() const { return j.size(); }
};

// Minimum-image separation r_i − r_j (x and y periodic).
inline Vec3 min_image(Vec3 d, const Box& b) {
  if (d.x > 0.5 * b.lx) d.x -= b.lx;
  else if (d.x < -0.5 * b.lx) d.x += b.lx;
  if (d.y > 0.5 * b.ly) d.y -= b.ly;
  else if (d.y < -0.5 * b.ly) d.y += b.ly;
  return d;
}

// The grains' cell-order keys: cells of side ≥ 1 + skin (the list's x, y cells), layers of 1 + skin from the
// lowest grain, key = (layer · ny + cy) · nx + cx. The simulation stores grains sorted by these keys
// (SimulationImpl::sort_grains), and NeighborList::build lays its layers on the same boundaries, so that the
// cells before a grain's own hold only lower numbers and its search skips them.
std::vector<std::uint64_t> cell_order_keys(const State& s, double skin);

// O(N²) reference search (tests): sorted keys of all pairs closer than `cutoff`.
std::vector<std::uint64_t> brute_force_pairs(const State& s, double cutoff);

}  // namespace dem
