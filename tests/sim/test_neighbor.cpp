// The neighbour list against an O(N²) search, across the periodic boundary; history across rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "dem/integrator.hpp"
#include "dem/neighbor.hpp"
#include "dem/rng.hpp"
#include "dem/setup.hpp"
#include "test_support.hpp"

using namespace dem;

namespace {

State random_state(std::uint64_t seed, std::size_t n, double lx, double ly, double h) {
  Rng rng(seed, 7);
  State s;
  s.n = static_cast<std::int64_t>(n);
  s.box = Box{lx, ly};
  for (std::size_t i = 0; i < n; ++i) s.pos.push_back({rng.uniform(0, lx), rng.uniform(0, ly), rng.uniform(0.3, h)});
  s.vel.assign(n, Vec3{});
  s.bed = make_bed(s.box, seed);
  return s;
}

TEST(NeighborList, EqualsBruteForceOnRandomPeriodicConfigurations) {
  struct Geo {
    double lx, ly;
  };
  // Cells of side ≥ 1.3: 1, 2, 3, 4 and more per side (x runs of one cell, the whole row, and split at a periodic
  // edge), and 25 × 25 for the threaded search (≥ 1024 grains).
  for (auto [lx, ly] :
       {Geo{10, 10}, Geo{2.0, 2.5}, Geo{3.3, 7.1}, Geo{20, 5}, Geo{4.0, 3.9}, Geo{5.3, 1.2}, Geo{25, 25}}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      State s = random_state(seed, static_cast<std::size_t>(lx * ly * 2), lx, ly, 4.0);
      NeighborList nl;
      nl.build(s, 0.3);
      const auto ref = brute_force_pairs(s, nl.cutoff);
      ASSERT_EQ(nl.keys, ref) << "lx=" << lx << " ly=" << ly << " seed=" << seed;
      // Transposed list: each grain-partner pair appears exactly once.
      std::size_t grain_pairs = 0;
      for (auto j : nl.j)
        if (j < s.n) ++grain_pairs;
      EXPECT_EQ(nl.rev_pair.size(), grain_pairs);
    }
  }
}

// The grains renumbered in the simulation's cell order (cell_order_keys, ties by number: SimulationImpl::sort_grains).
State cell_ordered(const State& s, double skin) {
  const std::vector<std::uint64_t> key = cell_order_keys(s, skin);
  std::vector<std::size_t> order(key.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
  State o = s;
  for (std::size_t i = 0; i < order.size(); ++i) o.pos[i] = s.pos[order[i]];
  return o;
}

// With grains in cell order the search skips the cells and members that hold only lower numbers (about half of
// the candidates): the list is unchanged, and the work is smaller than for the same grains in random order.
TEST(NeighborList, CellOrderedGrainsGiveTheSameListWithFewerCandidates) {
  for (auto [lx, ly] : {std::pair{25.0, 25.0}, std::pair{10.0, 10.0}, std::pair{3.3, 7.1}}) {
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      const State s = random_state(seed, static_cast<std::size_t>(lx * ly * 6), lx, ly, 6.0);
      State sorted = cell_ordered(s, 0.1);
      NeighborList random_order, cell_order;
      State unsorted = s;
      random_order.build(unsorted, 0.1);
      cell_order.build(sorted, 0.1);
      ASSERT_EQ(cell_order.keys, brute_force_pairs(sorted, cell_order.cutoff)) << "lx=" << lx << " seed=" << seed;
      ASSERT_EQ(random_order.keys, brute_force_pairs(unsorted, random_order.cutoff));
      std::printf("lx=%g seed=%llu: candidates %llu in cell order, %llu in random order\n", lx,
                  static_cast<unsigned long long>(seed), static_cast<unsigned long long>(cell_order.candidates),
                  static_cast<unsigned long long>(random_order.candidates));
      // 0.68 here; 0.86 with the list's layers a fraction of a layer off the sort's (its grid from the bed up).
      EXPECT_LT(cell_order.candidates, 0.75 * random_order.candidates) << "lx=" << lx << " seed=" << seed;
    }
  }
  // A grain flung far above the pile stretches the layers (the cell-count cap): the list is still exact.
  State s = cell_ordered(random_state(3, 600, 10, 10, 6.0), 0.1);
  s.pos[599].z = 5e6;
  NeighborList nl;
  nl.build(s, 0.1);
  EXPECT_EQ(nl.keys, brute_force_pairs(s, nl.cutoff));
}

TEST(NeighborList, CrossesThePeriodicBoundary) {
  State s;
  s.n = 2;
  s.box = Box{5, 5};
  s.pos = {{0.1, 2.5, 2}, {4.95, 2.5, 2}};  // 0.15 apart through x = 0
  s.vel.assign(2, Vec3{});
  NeighborList nl;
  nl.build(s, 0.1);
  ASSERT_EQ(nl.size(), 1u);
  EXPECT_EQ(nl.keys[0], ContactHistory::key(0, 1));
}

TEST(ContactHistory, RekeyKeepsSurvivorsAndZeroesNewPairs) {
  ContactHistory h;
  h.keys = {ContactHistory::key(0, 1), ContactHistory::key(0, 5), ContactHistory::key(2, 3)};
  h.xi = {{1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
  h.rekey({ContactHistory::key(0, 5), ContactHistory::key(1, 2), ContactHistory::key(2, 3)});
  ASSERT_EQ(h.xi.size(), 3u);
  EXPECT_EQ(h.xi[0].x, 2);
  EXPECT_EQ(h.xi[1].x, 0);
  EXPECT_EQ(h.xi[2].x, 3);
}

TEST(Bed, NoPointOfThePlaneIsFartherThanDFromABedCentre) {
  for (const Box box : {Box{10, 8}, Box{3, 3}, Box{2, 2.5}, Box{4, 7}})
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const auto bed = make_bed(box, seed);
      Rng rng(seed, 99);
      for (int t = 0; t < 20000; ++t) {
        const Vec3 p{rng.uniform(0, box.lx), rng.uniform(0, box.ly), 0};
        double best = 1e9;
        for (const auto& b : bed) {
          Vec3 d = p - b;
          d.x -= box.lx * std::round(d.x / box.lx);
          d.y -= box.ly * std::round(d.y / box.ly);
          best = std::min(best, norm(d));  // 3-D distance from the plane point
        }
        ASSERT_LT(best, 1.0) << "a grain centre could cross the bed at (" << p.x << ", " << p.y << "), cell " << box.lx
                             << " x " << box.ly << ", seed " << seed;
      }
      // No two bed spheres overlap.
      for (std::size_t a = 0; a < bed.size(); ++a)
        for (std::size_t b = a + 1; b < bed.size(); ++b) {
          Vec3 d = bed[a] - bed[b];
          d.x -= box.lx * std::round(d.x / box.lx);
          d.y -= box.ly * std::round(d.y / box.ly);
          ASSERT_GE(norm(d), 1.0 - 1e-9);
        }
    }
}

}  // namespace
