// Integration tests of the `measure` and `fit` programs: outputs, exit codes, one-line error messages, and that a
// failed run leaves no output file (nor a temporary one).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "analysis/fit.hpp"
#include "analysis/util.hpp"
#include "synthetic.hpp"

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct Run {
  int rc;
  std::string err;
};

Run run(const std::string& exe, const std::string& args) {
  const auto errf = synth::temp_path("stderr") + ".txt";
  const std::string cmd = "'" + exe + "' " + args + " >/dev/null 2>'" + errf + "'";
  const int st = std::system(cmd.c_str());
  std::ifstream in(errf);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, ss.str()};
}

// 'path' followed by a space, for a shell command line. Built by appends: GCC 12 warns (-Wrestrict, a known false
// positive) on the equivalent chain of operator+ here.
std::string quoted(const std::string& p) {
  std::string out;
  out.reserve(p.size() + 3);
  out.push_back('\'');
  out.append(p);
  out.append("' ");
  return out;
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

bool leftovers(const std::string& out) {
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
    if (e.path().string().rfind(out, 0) == 0) return true;
  return false;
}

json load(const std::string& p) {
  std::ifstream in(p);
  return json::parse(in);
}

synth::Spec small_fcc(double mu, double kn = 2e5) {
  synth::Spec s;
  double lx = 0;
  auto all = synth::fcc(4, 21, 0.999, 0.5, lx);
  s.bed.assign(all.begin(), all.begin() + 32);
  s.grains.assign(all.begin() + 32, all.end());
  s.lx = s.ly = lx;
  s.mu = mu;
  s.kn = kn;
  return s;
}

// A measure-like JSON with the fields `fit` reads.
std::string fake_measure(double kn, double phi_i, double z, double z_err, double phi, double phi_err) {
  json j;
  j["schema"] = "silbert-measure/1";
  j["params"] = {{"kn", kn}, {"phi_initial", phi_i}, {"mu", 0.0}};
  j["z"] = z;
  j["z_err"] = z_err;
  j["phi"] = phi;
  j["phi_err"] = phi_err;
  const auto p = synth::temp_path("m") + ".json";
  std::ofstream(p) << j.dump();
  return p;
}

}  // namespace

TEST(CliMeasure, WritesJsonWithTheDocumentedKeys) {
  const auto in = synth::temp_path("cli_fcc") + ".h5";
  synth::write(in, small_fcc(0.5));
  const auto out = synth::temp_path("cli_fcc_out") + ".json";
  const auto r = run(SILBERT_MEASURE_EXE, "'" + in + "' -o '" + out + "' --bottom-margin 4 --top-margin 3");
  ASSERT_EQ(r.rc, 0) << r.err;
  const json j = load(out);
  for (const char* k : {"schema",
                        "inputs",
                        "git_commit",
                        "n_runs",
                        "params",
                        "n_bulk",
                        "bulk_zmin",
                        "bulk_zmax",
                        "z",
                        "z_err",
                        "phi",
                        "phi_err",
                        "error_method",
                        "z_no_rattlers",
                        "rattler_fraction",
                        "rattler_definition",
                        "pz",
                        "phi_profile",
                        "gr_linear",
                        "gr_log",
                        "zeta",
                        "zeta_fraction_ge_099",
                        "ft_over_fn"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"kn", "mu", "restitution", "gamma_n", "phi_initial", "n", "cell", "law", "seed"})
    EXPECT_TRUE(j["params"].contains(k)) << k;
  EXPECT_DOUBLE_EQ(j["z"].get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(j["params"]["kn"].get<double>(), 2e5);
  EXPECT_DOUBLE_EQ(j["params"]["restitution"].get<double>(), 0.88);
  EXPECT_DOUBLE_EQ(j["params"]["gamma_n"].get<double>(), 50.0);
  EXPECT_EQ(j["inputs"][0]["sha256"], silbert::analysis::sha256_file(in));
}

TEST(CliMeasure, BadInputsGiveOneLineExitTwoAndNoOutput) {
  const auto good = synth::temp_path("cli_good") + ".h5";
  synth::write(good, small_fcc(0.5));
  const auto junk = synth::temp_path("cli_junk") + ".h5";
  std::ofstream(junk) << "this is not an HDF5 file at all\n";
  const auto trunc = synth::temp_path("cli_trunc") + ".h5";
  {
    std::ifstream in(good, std::ios::binary);
    std::string buf(fs::file_size(good) * 2 / 3, '\0');
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    std::ofstream(trunc, std::ios::binary) << buf;
  }
  auto other = small_fcc(0.5);
  other.schema = "lammps-dump/1";
  const auto schema = synth::temp_path("cli_schema") + ".h5";
  synth::write(schema, other);
  const std::vector<std::pair<std::string, std::string>> cases{
      {"'" + junk + "'", "not an HDF5"},
      {"'" + trunc + "'", "truncated"},
      {"'" + schema + "'", "schema"},
      {"'" + good + "' --bottom-margin 20", "empty bulk"},
      {"'" + synth::temp_path("nope") + ".h5'", "no such file"},
      {"'" + good + "' --blocks 0", "blocks"},
      {"'" + good + "' --no-such-option", "no-such-option"}};
  for (const auto& [args, word] : cases) {
    const auto out = synth::temp_path("cli_bad_out") + ".json";
    const auto r = run(SILBERT_MEASURE_EXE, args + " -o '" + out + "'");
    EXPECT_EQ(r.rc, 2) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(word), std::string::npos) << r.err;
    EXPECT_FALSE(leftovers(out)) << args;
  }
}

TEST(CliFit, StiffnessFromMeasureFilesAndFailures) {
  // Planted Eq. 7 with noise. The program must give exactly what the library fit gives on the same (x = params.kn,
  // y = z, sigma = z_err) points. Closeness to the planted values is tested statistically (coverage over 300 draws)
  // in test_fit.cpp; this one draw happens to contain a 3.6σ noise point, so only a loose 5σ sanity bound here.
  const double zinf = 6.01, a = 60, al = 0.5;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> gauss(0, 1);
  std::string args;
  silbert::analysis::FitData d;
  for (int k = 0; k <= 8; ++k) {
    const double kn = 2e5 * std::pow(10.0, k / 2.0);
    const double z = zinf + a * std::pow(kn, -al) + 0.002 * gauss(rng);
    d.x.push_back(kn);
    d.y.push_back(z);
    d.sigma.push_back(0.002);
    args += quoted(fake_measure(kn, 0.13, z, 0.002, 0.64, 0.001));
  }
  const auto lib = silbert::analysis::fit_stiffness(d, std::nullopt);
  const auto out = synth::temp_path("fit_out") + ".json";
  auto r = run(SILBERT_FIT_EXE, "stiffness " + args + "-o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  json j = load(out);
  EXPECT_EQ(j["schema"], "silbert-fit/1");
  EXPECT_EQ(j["model"], "stiffness");
  const std::vector<std::string> names{"z_inf", "a", "alpha_n"};
  const std::vector<double> truth{zinf, a, al};
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(j["parameters"][names[k]].get<double>(), lib.values[k], 1e-9 * std::abs(lib.values[k]));
    EXPECT_NEAR(j["errors"][names[k]].get<double>(), lib.errors[k], 1e-9 * lib.errors[k]);
    EXPECT_LE(std::abs(lib.values[k] - truth[k]), 5 * lib.errors[k]) << names[k];
  }
  EXPECT_EQ(j["inputs"].size(), 9u);
  EXPECT_EQ(j["covariance"].size(), 3u);
  EXPECT_EQ(j["dof"].get<int>(), 6);
  EXPECT_DOUBLE_EQ(j["range"]["min"].get<double>(), 2e5);
  // Held exponent.
  r = run(SILBERT_FIT_EXE, "stiffness " + args + "--fix-exponent 0.5 -o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  j = load(out);
  EXPECT_EQ(j["fixed"], json::array({"alpha_n"}));
  EXPECT_DOUBLE_EQ(j["parameters"]["alpha_n"].get<double>(), 0.5);
  // Exponent by chi2 profile: the same best exponent as the free fit (to the grid spacing) and an interval.
  r = run(SILBERT_FIT_EXE, "stiffness " + args + "--profile-exponent -o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  j = load(out);
  EXPECT_EQ(j["model"], "stiffness-profile");
  EXPECT_NEAR(j["parameters"]["alpha_n"].get<double>(), lib.values[2], 0.01 * lib.values[2]);
  EXPECT_LT(j["interval"]["alpha_n_lo"].get<double>(), lib.values[2]);
  EXPECT_GT(j["interval"]["alpha_n_hi"].get<double>(), lib.values[2]);
  EXPECT_EQ(j["profile"]["chi2"].size(), 400u);
  r = run(SILBERT_FIT_EXE, "stiffness " + args + "--profile-exponent --fix-exponent 0.5 -o '" + out + ".x'");
  EXPECT_EQ(r.rc, 2) << r.err;

  // Too few points: exit 2; flat data (undetermined exponent): exit 3; neither leaves a file.
  const auto out2 = synth::temp_path("fit_bad") + ".json";
  const auto m1 = fake_measure(2e5, 0.13, 6.1, 0.01, 0.64, 0.001),
             m2 = fake_measure(2e6, 0.13, 6.05, 0.01, 0.64, 0.001);
  r = run(SILBERT_FIT_EXE, "stiffness '" + m1 + "' '" + m2 + "' -o '" + out2 + "'");
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("too few points"), std::string::npos) << r.err;
  std::string flat;
  for (int k = 0; k < 5; ++k) flat += "'" + fake_measure(2e5 * std::pow(10.0, k), 0.13, 6.0, 0.01, 0.64, 0.001) + "' ";
  r = run(SILBERT_FIT_EXE, "stiffness " + flat + "-o '" + out2 + "'");
  EXPECT_EQ(r.rc, 3) << r.err;
  EXPECT_NE(r.err.find("singular"), std::string::npos) << r.err;
  EXPECT_FALSE(leftovers(out2));
  // A file that is not a measure output.
  const auto bogus = synth::temp_path("bogus") + ".json";
  std::ofstream(bogus) << "{\"schema\": \"something-else\"}";
  r = run(SILBERT_FIT_EXE, "phi-initial '" + bogus + "' -o '" + out2 + "'");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("schema"), std::string::npos) << r.err;
  EXPECT_FALSE(leftovers(out2));
}

TEST(CliFit, PhiInitialAndRdfThroughTheProgram) {
  const double A = 0.5778, B = 0.0567, C = 4.3;
  std::mt19937_64 rng(10);
  std::normal_distribution<double> gauss(0, 1);
  std::string args;
  for (int k = 0; k < 8; ++k) {
    const double phi = 0.02 + 0.04 * k;
    args += quoted(fake_measure(2e5, phi, 6.1, 0.01, A + B * std::exp(-C * phi) + 0.0005 * gauss(rng), 0.0005));
  }
  const auto out = synth::temp_path("fit_phi") + ".json";
  auto r = run(SILBERT_FIT_EXE, "phi-initial " + args + "-o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  json j = load(out);
  for (const auto& [name, v] : std::vector<std::pair<std::string, double>>{{"A", A}, {"B", B}, {"C", C}})
    EXPECT_LE(std::abs(j["parameters"][name].get<double>() - v), 3 * j["errors"][name].get<double>()) << name;

  // rdf: a measure-like gr_log table with a planted power law.
  json m;
  m["schema"] = "silbert-measure/1";
  json x = json::array(), g = json::array(), e = json::array();
  for (int k = 0; k < 70; ++k) {
    const double xv = 1e-7 * std::pow(10.0, (k + 0.5) / 10.0);
    const double gv = 0.3 * std::pow(xv, -0.52);
    x.push_back(xv);
    g.push_back(gv * (1 + 0.04 * gauss(rng)));
    e.push_back(0.04 * gv);
  }
  m["gr_log"] = {{"x", x}, {"g", g}, {"g_err", e}};
  const auto mp = synth::temp_path("m_rdf") + ".json";
  std::ofstream(mp) << m.dump();
  // Without pair counts the default Poisson fit refuses, naming the missing key; --method gauss uses g_err.
  r = run(SILBERT_FIT_EXE, "rdf '" + mp + "' --window 1e-4 1e-2 -o '" + out + "'");
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_NE(r.err.find("gr_log.count"), std::string::npos) << r.err;
  r = run(SILBERT_FIT_EXE, "rdf '" + mp + "' --method gauss --window 1e-4 1e-2 -o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  j = load(out);
  EXPECT_LE(std::abs(j["parameters"]["alpha"].get<double>() - 0.52), 3 * j["errors"]["alpha"].get<double>());
  EXPECT_EQ(j["range"]["n_points"].get<int>(), 20);
  EXPECT_DOUBLE_EQ(j["range"]["min"].get<double>(), 1e-4);

  // Poisson (default): sparse counts with empty bins in the window, as measure writes them.
  json cnt = json::array(), prs = json::array(), nrm = json::array();
  for (int k = 0; k < 70; ++k) {
    const double xv = x[k].get<double>();
    const double norm = 4000.0 * xv;  // shell volume ∝ bin width ∝ x on log bins: ~10–260 pairs per bin
    std::poisson_distribution<int> pois(0.3 * std::pow(xv, -0.52) * norm / 1.5);
    const int n = pois(rng);
    prs.push_back(n);
    cnt.push_back(1.5 * n);
    nrm.push_back(norm);
  }
  m["gr_log"]["count"] = cnt;
  m["gr_log"]["pairs"] = prs;
  m["gr_log"]["norm"] = nrm;
  std::ofstream(mp) << m.dump();
  r = run(SILBERT_FIT_EXE, "rdf '" + mp + "' --window 1e-4 1e-1 -o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  j = load(out);
  EXPECT_LE(std::abs(j["parameters"]["alpha"].get<double>() - 0.52), 3 * j["errors"]["alpha"].get<double>());
  EXPECT_EQ(j["range"]["n_points"].get<int>(), 30);
  EXPECT_NE(j["method"].get<std::string>().find("Poisson"), std::string::npos);
  EXPECT_TRUE(j.contains("poisson_deviance"));
  r = run(SILBERT_FIT_EXE, "rdf '" + mp + "' --unit-weights -o '" + out + "'");
  EXPECT_EQ(r.rc, 2) << r.err;
}
