// Integration tests of `measure --series` (measure_series and the program): bulk z and φ of every stored frame of
// one run, on a synthetic three-frame file whose answers are known exactly: a dilute gas (not measurable), a
// simple-cubic lattice with its layers 1.05 d apart (z = 4: only the in-plane contacts touch), and the final
// simple-cubic lattice with a = 0.999 (z = 6).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "analysis/measure.hpp"
#include "analysis/util.hpp"
#include "synthetic.hpp"

using namespace silbert::analysis;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr double pi = std::numbers::pi;
constexpr int kSide = 8, kLayers = 20;  // grains: 20 layers of 8 × 8; the bed is one more layer below them
constexpr double kA = 0.999;            // in-plane spacing (compressed by 1e-3: every neighbour touches)

struct ThreeFrames {
  synth::Spec spec;
  std::vector<synth::Vec3> gas, loose;  // frames 0 and 1; frame 2 is spec.grains
  std::string path;
};

ThreeFrames three_frames() {
  ThreeFrames t;
  double lx = 0;
  auto all = synth::simple_cubic(kSide, kLayers + 1, kA, 0.5, lx);
  const std::size_t per_layer = kSide * kSide;
  t.spec.bed.assign(all.begin(), all.begin() + per_layer);
  t.spec.grains.assign(all.begin() + per_layer, all.end());
  t.spec.lx = t.spec.ly = lx;
  t.spec.mu = 0.0;
  // Frame 1: the same columns, layers 1.05 d apart (no vertical contacts, no diagonal ones: √(a² + 1.05²) > 1).
  t.loose = t.spec.grains;
  for (std::size_t k = 0; k < t.loose.size(); ++k) {
    const auto layer = static_cast<double>(k / per_layer);
    t.loose[k].z = 0.5 + kA + layer * 1.05;
  }
  // Frame 0: an ideal gas at φ ≈ 0.1 well above the bed (H = N π/6 / (0.1 L²) ≈ 105 d).
  std::mt19937_64 rng(7);
  const double H = static_cast<double>(t.spec.grains.size()) * pi / 6 / (0.1 * lx * lx);
  t.gas = synth::ideal_gas(t.spec.grains.size(), lx, lx, 2.0, 2.0 + H, rng);
  t.spec.earlier_frames = {t.gas, t.loose};
  t.path = synth::temp_path("series") + ".h5";
  synth::write(t.path, t.spec);
  return t;
}

struct Run {
  int rc;
  std::string err;
};

Run run(const std::string& args) {
  const auto errf = synth::temp_path("series_stderr") + ".txt";
  const std::string cmd = std::string("'") + SILBERT_MEASURE_EXE + "' " + args + " >/dev/null 2>'" + errf + "'";
  const int st = std::system(cmd.c_str());
  std::ifstream in(errf);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, ss.str()};
}

bool leftovers(const std::string& out) {
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
    if (e.path().string().rfind(out, 0) == 0) return true;
  return false;
}

}  // namespace

TEST(MeasureSeries, GasThenLatticesGiveKnownZAndPhiPerFrame) {
  const auto t = three_frames();
  const json j = measure_series(t.path, MeasureOptions{});
  EXPECT_EQ(j["schema"], "silbert-measure-series/1");
  EXPECT_EQ(j["contacts_source"], "positions");
  EXPECT_EQ(j["input"]["sha256"], sha256_file(t.path));
  EXPECT_EQ(j["n_frames"].get<int>(), 3);
  EXPECT_EQ(j["n_measurable"].get<int>(), 2);
  const auto& f = j["frames"];
  ASSERT_EQ(f.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(f[k]["frame"].get<int>(), k);
  EXPECT_EQ(f[0]["step"].get<long>(), 0);
  EXPECT_EQ(f[1]["step"].get<long>(), 500);
  EXPECT_EQ(f[2]["step"].get<long>(), 1000);
  EXPECT_DOUBLE_EQ(f[2]["time"].get<double>(), 0.11);

  // Frame 0: a dilute gas is a row, not a failure: not measurable, with a reason and null z, φ.
  EXPECT_FALSE(f[0]["measurable"].get<bool>());
  EXPECT_NE(f[0]["reason"].get<std::string>().find("dilute"), std::string::npos) << f[0]["reason"];
  EXPECT_TRUE(f[0]["z"].is_null());
  EXPECT_TRUE(f[0]["phi"].is_null());
  EXPECT_NEAR(f[0]["plateau_phi"].get<double>(), 0.1, 0.03);

  // Frame 1: in-plane contacts only, z = 4 exactly; φ against quadrature over the frame's own bulk slab.
  ASSERT_TRUE(f[1]["measurable"].get<bool>()) << f[1];
  EXPECT_TRUE(f[1]["reason"].is_null());
  EXPECT_DOUBLE_EQ(f[1]["z"].get<double>(), 4.0);
  const double area = t.spec.lx * t.spec.ly;
  EXPECT_NEAR(f[1]["phi"].get<double>(),
              synth::phi_by_quadrature(t.loose, area, f[1]["bulk_zmin"].get<double>(), f[1]["bulk_zmax"].get<double>()),
              1e-10);
  EXPECT_NEAR(f[1]["phi"].get<double>(), pi / 6 / (kA * kA * 1.05), 0.02);
  EXPECT_NEAR(f[1]["bulk_zmin"].get<double>(), 1.0 + 4.0, 1e-12);  // bed top + bottom margin in every frame

  // Frame 2: the final lattice, z = 6, φ ≈ π/6/a³; the free surface is located per frame (it moved down).
  ASSERT_TRUE(f[2]["measurable"].get<bool>()) << f[2];
  EXPECT_DOUBLE_EQ(f[2]["z"].get<double>(), 6.0);
  EXPECT_NEAR(
      f[2]["phi"].get<double>(),
      synth::phi_by_quadrature(t.spec.grains, area, f[2]["bulk_zmin"].get<double>(), f[2]["bulk_zmax"].get<double>()),
      1e-10);
  EXPECT_NEAR(f[2]["phi"].get<double>(), pi / 6 / std::pow(kA, 3), 0.01);
  EXPECT_LT(f[2]["surface"].get<double>(), f[1]["surface"].get<double>() - 0.5);

  // The last row is the ordinary measurement with --contacts positions, to the bit.
  MeasureOptions o;
  o.contacts = ContactSource::Positions;
  const json m = measure_files({t.path}, o);
  EXPECT_EQ(f[2]["z"].get<double>(), m["z"].get<double>());
  EXPECT_EQ(f[2]["phi"].get<double>(), m["phi"].get<double>());
  EXPECT_EQ(f[2]["n_bulk"].get<long>(), m["n_bulk"].get<long>());
  EXPECT_EQ(f[2]["bulk_zmin"].get<double>(), m["bulk_zmin"].get<double>());
  EXPECT_EQ(f[2]["bulk_zmax"].get<double>(), m["bulk_zmax"].get<double>());
  EXPECT_EQ(f[2]["surface"].get<double>(), m["bulk_regions"][0]["surface"].get<double>());
}

TEST(MeasureSeries, EmptyBulkFramesAreRowsNotFailures) {
  const auto t = three_frames();
  MeasureOptions o;
  o.bottom_margin = 10;
  o.top_margin = 10;
  // The ordinary measurement of the last frame fails with these margins ...
  EXPECT_THROW(measure_files({t.path}, o), InputError);
  // ... the series reports every frame: the gas is dilute, the lattices have no grain / no slab in the bulk.
  const json j = measure_series(t.path, o);
  EXPECT_EQ(j["n_frames"].get<int>(), 3);
  EXPECT_EQ(j["n_measurable"].get<int>(), 0);
  EXPECT_NE(j["frames"][0]["reason"].get<std::string>().find("dilute"), std::string::npos);
  for (int k = 1; k < 3; ++k) {
    const auto& r = j["frames"][k];
    EXPECT_FALSE(r["measurable"].get<bool>());
    EXPECT_NE(r["reason"].get<std::string>().find("empty bulk region"), std::string::npos) << r["reason"];
    EXPECT_EQ(r["reason"].get<std::string>().find(t.path), std::string::npos) << "the file is named once, above";
    EXPECT_TRUE(r["z"].is_null());
    EXPECT_TRUE(r["phi"].is_null());
  }
  // With the threshold at 0 the gas frame is measured too (few contacts, φ of the gas).
  MeasureOptions all;
  all.series_min_plateau = 0;
  const json g = measure_series(t.path, all);
  ASSERT_TRUE(g["frames"][0]["measurable"].get<bool>());
  EXPECT_LT(g["frames"][0]["z"].get<double>(), 1.0);
  EXPECT_NEAR(g["frames"][0]["phi"].get<double>(), 0.1, 0.03);
}

TEST(CliMeasureSeries, WritesTheSeriesAndRefusesBadUse) {
  const auto t = three_frames();
  const auto out = synth::temp_path("series_out") + ".json";
  const auto ok = run("--series '" + t.path + "' -o '" + out + "'");
  ASSERT_EQ(ok.rc, 0) << ok.err;
  json j;
  std::ifstream(out) >> j;
  for (const char* k :
       {"schema", "git_commit", "build", "input", "params", "contacts_source", "bulk_definition", "bottom_margin",
        "top_margin", "profile_bin", "min_plateau_phi", "n_frames", "n_measurable", "frames"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"frame", "step", "time", "measurable", "reason", "z", "phi", "n_bulk", "bulk_zmin", "bulk_zmax",
                        "surface", "plateau_phi"})
    EXPECT_TRUE(j["frames"][0].contains(k)) << k;
  EXPECT_DOUBLE_EQ(j["frames"][2]["z"].get<double>(), 6.0);
  EXPECT_TRUE(j["frames"][0]["z"].is_null());  // NaN-free JSON: not measurable is null

  const auto junk = synth::temp_path("series_junk") + ".h5";
  std::ofstream(junk) << "not HDF5\n";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--series '" + t.path + "' '" + t.path + "'", "one run"},
      {"--series '" + t.path + "' --contacts pairs", "--contacts pairs"},
      {"--series '" + t.path + "' --series-min-plateau 1.5", "series-min-plateau"},
      {"--series '" + junk + "'", "not an HDF5"}};
  for (const auto& [args, word] : cases) {
    const auto bad = synth::temp_path("series_bad_out") + ".json";
    const auto r = run(args + " -o '" + bad + "'");
    EXPECT_EQ(r.rc, 2) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(word), std::string::npos) << r.err;
    EXPECT_FALSE(leftovers(bad)) << args;
  }
}
