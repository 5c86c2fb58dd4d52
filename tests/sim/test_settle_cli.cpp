// Integration tests of the `settle` program: determinism across threads and runs, and bad input.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "h5compare.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

struct Run {
  int rc;
  std::string err;
};

Run run_settle(const std::string& args, const fs::path& dir) {
  const fs::path errf = dir / "stderr.txt";
  const std::string cmd = dem::test::bin_dir() + "/settle " + args + " 2> " + errf.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  std::ifstream in(errf);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("silbert_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

const char* kSmall = R"([packing]
n = 200
cell = [5, 5]
seed = 3
initial_ke = 1.0
[contact]
mu = 0.5
[run]
max_steps = 6000
frame_every = 2000
observe_every = 500
)";

TEST(SettleCli, ByteIdenticalDatasetsAcrossThreadCountsAndRuns) {
  const auto dir = temp_dir("det");
  write(dir / "s.toml", kSmall);
  for (const char* mu : {"0.5", "0"}) {
    const std::string set = std::string(" --set contact.mu=") + mu;
    ASSERT_EQ(run_settle((dir / "s.toml").string() + set + " --threads 1 -o " + (dir / "a.h5").string(), dir).rc, 0);
    ASSERT_EQ(run_settle((dir / "s.toml").string() + set + " --threads 2 -o " + (dir / "b.h5").string(), dir).rc, 0);
    ASSERT_EQ(run_settle((dir / "s.toml").string() + set + " --threads 2 -o " + (dir / "c.h5").string(), dir).rc, 0);
    const auto a = dem::test::dataset_bytes((dir / "a.h5").string());
    const auto b = dem::test::dataset_bytes((dir / "b.h5").string());
    const auto c = dem::test::dataset_bytes((dir / "c.h5").string());
    ASSERT_GT(a.size(), 10u);
    EXPECT_TRUE(a.count("particles/grains/position/value"));
    EXPECT_EQ(a.count("particles/grains/angular_velocity/value"), std::string(mu) == "0" ? 0u : 1u)
        << "frictionless output stores no spins";
    EXPECT_EQ(a, b) << "1 vs 2 threads differ (mu=" << mu << ")";
    EXPECT_EQ(b, c) << "two runs differ (mu=" << mu << ")";
  }
  fs::remove_all(dir);
}

TEST(SettleCli, FromContinuesARun) {
  const auto dir = temp_dir("from");
  write(dir / "s.toml", kSmall);
  ASSERT_EQ(run_settle((dir / "s.toml").string() + " -o " + (dir / "a.h5").string(), dir).rc, 0);
  const auto r = run_settle((dir / "s.toml").string() + " --from " + (dir / "a.h5").string() + " --max-steps 100 -o " +
                                (dir / "b.h5").string(),
                            dir);
  EXPECT_EQ(r.rc, 0) << r.err;
  const auto b = dem::test::dataset_bytes((dir / "b.h5").string());
  ASSERT_TRUE(b.count("particles/grains/position/step"));
  fs::remove_all(dir);
}

struct BadCase {
  const char* name;
  const char* scene;      // scene text ("" = use kSmall)
  const char* extra;      // extra command-line arguments
  const char* must_say;   // a fragment the message must contain
};

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, OneClearMessageNonZeroExitNoOutput) {
  const auto& c = GetParam();
  const auto dir = temp_dir(std::string("bad_") + c.name);
  write(dir / "s.toml", std::string(c.scene).empty() ? kSmall : c.scene);
  const fs::path out = dir / "out.h5";
  const std::string extra = c.extra;
  // A case that names its own output replaces the default one.
  const std::string args = extra.find("-o ") == std::string::npos ? extra + " -o " + out.string() : extra;
  const auto r = run_settle((dir / "s.toml").string() + " " + args, dir);
  EXPECT_NE(r.rc, 0) << c.name;
  EXPECT_NE(r.err.find(c.must_say), std::string::npos) << c.name << ": message was: " << r.err;
  EXPECT_FALSE(fs::exists(out)) << c.name << ": an output file was left";
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "temporary file left: " << e.path();
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    Table, BadInput,
    ::testing::Values(
        BadCase{"unknown_key", "[packing]\nnn = 3\n", "", "packing.nn"},
        BadCase{"unknown_section", "[foo]\nx = 1\n", "", "[foo]"},
        BadCase{"syntax", "[packing]\nn = = 3\n", "", "s.toml"},
        BadCase{"wrong_type", "[packing]\nn = \"many\"\n", "", "packing.n"},
        BadCase{"kn_zero", "[contact]\nkn = 0\n", "", "contact.kn"},
        BadCase{"kn_negative", "[contact]\nkn = -5.0\n", "", "contact.kn"},
        BadCase{"eps_zero", "[contact]\nrestitution = 0.0\n", "", "contact.restitution"},
        BadCase{"eps_above_one", "[contact]\nrestitution = 1.5\n", "", "contact.restitution"},
        BadCase{"mu_negative", "[contact]\nmu = -0.1\n", "", "contact.mu"},
        BadCase{"n_zero", "[packing]\nn = 0\n", "", "packing.n"},
        BadCase{"n_negative", "[packing]\nn = -10\n", "", "packing.n"},
        BadCase{"cell_narrow", "[packing]\ncell = [1.5, 10]\n", "", "packing.cell"},
        BadCase{"cell_shape", "[packing]\ncell = [10]\n", "", "packing.cell"},
        BadCase{"phi_zero", "[packing]\nphi_initial = 0.0\n", "", "packing.phi_initial"},
        BadCase{"phi_high", "[packing]\nphi_initial = 0.4\n", "", "packing.phi_initial"},
        BadCase{"phi_nan", "[packing]\nphi_initial = nan\n", "", "packing.phi_initial"},
        BadCase{"kn_inf", "[contact]\nkn = inf\n", "", "contact.kn"},
        BadCase{"dt_too_long", "[run]\ndt_factor = 0.5\n", "", "run.dt_factor"},
        BadCase{"ke_stop_zero", "[run]\nke_stop = 0.0\n", "", "run.ke_stop"},
        BadCase{"max_steps_zero", "[run]\nmax_steps = 0\n", "", "run.max_steps"},
        BadCase{"initial_ke_negative", "[packing]\ninitial_ke = -1.0\n", "", "packing.initial_ke"},
        BadCase{"gamma_t_negative", "[contact]\ngamma_t_over_gamma_n = -1.0\n", "", "contact.gamma_t_over_gamma_n"},
        BadCase{"kt_negative", "[contact]\nkt_over_kn = -0.1\n", "", "contact.kt_over_kn"},
        BadCase{"law", "[contact]\nlaw = \"cubic\"\n", "", "contact.law"},
        BadCase{"hertz_with_restitution", "[contact]\nlaw = \"hertz\"\n", "", "contact.gamma_n"},
        BadCase{"set_bad", "", "--set contact.mu=-2", "contact.mu"},
        BadCase{"set_syntax", "", "--set contactmu", "section.key=value"},
        BadCase{"missing_scene", "", "--set packing.n=1 /nonexistent/scene.toml", "nonexistent"},
        BadCase{"from_missing", "", "--from /nonexistent/state.h5", "does not exist"},
        BadCase{"out_dir_missing", "", "-o /nonexistent/dir/out.h5", "does not exist"},
        BadCase{"both_gamma_and_restitution", "[contact]\nrestitution = 0.5\ngamma_n = 10.0\n", "", "contact.gamma_n"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

}  // namespace
