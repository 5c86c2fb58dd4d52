// The initial configuration (setup.hpp): grains placed by random sequential addition never overlap each other
// or the bed, checked against an O(N²) search, including piles so low that the bucket grid has few layers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dem/setup.hpp"
#include "dem/vec3.hpp"

using namespace dem;

namespace {

// The smallest centre-to-centre distance over all grain pairs (periodic in x and y) and from grains to bed spheres.
std::pair<double, double> closest(const State& s) {
  auto dist = [&](Vec3 a, Vec3 b) {
    Vec3 r = a - b;
    r.x -= s.box.lx * std::round(r.x / s.box.lx);
    r.y -= s.box.ly * std::round(r.y / s.box.ly);
    return norm(r);
  };
  double grains = INFINITY, bed = INFINITY;
  for (std::size_t i = 0; i < s.pos.size(); ++i) {
    for (std::size_t j = i + 1; j < s.pos.size(); ++j) grains = std::min(grains, dist(s.pos[i], s.pos[j]));
    for (const auto& b : s.bed) bed = std::min(bed, dist(s.pos[i], b));
  }
  return {grains, bed};
}

struct Geo {
  std::int64_t n;
  double cell, phi;
  int seeds;
};

TEST(InitialState, GrainsNeverOverlapEachOtherOrTheBed) {
  // The first case is the one that found the bucket grid's fault: H = 2.09 d, buckets 0.70 d tall in z, 53
  // overlapping pairs (up to 0.22 d deep) over 200 seeds before the mend. The others: a pile one bucket tall
  // (H < d), one three buckets tall (H = 3.6 d), and the reduced profile's geometry at its densest start.
  for (const Geo g : {Geo{30, 5, 0.3, 200}, Geo{10, 5, 0.3, 50}, Geo{52, 5, 0.3, 100}, Geo{2000, 10, 0.3, 2}}) {
    for (int seed = 1; seed <= g.seeds; ++seed) {
      Scene sc;
      sc.n = g.n;
      sc.cell_x = sc.cell_y = g.cell;
      sc.phi_initial = g.phi;
      sc.seed = seed;
      const State s = make_initial_state(sc);
      ASSERT_EQ(s.pos.size(), static_cast<std::size_t>(g.n));
      const auto [grains, bed] = closest(s);
      EXPECT_GE(grains, 1.0) << "N = " << g.n << ", cell " << g.cell << ", phi_i " << g.phi << ", seed " << seed;
      EXPECT_GE(bed, 1.0) << "N = " << g.n << ", seed " << seed;
    }
  }
}

}  // namespace
