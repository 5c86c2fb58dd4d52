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
  synth::write(in, synth::small_fcc(0.5));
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
  // The run's identity beside the file's bytes (which hold wall-clock attributes), and the build of `measure`.
  EXPECT_EQ(j["inputs"][0]["scene_sha256"], "0000");
  EXPECT_TRUE(j["inputs"][0].contains("seed"));
  for (const char* k : {"git_commit", "git_dirty", "git_diff_sha256", "compiler", "cxx_flags", "build_type",
                        "hdf5_version", "gsl_version"})
    EXPECT_TRUE(j["build"].contains(k)) << k;
  EXPECT_EQ(j["build"]["git_commit"], j["git_commit"]);
}

TEST(CliMeasure, BadInputsGiveOneLineExitTwoAndNoOutput) {
  const auto good = synth::temp_path("cli_good") + ".h5";
  synth::write(good, synth::small_fcc(0.5));
  const auto junk = synth::temp_path("cli_junk") + ".h5";
  std::ofstream(junk) << "this is not an HDF5 file at all\n";
  const auto trunc = synth::temp_path("cli_trunc") + ".h5";
  {
    std::ifstream in(good, std::ios::binary);
    std::string buf(fs::file_size(good) * 2 / 3, '\0');
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    std::ofstream(trunc, std::ios::binary) << buf;
  }
  auto other = synth::small_fcc(0.5);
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

// ---- Option validation (audit of bad input): every refused option gives one line "<program>: ..." naming the option
// and its accepted range, exit 2, and no output file (nor a temporary one).

namespace {

// Runs `exe args -o OUT` and checks the refusal: exit code, one line with the program's prefix, each of `words`, and
// nothing left at OUT.
void expect_refused(const std::string& exe, const std::string& prog, const std::string& args, int rc,
                    const std::vector<std::string>& words) {
  const auto out = synth::temp_path("refused") + ".json";
  const auto r = run(exe, args + " -o '" + out + "'");
  EXPECT_EQ(r.rc, rc) << args << ": " << r.err;
  EXPECT_EQ(lines(r.err), 1) << args << ": " << r.err;
  EXPECT_EQ(r.err.rfind(prog + ": ", 0), 0u) << args << ": " << r.err;
  for (const auto& w : words) EXPECT_NE(r.err.find(w), std::string::npos) << args << ": '" << w << "' in " << r.err;
  EXPECT_FALSE(leftovers(out)) << args;
}

const std::string& fcc_file() {
  static const std::string p = [] {
    const auto f = synth::temp_path("opt_fcc") + ".h5";
    synth::write(f, synth::small_fcc(0.5));
    return f;
  }();
  return p;
}

void expect_measure_refused(const std::string& opts, const std::vector<std::string>& words, int rc = 2) {
  expect_refused(SILBERT_MEASURE_EXE, "measure", quoted(fcc_file()) + opts, rc, words);
}

// A measure-like JSON with a gr_log table (planted power law, 70 bins), `ng` entries of g and `ne` of g_err.
std::string rdf_measure(std::size_t ng = 70, std::size_t ne = 70) {
  json x = json::array(), g = json::array(), e = json::array(), cnt = json::array(), prs = json::array(),
       nrm = json::array();
  for (int k = 0; k < 70; ++k) {
    const double xv = 1e-7 * std::pow(10.0, (k + 0.5) / 10.0), gv = 0.3 * std::pow(xv, -0.52), norm = 4000.0 * xv;
    const double n = std::round(gv * norm / 1.5);
    x.push_back(xv);
    if (g.size() < ng) g.push_back(1.5 * n / norm);
    if (e.size() < ne) e.push_back(n > 0 ? 1.5 * std::sqrt(n) / norm : 1 / norm);
    prs.push_back(n);
    cnt.push_back(1.5 * n);
    nrm.push_back(norm);
  }
  json m;
  m["schema"] = "silbert-measure/1";
  m["gr_log"] = {{"x", x}, {"g", g}, {"g_err", e}, {"count", cnt}, {"pairs", prs}, {"norm", nrm}};
  const auto p = synth::temp_path("m_rdf_opt") + ".json";
  std::ofstream(p) << m.dump();
  return p;
}

// Stiffness inputs: planted Eq. 7, exact.
std::string stiffness_files() {
  std::string args;
  for (int k = 0; k <= 6; ++k) {
    const double kn = 2e5 * std::pow(10.0, k / 2.0);
    args += quoted(fake_measure(kn, 0.13, 6.01 + 60 * std::pow(kn, -0.5) + 0.001 * ((k % 3) - 1), 0.002, 0.64, 0.001));
  }
  return args;
}

// Runs `exe args` with standard output to `target` (a path), returning exit code and stderr.
Run run_stdout_to(const std::string& exe, const std::string& args, const std::string& target) {
  const auto errf = synth::temp_path("stderr") + ".txt";
  const std::string cmd = "'" + exe + "' " + args + " >'" + target + "' 2>'" + errf + "'";
  const int st = std::system(cmd.c_str());
  std::ifstream in(errf);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, ss.str()};
}

}  // namespace

TEST(CliMeasureOptions, FtfnMaxOutOfRangeIsRefusedNotReplacedByTheDefault) {  // audit M1
  for (const char* v : {"-1", "0", "nan", "inf"})
    expect_measure_refused(std::string("--ftfn-max ") + v, {"--ftfn-max", v, "(0, 1000000]"});
}

TEST(CliMeasureOptions, RattlerThresholdHasARange) {  // audit M2
  for (const char* v : {"-1", "13", "1000", "2.5"})
    expect_measure_refused(std::string("--rattler-min-contacts ") + v, {"--rattler-min-contacts", v, "[0, 12]"});
}

TEST(CliMeasureOptions, GrBinningNamesTheOptionValueAndRange) {  // audit M3, M4
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases{
      {"--gr-dr 1e-12", {"--gr-dr", "1e-12", "[0.0001, 1] d"}},
      {"--gr-dr -0.02", {"--gr-dr", "-0.02", "[0.0001, 1] d"}},
      {"--gr-dr nan", {"--gr-dr", "nan", "[0.0001, 1] d"}},
      {"--gr-rmax 0.5", {"--gr-rmax", "0.5", "(0.9, 50] d"}},
      {"--gr-rmax nan", {"--gr-rmax", "nan", "(0.9, 50] d"}},
      {"--gr-log-min 0", {"--gr-log-min", "'0'", "[1e-12, 0.1]"}},
      {"--gr-log-min 2", {"--gr-log-min", "'2'", "[1e-12, 0.1]"}},
      {"--gr-log-min nan", {"--gr-log-min", "nan", "[1e-12, 0.1]"}},
      {"--gr-log-per-decade 0", {"--gr-log-per-decade", "'0'", "[1, 1000]"}},
      {"--gr-log-per-decade -3", {"--gr-log-per-decade", "-3", "[1, 1000]"}},
      {"--gr-log-per-decade 1000000000", {"--gr-log-per-decade", "1000000000", "[1, 1000]"}}};
  for (const auto& [opts, words] : cases) expect_measure_refused(opts, words);
}

TEST(CliMeasureOptions, SizesHaveUpperBounds) {  // audit M5, M6: no bad_alloc, no endless run
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases{
      {"--zeta-bins 2000000000", {"--zeta-bins", "2000000000", "[1, 100000]"}},
      {"--ftfn-bins 2000000000", {"--ftfn-bins", "2000000000", "[1, 100000]"}},
      {"--gr-rmax 1e6", {"--gr-rmax", "1e6", "(0.9, 50] d"}},
      {"--gr-rmax 1e3", {"--gr-rmax", "1e3", "(0.9, 50] d"}},
      {"--blocks 100000", {"--blocks", "100000", "[1, 1000]"}}};
  for (const auto& [opts, words] : cases) expect_measure_refused(opts, words);
}

TEST(CliMeasureOptions, MarginsAndProfileBinHaveRanges) {  // audit M7, M8, M10
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases{
      {"--profile-bin 1e-300", {"--profile-bin", "1e-300", "[0.001, 10] d"}},
      {"--profile-bin inf", {"--profile-bin", "inf", "[0.001, 10] d"}},
      {"--bottom-margin nan", {"--bottom-margin", "nan", "[0, 1000] d"}},
      {"--bottom-margin inf", {"--bottom-margin", "inf", "[0, 1000] d"}},
      {"--bottom-margin 1e300", {"--bottom-margin", "1e300", "[0, 1000] d"}},
      {"--bottom-margin -1", {"--bottom-margin", "-1", "[0, 1000] d"}},
      {"--top-margin -1", {"--top-margin", "-1", "[0, 1000] d"}},
      {"--top-margin nan", {"--top-margin", "nan", "[0, 1000] d"}},
      {"--series --bottom-margin nan", {"--bottom-margin", "nan", "[0, 1000] d"}}};
  for (const auto& [opts, words] : cases) expect_measure_refused(opts, words);
  // Margins in range that leave no bulk: the message names every option that shapes the region.
  expect_measure_refused("--bottom-margin 20",
                         {"empty bulk region", "--bottom-margin 20 d", "--top-margin 3 d", "--profile-bin 0.5 d"});
}

TEST(CliMeasureOptions, SeriesMinPlateauIsCheckedWithoutSeriesToo) {  // audit M9
  for (const char* v : {"-1", "nan", "2", "1"}) {
    expect_measure_refused(std::string("--series-min-plateau ") + v, {"--series-min-plateau", v, "[0, 1)"});
    expect_measure_refused(std::string("--series --series-min-plateau ") + v, {"--series-min-plateau", v, "[0, 1)"});
  }
}

TEST(CliMeasureOptions, MissingOutputDirectoryIsNamed) {  // audit M11
  const auto dir = synth::temp_path("no_such_dir");
  const auto out = dir + "/out.json";
  const auto r = run(SILBERT_MEASURE_EXE, quoted(fcc_file()) + "-o '" + out + "'");
  EXPECT_EQ(r.rc, 4) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("measure: cannot write '" + out + "'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("directory '" + dir + "' does not exist"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(".tmp."), std::string::npos) << "names the temporary: " << r.err;
  EXPECT_FALSE(fs::exists(dir));
}

// The output is renamed into place: a path that holds a directory or a device is refused, never replaced (as root a
// rename would turn /dev/full into a file).
TEST(CliMeasureOptions, ADeviceOrDirectoryAsOutputIsRefused) {
  if (!fs::is_character_file("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto dir = synth::temp_path("out_is_dir");
  fs::create_directories(dir);
  for (const std::string& out : {std::string("/dev/full"), dir}) {
    const auto r = run(SILBERT_MEASURE_EXE, quoted(fcc_file()) + "-o '" + out + "'");
    EXPECT_EQ(r.rc, 4) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("is not a regular file"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(fs::is_character_file("/dev/full")) << "the device was replaced";
  EXPECT_TRUE(fs::is_directory(dir));
  fs::remove_all(dir);
}

TEST(CliMeasureOptions, FullStandardOutputIsAnOutputError) {  // audit M12
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto r = run_stdout_to(SILBERT_MEASURE_EXE, quoted(fcc_file()), "/dev/full");
  EXPECT_EQ(r.rc, 4) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("measure: cannot write to standard output"), std::string::npos) << r.err;
}

TEST(CliFitOptions, MaxIterOutOfRangeIsBadInput) {  // audit F1
  const auto m = rdf_measure();
  for (const char* v : {"-5", "0", "1.5"})
    expect_refused(SILBERT_FIT_EXE, "fit", "rdf " + quoted(m) + "--max-iter " + v, 2,
                   {"--max-iter", v, "[1, 1000000]"});
}

TEST(CliFitOptions, WindowMustBeFiniteAndOrdered) {  // audit F2, F7
  const auto m = rdf_measure();
  for (const char* w : {"1e-4 inf", "0 1e-2", "nan 1e-2", "1e-4 2"})
    expect_refused(SILBERT_FIT_EXE, "fit", "rdf " + quoted(m) + "--window " + w, 2, {"--window", "(0, 1]"});
  expect_refused(SILBERT_FIT_EXE, "fit", "rdf " + quoted(m) + "--window 1e-2 1e-4", 2,
                 {"--window 0.01 0.0001", "0 < LO < HI <= 1"});
  expect_refused(SILBERT_FIT_EXE, "fit", "rdf " + quoted(m) + "--method gauss --window 1e-4 1e-4", 2,
                 {"--window 0.0001 0.0001", "0 < LO < HI <= 1"});
}

TEST(CliFitOptions, FixExponentHasARange) {  // audit F3
  const auto files = stiffness_files();
  for (const char* v : {"nan", "-1", "inf", "0", "5"})
    expect_refused(SILBERT_FIT_EXE, "fit", "stiffness " + files + "--fix-exponent " + v, 2,
                   {"--fix-exponent", v, "[0.01, 4]"});
}

TEST(CliFitOptions, NsigmaHasARangeAndNeedsTheProfile) {  // audit F4
  const auto files = stiffness_files();
  for (const char* v : {"inf", "nan", "0", "-1"})
    expect_refused(SILBERT_FIT_EXE, "fit", "stiffness " + files + "--profile-exponent --nsigma " + v, 2,
                   {"--nsigma", v, "(0, 10]"});
  expect_refused(SILBERT_FIT_EXE, "fit", "stiffness " + files + "--nsigma 2", 2, {"--nsigma", "--profile-exponent"});
}

TEST(CliFitOptions, GrLogArraysOfDifferentLengthAreBadInput) {  // audit F5
  const auto g40 = rdf_measure(40, 70), e40 = rdf_measure(70, 40);
  for (const char* method : {"gauss", "poisson"}) {
    expect_refused(SILBERT_FIT_EXE, "fit", "rdf " + quoted(g40) + "--method " + method, 2,
                   {g40, "gr_log.g has 40 entries", "gr_log.x has 70"});
    expect_refused(SILBERT_FIT_EXE, "fit", "rdf " + quoted(e40) + "--method " + method, 2,
                   {e40, "gr_log.g_err has 40 entries", "gr_log.x has 70"});
  }
}

TEST(CliFitOptions, UnknownSubcommandIsNamed) {  // audit F6
  const auto m = rdf_measure();
  expect_refused(SILBERT_FIT_EXE, "fit", "frob " + quoted(m), 2, {"'frob'", "rdf, stiffness, phi-initial"});
  const auto r = run(SILBERT_FIT_EXE, "");
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("fit: a subcommand is required; accepted: rdf, stiffness, phi-initial"), std::string::npos)
      << r.err;
}

TEST(CliFitOptions, FullStandardOutputIsAnOutputError) {  // audit F8
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto r = run_stdout_to(SILBERT_FIT_EXE, "rdf " + quoted(rdf_measure()), "/dev/full");
  EXPECT_EQ(r.rc, 4) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("fit: cannot write to standard output"), std::string::npos) << r.err;
}

TEST(CliFitOptions, UnitWeightsAreRecordedInTheOutput) {
  const auto m = rdf_measure();
  const auto out = synth::temp_path("fit_unit") + ".json";
  auto r = run(SILBERT_FIT_EXE, "rdf " + quoted(m) + "--method gauss --unit-weights -o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  json j = load(out);
  EXPECT_EQ(j["unit_weights"], true);
  EXPECT_TRUE(j["build"].contains("git_diff_sha256")) << "fit records its build";
  EXPECT_TRUE(j["errors_scaled_by_chi2_dof"].get<bool>());
  EXPECT_NE(j["method"].get<std::string>().find("unit weights"), std::string::npos) << j["method"];
  EXPECT_EQ(j["method"].get<std::string>().find("1/sigma^2"), std::string::npos) << j["method"];
  r = run(SILBERT_FIT_EXE, "rdf " + quoted(m) + "--method gauss -o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  j = load(out);
  EXPECT_EQ(j["unit_weights"], false);
  EXPECT_NE(j["method"].get<std::string>().find("1/sigma^2"), std::string::npos) << j["method"];
  // The exponent profile's interval needs the error bars: the combination is refused.
  fs::remove(out);
  r = run(SILBERT_FIT_EXE, "stiffness " + stiffness_files() + "--profile-exponent --unit-weights -o '" + out + "'");
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_NE(r.err.find("--unit-weights does not apply to --profile-exponent"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run(SILBERT_FIT_EXE, "stiffness " + stiffness_files() + "--profile-exponent -o '" + out + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(load(out)["unit_weights"], false);
}
