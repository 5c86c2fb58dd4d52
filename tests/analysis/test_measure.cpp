// Integration tests of measure_files on synthetic packings written in the simulator's layout.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "analysis/measure.hpp"
#include "analysis/util.hpp"
#include "synthetic.hpp"

using namespace silbert::analysis;
using nlohmann::json;
constexpr double pi = std::numbers::pi;

namespace {

// FCC with nearest-neighbour distance a = 1 − 1e-3; its lowest layer is the (frozen) bed.
synth::Spec fcc_spec(int layers, double mu, std::int64_t seed = 1) {
  synth::Spec s;
  double lx = 0;
  auto all = synth::fcc(5, layers + 1, 0.999, 0.5, lx);
  const std::size_t per_layer = 50;
  s.bed.assign(all.begin(), all.begin() + per_layer);
  s.grains.assign(all.begin() + per_layer, all.end());
  s.lx = s.ly = lx;
  s.mu = mu;
  s.seed = seed;
  // Deterministic ζ spread evenly over [0, 1).
  s.zeta = [](std::size_t k) { return (static_cast<double>(k % 100) + 0.5) / 100.0; };
  return s;
}

std::string written(const synth::Spec& s, const std::string& stem) {
  const auto p = synth::temp_path(stem) + ".h5";
  synth::write(p, s);
  return p;
}

std::size_t bin_of(const json& xs, double v) {
  std::size_t best = 0;
  for (std::size_t k = 0; k < xs.size(); ++k)
    if (std::abs(xs[k].get<double>() - v) < std::abs(xs[best].get<double>() - v)) best = k;
  return best;
}

}  // namespace

TEST(MeasureFcc, CoordinationPackingFractionAndPeaks) {
  const auto spec = fcc_spec(24, 0.5);
  const auto path = written(spec, "fcc");
  const json j = measure_files({path}, MeasureOptions{});
  EXPECT_EQ(j["schema"], "silbert-measure/1");
  EXPECT_GT(j["n_bulk"].get<int>(), 300);
  EXPECT_DOUBLE_EQ(j["z"].get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(j["z_err"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["z_no_rattlers"].get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(j["rattler_fraction"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["pz"]["p"][12].get<double>(), 1.0);
  // Bulk region: 4 d above the bed top (bed centres at 0.5 → top 1.0) and 3 d below the surface (top layer top).
  const double top_layer = 0.5 + 24 * std::sqrt(2.0) * 0.999 / 2;
  EXPECT_NEAR(j["bulk_zmin"].get<double>(), 1.0 + 4.0, 1e-12);
  EXPECT_NEAR(j["bulk_zmax"].get<double>(), top_layer + 0.5 - 3.0, 0.3);
  // φ: exact for the slab used, and close to the compressed lattice value π/(3√2)/a³.
  const double zmin = j["bulk_zmin"], zmax = j["bulk_zmax"];
  EXPECT_NEAR(j["phi"].get<double>(), synth::phi_by_quadrature(spec.grains, spec.lx * spec.ly, zmin, zmax), 1e-10);
  EXPECT_NEAR(j["phi"].get<double>(), pi / (3 * std::sqrt(2.0)) / std::pow(0.999, 3), 0.01);
  // g(r): peaks at a√1, a√2, a√3, a√4, nothing between the first two shells.
  const auto& r = j["gr_linear"]["r"];
  const auto& g = j["gr_linear"]["g"];
  const auto& cnt = j["gr_linear"]["count"];
  for (double k : {1.0, 2.0, 3.0, 4.0}) {
    const double rk = 0.999 * std::sqrt(k);
    const auto b = bin_of(r, rk);
    EXPECT_GT(g[b].get<double>(), 5.0) << "peak at " << rk;
    EXPECT_GT(g[b].get<double>(), g[b - 3].get<double>());
    EXPECT_GT(g[b].get<double>(), g[b + 3].get<double>());
  }
  EXPECT_EQ(g[bin_of(r, 1.2)].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(cnt[bin_of(r, 0.999)].get<double>() / j["n_bulk"].get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(cnt[bin_of(r, 0.999 * std::sqrt(2.0))].get<double>() / j["n_bulk"].get<double>(), 6.0);
  // Compressed contacts are below contact: counted on the overlap side at (d − r)/d = 1e-3, not in gr_log.
  EXPECT_DOUBLE_EQ(j["gr_pairs_below_contact_per_centre"].get<double>(), 12.0);
  const auto& ov = j["gr_log_overlap"];
  // (d − r)/d = 1e-3 falls on a bin edge, so sum the two bins around it; every other overlap bin is empty.
  const auto b3 = bin_of(j["gr_log"]["edges"], 1e-3);
  double ov_near = 0, ov_all = 0;
  for (std::size_t k = 0; k < ov["count"].size(); ++k) {
    ov_all += ov["count"][k].get<double>();
    if (k + 1 == b3 || k == b3) ov_near += ov["count"][k].get<double>();
  }
  EXPECT_DOUBLE_EQ(ov_near / j["n_bulk"].get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(ov_all, ov_near);
  double gap_pairs = 0;
  for (const auto& c : j["gr_log"]["count"]) gap_pairs += c.get<double>();
  // Shells in the log range x = r/d − 1 ∈ [1e-7, 1): a√2 (6 neighbours), a√3 (24) and a√4 = 1.998 (12).
  EXPECT_DOUBLE_EQ(gap_pairs / j["n_bulk"].get<double>(), 6.0 + 24.0 + 12.0);
}

TEST(MeasureFcc, ZetaHistogramMatchesDirectCount) {
  const auto spec = fcc_spec(24, 0.5);
  const auto path = written(spec, "fcc_zeta");
  const json j = measure_files({path}, MeasureOptions{});
  // Recount in the test: contacts with at least one bulk grain.
  const double zmin = j["bulk_zmin"], zmax = j["bulk_zmax"];
  const auto contacts = synth::brute_force_contacts(spec);
  const std::size_t n = spec.grains.size();
  auto bulk = [&](std::int64_t i) {
    return i < static_cast<std::int64_t>(n) && spec.grains[static_cast<std::size_t>(i)].z > zmin &&
           spec.grains[static_cast<std::size_t>(i)].z < zmax;
  };
  std::vector<double> hist(50, 0);
  double total = 0, ge = 0;
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    if (!bulk(contacts[k].i) && !bulk(contacts[k].j)) continue;
    const double z = spec.zeta(k);
    total += 1;
    if (z >= 0.99) ge += 1;
    hist[static_cast<std::size_t>(z * 50)] += 1;
  }
  ASSERT_GT(total, 1000);
  EXPECT_DOUBLE_EQ(j["zeta"]["n_contacts"].get<double>(), total);
  EXPECT_NEAR(j["zeta_fraction_ge_099"].get<double>(), ge / total, 1e-12);
  double hmax = *std::max_element(hist.begin(), hist.end());
  for (std::size_t b = 0; b < 50; ++b) {
    EXPECT_NEAR(j["zeta"]["p"][b].get<double>(), hist[b] / (total * 0.02), 1e-9);
    EXPECT_NEAR(j["zeta"]["p_over_max"][b].get<double>(), hist[b] / hmax, 1e-12);
    // F_t/F_n = μ ζ on [0, min(μ,1)] = [0, 0.5]: the same histogram.
    EXPECT_NEAR(j["ft_over_fn"]["p"][b].get<double>() * 0.5, hist[b] / (total * 0.02), 1e-9);
  }
}

TEST(MeasureSimpleCubic, SixContactsAndPiOverSix) {
  synth::Spec s;
  double lx = 0;
  auto all = synth::simple_cubic(8, 21, 0.999, 0.5, lx);
  s.bed.assign(all.begin(), all.begin() + 64);
  s.grains.assign(all.begin() + 64, all.end());
  s.lx = s.ly = lx;
  s.mu = 0.0;
  const auto path = written(s, "sc");
  for (auto src : {ContactSource::Pairs, ContactSource::Positions}) {
    MeasureOptions o;
    o.contacts = src;
    const json j = measure_files({path}, o);
    EXPECT_DOUBLE_EQ(j["z"].get<double>(), 6.0);
    EXPECT_DOUBLE_EQ(j["z_no_rattlers"].get<double>(), 6.0);
    EXPECT_EQ(j["rattler_min_contacts"].get<int>(), 4);  // frictionless default d+1
    EXPECT_NEAR(j["phi"].get<double>(), synth::phi_by_quadrature(s.grains, lx * lx, j["bulk_zmin"], j["bulk_zmax"]),
                1e-10);
    EXPECT_NEAR(j["phi"].get<double>(), pi / 6 / std::pow(0.999, 3), 0.01);
    EXPECT_TRUE(j["zeta"].is_null());
    EXPECT_TRUE(j["ft_over_fn"].is_null());
    EXPECT_TRUE(j["params"]["mu"] == 0.0);
  }
}

TEST(MeasureIdealGas, RadialDistributionIsOneWithinNoise) {
  synth::Spec s;
  s.lx = s.ly = 12;
  std::mt19937_64 rng(2024);
  s.grains = synth::ideal_gas(4000, 12, 12, 0, 30, rng);
  s.bed = synth::square_bed(12, 12, 1.0, -1.0);
  s.mu = 0.3;
  const auto path = written(s, "gas");
  MeasureOptions o;
  o.bottom_margin = 6;
  o.top_margin = 6;
  const json j = measure_files({path}, o);
  const double nb = j["n_bulk"];
  ASSERT_GT(nb, 2000);
  const auto& g = j["gr_linear"]["g"];
  const auto& e = j["gr_linear"]["g_err"];
  double mean = 0;
  for (const auto& v : g) mean += v.get<double>() / static_cast<double>(g.size());
  // The overall level carries the noise of the measured density (1/√n_bulk).
  EXPECT_NEAR(mean, 1.0, 4.0 / std::sqrt(nb));
  double chi2 = 0;
  for (std::size_t k = 0; k < g.size(); ++k)
    chi2 += std::pow((g[k].get<double>() / mean - 1.0) / e[k].get<double>(), 2);
  chi2 /= static_cast<double>(g.size());
  EXPECT_GT(chi2, 0.7);
  EXPECT_LT(chi2, 1.4);
  // The same contacts from the file's pair list and from positions.
  MeasureOptions op = o;
  op.contacts = ContactSource::Positions;
  const json jp = measure_files({path}, op);
  EXPECT_DOUBLE_EQ(jp["z"].get<double>(), j["z"].get<double>());
  // z of an ideal gas of diameter 1: ρ (4π/3) per grain.
  const double rho = 4000.0 / (12 * 12 * 30);
  EXPECT_NEAR(j["z"].get<double>(), rho * 4 * pi / 3, 5 * std::sqrt(rho * 4 * pi / 3 / nb) + 0.05);
}

TEST(MeasureSlab, BoundariesCuttingSpheresGiveExactPhi) {
  // Random sphere layers with margins chosen so that both slab boundaries cut through spheres.
  synth::Spec s;
  s.lx = s.ly = 8;
  std::mt19937_64 rng(5);
  s.grains = synth::ideal_gas(700, 8, 8, 0.5, 20, rng);
  s.bed = synth::square_bed(8, 8, 1.0, -0.2);
  const auto path = written(s, "slab");
  MeasureOptions o;
  o.bottom_margin = 3.37;
  o.top_margin = 2.71;
  const json j = measure_files({path}, o);
  const double a = j["bulk_zmin"], b = j["bulk_zmax"];
  int cut_lo = 0, cut_hi = 0;
  for (const auto& p : s.grains) {
    cut_lo += std::abs(p.z - a) < 0.5;
    cut_hi += std::abs(p.z - b) < 0.5;
  }
  ASSERT_GT(cut_lo, 5);
  ASSERT_GT(cut_hi, 5);
  EXPECT_NEAR(a, 0.3 + 3.37, 1e-12);
  EXPECT_NEAR(j["phi"].get<double>(), synth::phi_by_quadrature(s.grains, 64, a, b), 1e-10);
  // The profile integrates to the total grain volume.
  double v = 0;
  for (const auto& p : j["phi_profile"]["phi"]) v += p.get<double>() * 64 * j["phi_profile"]["bin_width"].get<double>();
  EXPECT_NEAR(v, 700 * pi / 6, 1e-8);
}

TEST(MeasureRattlers, VacancyCrystalMatchesSweepReference) {
  // FCC with 35% vacancies, frictionless: many grains fall below 4 contacts and cascades happen.
  auto spec = fcc_spec(20, 0.0);
  std::mt19937_64 rng(77);
  std::bernoulli_distribution keep(0.65);
  std::vector<synth::Vec3> kept;
  for (const auto& g : spec.grains)
    if (keep(rng)) kept.push_back(g);
  spec.grains = kept;
  const auto path = written(spec, "vacancy");
  const json j = measure_files({path}, MeasureOptions{});
  // Reference: repeated full sweeps until nothing changes (a different algorithm from the library's queue).
  const auto c = synth::brute_force_contacts(spec);
  const std::size_t n = spec.grains.size();
  std::vector<bool> ratt(n, false);
  bool changed = true;
  std::vector<int> deg(n);
  while (changed) {
    changed = false;
    std::fill(deg.begin(), deg.end(), 0);
    auto alive = [&](std::int64_t x) {
      return x >= static_cast<std::int64_t>(n) || !ratt[static_cast<std::size_t>(x)];
    };
    for (const auto& p : c) {
      if (!alive(p.i) || !alive(p.j)) continue;
      if (p.i < static_cast<std::int64_t>(n)) ++deg[static_cast<std::size_t>(p.i)];
      if (p.j < static_cast<std::int64_t>(n)) ++deg[static_cast<std::size_t>(p.j)];
    }
    for (std::size_t k = 0; k < n; ++k)
      if (!ratt[k] && deg[k] < 4) ratt[k] = changed = true;
  }
  const double zmin = j["bulk_zmin"], zmax = j["bulk_zmax"];
  double nb = 0, nr = 0, sum = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!(spec.grains[k].z > zmin && spec.grains[k].z < zmax)) continue;
    nb += 1;
    if (ratt[k]) nr += 1;
    else sum += deg[k];
  }
  ASSERT_GT(nr, 5);
  EXPECT_DOUBLE_EQ(j["n_bulk"].get<double>(), nb);
  EXPECT_NEAR(j["rattler_fraction"].get<double>(), nr / nb, 1e-12);
  EXPECT_NEAR(j["z_no_rattlers"].get<double>(), sum / (nb - nr), 1e-12);
  EXPECT_LT(j["z"].get<double>(), 12.0 * 0.7);
  EXPECT_GT(j["z_err"].get<double>(), 0.0);
}

TEST(MeasurePooling, TwoSeedsPoolAndMismatchedParametersFail) {
  const auto p1 = written(fcc_spec(24, 0.5, 1), "pool1");
  const auto p2 = written(fcc_spec(24, 0.5, 2), "pool2");
  const json j = measure_files({p1, p2}, MeasureOptions{});
  EXPECT_EQ(j["n_runs"].get<int>(), 2);
  EXPECT_EQ(j["inputs"].size(), 2u);
  EXPECT_EQ(j["params"]["seed"], json::array({1, 2}));
  EXPECT_EQ(j["n_blocks"].get<int>(), 10);
  EXPECT_EQ(j["inputs"][0]["sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(j["inputs"][0]["sha256"], sha256_file(p1));
  auto other = fcc_spec(24, 1.0, 3);
  const auto p3 = written(other, "pool3");
  try {
    measure_files({p1, p3}, MeasureOptions{});
    FAIL() << "mismatched mu accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("contact.mu"), std::string::npos) << e.what();
  }
  EXPECT_THROW(measure_files({p1, p1}, MeasureOptions{}), InputError);
}

TEST(MeasureErrors, BadFilesAndEmptyBulkAreInputErrors) {
  auto expect_error = [](const std::vector<std::string>& files, const MeasureOptions& o, const std::string& word) {
    try {
      measure_files(files, o);
      ADD_FAILURE() << "no error for " << files[0];
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  const auto good = written(fcc_spec(24, 0.5), "good");
  expect_error({synth::temp_path("missing") + ".h5"}, {}, "no such file");
  // Random bytes.
  const auto junk = synth::temp_path("junk") + ".h5";
  {
    std::ofstream f(junk, std::ios::binary);
    std::mt19937 rng(1);
    for (int k = 0; k < 5000; ++k) f.put(static_cast<char>(rng() & 0xff));
  }
  expect_error({junk}, {}, "not an HDF5 file");
  // Truncated: the first half of a good file.
  const auto trunc = synth::temp_path("trunc") + ".h5";
  {
    const auto size = std::filesystem::file_size(good);
    std::ifstream in(good, std::ios::binary);
    std::string buf(size / 2, '\0');
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    std::ofstream(trunc, std::ios::binary) << buf;
  }
  expect_error({trunc}, {}, "truncated");
  auto s = fcc_spec(24, 0.5);
  s.schema = "other-dem/7";
  expect_error({written(s, "schema")}, {}, "schema");
  auto s2 = fcc_spec(24, 0.5);
  s2.h5md_group = false;
  expect_error({written(s2, "noh5md")}, {}, "h5md");
  MeasureOptions big;
  big.bottom_margin = 10;
  big.top_margin = 10;
  expect_error({good}, big, "empty bulk region");
  // Fixed-length string attributes are read as well as variable-length ones.
  auto s3 = fcc_spec(24, 0.5);
  s3.fixed_length_strings = true;
  EXPECT_DOUBLE_EQ(measure_files({written(s3, "fixed")}, {})["z"].get<double>(), 12.0);
}
