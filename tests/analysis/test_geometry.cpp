// Unit tests: exact slab volumes, the periodic neighbour search, rattler removal and the scene parser.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "analysis/geometry.hpp"
#include "analysis/measure.hpp"
#include "analysis/util.hpp"
#include "synthetic.hpp"

using namespace silbert::analysis;
constexpr double pi = std::numbers::pi;

namespace {
// Reference: integrate the cross-section π(R² − u²) of one sphere over [a, b] with composite Simpson, a different
// route from the closed-form cap formula under test.
double slab_volume_by_quadrature(double c, double r, double a, double b) {
  const double lo = std::max(a, c - r), hi = std::min(b, c + r);
  if (hi <= lo) return 0;
  const int n = 200;
  const double h = (hi - lo) / n;
  auto area = [&](double z) { return pi * std::max(0.0, r * r - (z - c) * (z - c)); };
  double s = area(lo) + area(hi);
  for (int k = 1; k < n; ++k) s += (k % 2 ? 4 : 2) * area(lo + k * h);
  return s * h / 3;
}
}  // namespace

TEST(Geometry, CapVolumeMatchesQuadratureForRandomCuts) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int t = 0; t < 2000; ++t) {
    double a = u(rng), b = u(rng);
    if (a > b) std::swap(a, b);
    const double c = 0.3 * u(rng), r = 0.5 + 0.2 * std::abs(u(rng));
    EXPECT_NEAR(sphere_slab_volume(c, r, a, b), slab_volume_by_quadrature(c, r, a, b), 1e-12);
  }
}

TEST(Geometry, WholeSphereAndHalves) {
  const double v = 4.0 / 3.0 * pi * 0.125;
  EXPECT_DOUBLE_EQ(sphere_slab_volume(0, 0.5, -1, 1), v);
  EXPECT_NEAR(sphere_slab_volume(0, 0.5, -1, 0), 0.5 * v, 1e-15);
  EXPECT_NEAR(sphere_volume_below(2.0, 0.5, 2.0), 0.5 * v, 1e-15);
  EXPECT_EQ(sphere_slab_volume(0, 0.5, 0.6, 1.0), 0.0);
}

TEST(Geometry, CrystalSlabOfWholePeriodsGivesLatticeFraction) {
  // Over an integer number of layer periods, the slab fraction of a perfect lattice is the lattice value exactly.
  const double a = 0.999;
  double lx = 0;
  const auto fcc = synth::fcc(4, 30, a, 0.0, lx);
  const double period = std::sqrt(2.0) * a;  // two (001) layers
  std::vector<double> d(fcc.size(), 1.0);
  const double z0 = 5 * period + 0.123;  // arbitrary phase
  EXPECT_NEAR(slab_packing_fraction(fcc, d, lx * lx, z0, z0 + 6 * period), pi / (3 * std::sqrt(2.0)) / (a * a * a),
              1e-12);
  const auto sc = synth::simple_cubic(5, 30, a, 0.0, lx);
  std::vector<double> d2(sc.size(), 1.0);
  EXPECT_NEAR(slab_packing_fraction(sc, d2, lx * lx, 7.31, 7.31 + 10 * a), pi / 6 / (a * a * a), 1e-12);
}

TEST(Geometry, ProfileBinsSumToTotalVolume) {
  std::mt19937_64 rng(3);
  const auto g = synth::ideal_gas(300, 5, 5, 0, 10, rng);
  std::vector<double> d(g.size(), 1.0);
  const auto p = phi_profile(g, d, 25.0, 0.37);
  double v = 0;
  for (double e : p.volume) v += e;
  EXPECT_NEAR(v, 300 * pi / 6, 1e-9);
  double lo = 1e9;
  for (const auto& q : g) lo = std::min(lo, q.z - 0.5);
  EXPECT_EQ(p.first_bin, static_cast<long>(std::floor(lo / 0.37)));
}

TEST(Geometry, NeighbourSearchMatchesBruteForceInSmallPeriodicCell) {
  // Cell smaller than 2 r_max: several images of the same partner (and of the centre itself) must be found.
  std::mt19937_64 rng(11);
  const double lx = 3.3, ly = 4.1, rmax = 2.5;
  const auto pts = synth::ideal_gas(40, lx, ly, 0, 6, rng);
  std::vector<std::size_t> centres{0, 5, 17, 39};
  std::vector<double> got;
  for_each_neighbour(pts, lx, ly, rmax, centres, [&](std::size_t, std::size_t, double r) { got.push_back(r); });
  std::vector<double> want;
  for (auto i : centres)
    for (std::size_t j = 0; j < pts.size(); ++j)
      for (int sx = -3; sx <= 3; ++sx)
        for (int sy = -3; sy <= 3; ++sy) {
          if (i == j && sx == 0 && sy == 0) continue;
          const double dx = pts[j].x + sx * lx - pts[i].x, dy = pts[j].y + sy * ly - pts[i].y, dz = pts[j].z - pts[i].z;
          const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
          if (r <= rmax) want.push_back(r);
        }
  std::sort(got.begin(), got.end());
  std::sort(want.begin(), want.end());
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t k = 0; k < got.size(); ++k) EXPECT_NEAR(got[k], want[k], 1e-12);
}

TEST(Rattlers, CascadeRemovesNeighboursThatFallBelowThreshold) {
  // Grain 0 has 4 contacts (bed 10, 11, 12 and grain 1); grain 1 has only grain 0 → rattler; then grain 0 has 3.
  // Grains 2..6 form a dense cluster (each with 4 contacts among themselves) and survive.
  std::vector<Contact> c;
  auto add = [&](std::int64_t i, std::int64_t j) { c.push_back({i, j, 1e-3, 1.0, {}}); };
  add(0, 10);
  add(0, 11);
  add(0, 12);
  add(0, 1);
  for (int i = 2; i <= 6; ++i)
    for (int j = i + 1; j <= 6; ++j) add(i, j);
  std::vector<int> rem;
  const auto r = find_rattlers(7, c, 4, &rem);
  EXPECT_TRUE(r[1]);
  EXPECT_TRUE(r[0]);
  for (int i = 2; i <= 6; ++i) {
    EXPECT_FALSE(r[static_cast<std::size_t>(i)]);
    EXPECT_EQ(rem[static_cast<std::size_t>(i)], 4);
  }
  // With threshold 2 (frictional default) only grain 1 goes, and grain 0 keeps its 3 bed contacts.
  const auto r2 = find_rattlers(7, c, 2, &rem);
  EXPECT_TRUE(r2[1]);
  EXPECT_FALSE(r2[0]);
  EXPECT_EQ(rem[0], 3);
}

TEST(Scene, ParsesResolvedSceneAndIntegersAsNumbers) {
  const auto p = parse_scene(
      "[packing]\nn = 20\ncell = [7, 8.5]\nphi_initial = 0.2\nseed = 9\n[contact]\nlaw = \"hertz\"\nkn = 2000000\n"
      "gamma_n = 12.5\nmu = 0.0\n",
      "x");
  EXPECT_EQ(p.n, 20);
  EXPECT_DOUBLE_EQ(p.cell[0], 7);
  EXPECT_DOUBLE_EQ(p.cell[1], 8.5);
  EXPECT_DOUBLE_EQ(p.kn, 2e6);
  EXPECT_DOUBLE_EQ(p.gamma_n, 12.5);
  EXPECT_FALSE(p.restitution.has_value());
  EXPECT_EQ(p.law, "hertz");
  EXPECT_THROW(parse_scene("[contact\nkn = ", "x"), InputError);
}

TEST(Scene, GammaFromRestitutionGivesThatRestitution) {
  // Fallback when a file lacks the gamma_n attribute: Eqs. 4-5 with m_eff = m/2. Check it against the damped
  // oscillator it stands for, ẍ + γ ẋ + (2 k_n) x = 0: ε = exp(−γ π / (2 ω)), ω = √(2 k_n − γ²/4).
  for (double eps : {0.88, 0.5, 0.26}) {
    const auto p = parse_scene("[contact]\nkn = 2e5\nrestitution = " + std::to_string(eps) + "\n", "x");
    const double w = std::sqrt(2 * 2e5 - p.gamma_n * p.gamma_n / 4);
    EXPECT_NEAR(std::exp(-p.gamma_n * pi / (2 * w)), eps, 1e-12);
  }
}
