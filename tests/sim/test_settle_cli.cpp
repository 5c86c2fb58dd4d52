// Integration tests of the `settle` program: determinism across threads and runs, and bad input.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "dem/scene.hpp"
#include "h5compare.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

struct Run {
  int rc;
  std::string err;
};

// `env`: assignments for the command's environment, e.g. "DEM_SIMD=off".
Run run_settle(const std::string& args, const fs::path& dir, const std::string& env = "") {
  const fs::path errf = dir / "stderr.txt";
  const std::string cmd = (env.empty() ? "" : env + " ") + dem::test::bin_dir() + "/settle " + args + " 2> " +
                          errf.string() + " > /dev/null";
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

// run.energy_audit = false: the output lacks exactly /observables/energy_residual and the energy_* attributes of
// /parameters; every other dataset is byte-identical to the audited run's, with 1 and 2 threads and each pair
// kernel (DEM_SIMD). N = 1200 is above the serial threshold, so 2 threads run the parallel loops.
TEST(SettleCli, AuditOffOmitsOnlyTheEnergyAudit) {
  const auto dir = temp_dir("audit");
  write(dir / "s.toml", R"([packing]
n = 1200
cell = [8, 8]
phi_initial = 0.3
seed = 5
initial_ke = 1.0
[run]
max_steps = 2000
frame_every = 500
observe_every = 250
)");
  const std::set<std::string> energy_attrs = {"energy_gravity_work",
                                              "energy_kinetic",
                                              "energy_elastic",
                                              "energy_dissipated_normal",
                                              "energy_dissipated_tangential",
                                              "energy_dissipated_coulomb",
                                              "energy_residual"};
  // May differ between runs of one scene (README), or differ because the scene text names the key.
  const std::set<std::string> run_attrs = {"threads",      "command_line", "resumed",
                                           "wall_seconds", "scene",        "scene_sha256"};
  for (const char* mu : {"0.5", "0"}) {
    SCOPED_TRACE(std::string("mu = ") + mu);
    const std::string scene = (dir / "s.toml").string() + " --set contact.mu=" + mu;
    ASSERT_EQ(run_settle(scene + " --threads 1 -o " + (dir / "on.h5").string(), dir).rc, 0);
    auto on = dem::test::dataset_bytes((dir / "on.h5").string());
    const auto on_attrs = dem::test::attribute_bytes((dir / "on.h5").string(), "/parameters");
    for (const char* ds : {"value", "step", "time"})
      ASSERT_EQ(on.erase(std::string("observables/energy_residual/") + ds), 1u) << "the audited run writes it";
    for (const auto& a : energy_attrs) EXPECT_EQ(on_attrs.count(a), 1u) << a;
    const std::string on_scene(on_attrs.at("scene").begin(), on_attrs.at("scene").end());
    EXPECT_EQ(on_scene.find("energy_audit"), std::string::npos) << "the default is not written into the scene";
    for (const char* how : {"--threads 1", "--threads 2", "DEM_SIMD=off --threads 2", "DEM_SIMD=avx2 --threads 1"}) {
      SCOPED_TRACE(how);
      const std::string h = how;
      const auto env_end = h.find(' ');
      const bool has_env = h.rfind("DEM_SIMD", 0) == 0;
      const std::string env = has_env ? h.substr(0, env_end) : "";
      const std::string opts = has_env ? h.substr(env_end + 1) : h;
      const auto r =
          run_settle(scene + " --set run.energy_audit=false " + opts + " -o " + (dir / "off.h5").string(), dir, env);
      ASSERT_EQ(r.rc, 0) << r.err;
      EXPECT_NE(r.err.find("no energy audit"), std::string::npos) << r.err;
      const auto off = dem::test::dataset_bytes((dir / "off.h5").string());
      EXPECT_EQ(off.count("observables/energy_residual/value"), 0u);
      EXPECT_TRUE(off.count("observables/kinetic_energy/value"));
      EXPECT_TRUE(off.count("observables/contacts/value"));
      EXPECT_TRUE(off.count("observables/max_overlap/value"));
      EXPECT_GT(off.at("contacts/overlap").size(), 0u) << "the run has contacts";
      EXPECT_TRUE(off == on) << "datasets other than energy_residual differ";
      for (const auto& [name, bytes] : on) {
        if (!off.count(name) || off.at(name) != bytes) ADD_FAILURE() << "dataset " << name << " differs or is missing";
      }
      const auto off_attrs = dem::test::attribute_bytes((dir / "off.h5").string(), "/parameters");
      for (const auto& [name, bytes] : on_attrs) {
        if (energy_attrs.count(name)) {
          EXPECT_EQ(off_attrs.count(name), 0u) << name << " must be omitted";
        } else if (!run_attrs.count(name)) {
          EXPECT_TRUE(off_attrs.count(name) && off_attrs.at(name) == bytes) << name;
        }
      }
      EXPECT_EQ(off_attrs.size() + energy_attrs.size(), on_attrs.size()) << "no attribute added";
      const std::string off_scene(off_attrs.at("scene").begin(), off_attrs.at("scene").end());
      EXPECT_NE(off_scene.find("energy_audit = false"), std::string::npos);
    }
  }
  fs::remove_all(dir);
}

// Units (README, "Output layout"): an H5MD `unit` attribute on every dataset with a dimension, none on the
// dimensionless ones and the counts, and the unit_* attributes of /parameters; the build is identified (commit,
// diff hash when dirty, the simulator's own flags).
TEST(SettleCli, DatasetsCarryTheirUnitsAndTheBuildIsRecorded) {
  const auto dir = temp_dir("units");
  write(dir / "s.toml", kSmall);
  ASSERT_EQ(run_settle((dir / "s.toml").string() + " -o " + (dir / "a.h5").string(), dir).rc, 0);
  const std::map<std::string, std::string> want = {
      {"particles/grains/box/edges", "d"},
      {"particles/grains/position/value", "d"},
      {"particles/grains/position/time", "sqrt(d/g)"},
      {"particles/grains/velocity/value", "sqrt(g d)"},
      {"particles/grains/velocity/time", "sqrt(d/g)"},
      {"particles/grains/angular_velocity/value", "sqrt(g/d)"},
      {"particles/grains/angular_velocity/time", "sqrt(d/g)"},
      {"particles/grains/diameter", "d"},
      {"particles/bed/position", "d"},
      {"particles/bed/diameter", "d"},
      {"contacts/overlap", "d"},
      {"contacts/normal_force", "m g"},
      {"contacts/tangential_force", "m g"},
      {"contacts/tangential_displacement", "d"},
      {"observables/kinetic_energy/value", "m g d"},
      {"observables/kinetic_energy/time", "sqrt(d/g)"},
      {"observables/max_overlap/value", "d"},
      {"observables/contacts/time", "sqrt(d/g)"},
      {"observables/max_overlap/time", "sqrt(d/g)"},
      {"observables/energy_residual/time", "sqrt(d/g)"},
  };
  const auto all = dem::test::dataset_bytes((dir / "a.h5").string());
  for (const auto& [name, bytes] : all) {
    const auto attrs = dem::test::attribute_bytes((dir / "a.h5").string(), "/" + name);
    const auto it = want.find(name);
    if (it == want.end()) {
      EXPECT_EQ(attrs.count("unit"), 0u) << name << " is dimensionless or a count: no unit";
      continue;
    }
    ASSERT_EQ(attrs.count("unit"), 1u) << name;
    EXPECT_EQ(std::string(attrs.at("unit").begin(), attrs.at("unit").end()).c_str(), it->second) << name;
  }
  for (const auto& [name, unit] : want) EXPECT_TRUE(all.count(name)) << name;
  const auto par = dem::test::attribute_bytes((dir / "a.h5").string(), "/parameters");
  auto text = [&](const char* k) {
    EXPECT_TRUE(par.count(k)) << k;
    return par.count(k) ? std::string(par.at(k).begin(), par.at(k).end()).c_str() : std::string();
  };
  EXPECT_EQ(text("unit_force"), "m g");
  EXPECT_EQ(text("unit_energy"), "m g d");
  EXPECT_EQ(text("unit_velocity"), "sqrt(g d)");
  EXPECT_EQ(text("unit_stiffness"), "m g/d");
  EXPECT_NE(text("cxx_flags").find("-ffp-contract=off"), std::string::npos) << "the simulator's own flags";
  EXPECT_EQ(text("git_diff_sha256").size() == 64, !text("git_dirty").empty())  // int64 1 or 0
      << "a diff hash exactly when the tree was dirty";
  EXPECT_EQ(text("from_sha256"), "");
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
  // The starting state is identified by its bytes (the scene's SHA-256 does not cover it).
  const auto par = dem::test::attribute_bytes((dir / "b.h5").string(), "/parameters");
  ASSERT_TRUE(par.count("from_sha256"));
  std::ifstream in(dir / "a.h5", std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  EXPECT_EQ(std::string(par.at("from_sha256").begin(), par.at("from_sha256").end()).c_str(),
            dem::sha256_hex(bytes.str()));
  fs::remove_all(dir);
}

// A --set before the scene path takes one value and leaves the path to be the scene.
TEST(SettleCli, SetBeforeTheSceneTakesOneKey) {
  const auto dir = temp_dir("set_first");
  write(dir / "s.toml", kSmall);
  const std::string cmd = dem::test::bin_dir() + "/settle --set contact.mu=0.25 " + (dir / "s.toml").string() +
                          " --print-scene > " + (dir / "scene.txt").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(dir / "scene.txt");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("mu = 0.25\n"), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("n = 200\n"), std::string::npos) << ss.str();
  fs::remove_all(dir);
}

TEST(SettleCli, AMissingSceneFileIsNamed) {
  const auto dir = temp_dir("missing_scene");
  const auto r = run_settle("/nonexistent/scene.toml -o " + (dir / "out.h5").string(), dir);
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("cannot read scene file '/nonexistent/scene.toml'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out.h5"));
  fs::remove_all(dir);
}

struct BadCase {
  const char* name;
  const char* scene;     // scene text ("" = use kSmall)
  const char* extra;     // extra command-line arguments
  const char* must_say;  // a fragment the message must contain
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
        BadCase{"energy_audit_string", "[run]\nenergy_audit = \"no\"\n", "", "run.energy_audit"},
        BadCase{"energy_audit_integer", "[run]\nenergy_audit = 0\n", "", "run.energy_audit"},
        BadCase{"set_energy_audit_bad", "", "--set run.energy_audit=1", "run.energy_audit"},
        BadCase{"initial_ke_negative", "[packing]\ninitial_ke = -1.0\n", "", "packing.initial_ke"},
        BadCase{"gamma_t_negative", "[contact]\ngamma_t_over_gamma_n = -1.0\n", "", "contact.gamma_t_over_gamma_n"},
        BadCase{"kt_negative", "[contact]\nkt_over_kn = -0.1\n", "", "contact.kt_over_kn"},
        BadCase{"law", "[contact]\nlaw = \"cubic\"\n", "", "contact.law"},
        BadCase{"hertz_with_restitution", "[contact]\nlaw = \"hertz\"\n", "", "contact.gamma_n"},
        BadCase{"set_bad", "", "--set contact.mu=-2", "contact.mu"},
        BadCase{"set_syntax", "", "--set contactmu", "section.key=value"},
        BadCase{"second_scene", "", "--set packing.n=1 /nonexistent/scene.toml", "/nonexistent/scene.toml"},
        BadCase{"from_missing", "", "--from /nonexistent/state.h5", "does not exist"},
        BadCase{"out_dir_missing", "", "-o /nonexistent/dir/out.h5", "does not exist"},
        BadCase{"both_gamma_and_restitution", "[contact]\nrestitution = 0.5\ngamma_n = 10.0\n", "", "contact.gamma_n"},
        // toml11 saturates a literal beyond 64 bits to INT64_MAX: refused, not taken as that value.
        BadCase{"seed_overflow", "", "--set packing.seed=99999999999999999999", "64-bit integer range"},
        BadCase{"n_overflow", "[packing]\nn = 99999999999999999999\n", "", "packing.n"},
        BadCase{"unknown_key_lists_the_accepted", "", "--set packing.foo=1", "accepted in [packing]: n, cell"},
        // One key per --set: a second value is not taken as another key (nor a scene path after it swallowed).
        BadCase{"set_two_keys", "", "--set contact.mu=0.3 packing.n=50", "packing.n=50"},
        BadCase{"set_two_lines", "", "--set \"$(printf 'packing.phi_initial=0.1\\nn=50')\"", "one line"},
        BadCase{"checkpoint_every_nan", "", "--checkpoint ck_nan.h5 --checkpoint-every nan", "--checkpoint-every"},
        BadCase{"checkpoint_every_alone", "", "--checkpoint-every 5", "requires --checkpoint"},
        BadCase{"checkpoint_dir_missing", "", "--checkpoint /nonexistent/dir/ck.h5", "does not exist"},
        BadCase{"output_is_checkpoint", "", "-o same_file.h5 --checkpoint same_file.h5", "same file"},
        BadCase{"output_is_a_directory", "", "-o .", "not a regular file"},
        BadCase{"unknown_option", "", "--frobnicate", "settle: "}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

// Bad --from states and I/O failures: one message, non-zero exit, no output file.
class BadState : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir("badstate");
    write(dir_ / "s.toml", kSmall);
    ASSERT_EQ(run_settle(scene() + " --max-steps 200 -o " + (dir_ / "good.h5").string(), dir_).rc, 0);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string scene() const { return (dir_ / "s.toml").string(); }
  // Edits grain positions of the last frame of a copy of good.h5.
  fs::path edited(const std::string& name, const std::function<void(std::vector<double>&)>& edit) {
    const fs::path p = dir_ / name;
    fs::copy_file(dir_ / "good.h5", p);
    hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t ds = H5Dopen2(f, "/particles/grains/position/value", H5P_DEFAULT);
    hid_t sp = H5Dget_space(ds);
    std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)));
    H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    edit(v);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(sp);
    H5Dclose(ds);
    H5Fclose(f);
    return p;
  }
  void expect_refused(const std::string& args, const std::string& must_say) {
    const fs::path out = dir_ / "out.h5";
    const auto r = run_settle(scene() + " " + args + " -o " + out.string(), dir_);
    EXPECT_NE(r.rc, 0) << args;
    EXPECT_NE(r.err.find(must_say), std::string::npos) << "message was: " << r.err;
    EXPECT_FALSE(fs::exists(out));
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "temporary file left: " << e.path();
  }
  fs::path dir_;
};

TEST_F(BadState, GarbageFileIsRefused) {
  write(dir_ / "garbage.h5", "this is not HDF5");
  expect_refused("--from " + (dir_ / "garbage.h5").string(), "not an HDF5 file");
}

TEST_F(BadState, TruncatedFileIsRefused) {
  fs::copy_file(dir_ / "good.h5", dir_ / "cut.h5");
  fs::resize_file(dir_ / "cut.h5", fs::file_size(dir_ / "good.h5") / 2);
  expect_refused("--from " + (dir_ / "cut.h5").string(), "cut.h5");
}

TEST_F(BadState, OtherSchemaIsRefused) {
  const fs::path p = dir_ / "other.h5";
  hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t g = H5Gcreate2(f, "parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, 10);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(g, "schema", t, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, "other/9\0\0");
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
  H5Gclose(g);
  H5Fclose(f);
  expect_refused("--from " + p.string(), "schema");
}

TEST_F(BadState, OverlapAboveFivePercentIsRefused) {
  const auto p = edited("overlap.h5", [](std::vector<double>& v) {
    const std::size_t last = v.size() - 200 * 3;  // last frame, grain 0 and 1
    v[last + 3] = v[last] + 0.9;
    v[last + 4] = v[last + 1];
    v[last + 5] = v[last + 2];
  });
  expect_refused("--from " + p.string(), "overlap");
}

TEST_F(BadState, GrainBelowTheBedIsRefused) {
  const auto p = edited("below.h5", [](std::vector<double>& v) { v[v.size() - 1] = -0.5; });
  expect_refused("--from " + p.string(), "below the bed");
}

// The state is the last frame of each element: velocities of other frames than the positions are refused.
TEST_F(BadState, VelocityFramesOtherThanThePositionsAreRefused) {
  const fs::path p = dir_ / "short.h5";
  fs::copy_file(dir_ / "good.h5", p);
  hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(H5Ldelete(f, "/particles/grains/velocity/value", H5P_DEFAULT), 0);
  const hsize_t dims[3] = {1, 200, 3};
  hid_t sp = H5Screate_simple(3, dims, nullptr);
  hid_t ds =
      H5Dcreate2(f, "/particles/grains/velocity/value", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<double> v(600, 0.0);
  H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(ds);
  H5Sclose(sp);
  H5Fclose(f);
  expect_refused("--from " + p.string(), "they must match");
}

TEST_F(BadState, ACellOtherThanTheScenesIsRefusedWithBothValues) {
  expect_refused("--from " + (dir_ / "good.h5").string() + " --set packing.cell=[6,5]", "[5.000000, 5.000000] d");
}

// Never rename over something that is not a file of ours: as root, a rename would replace the device itself.
TEST_F(BadState, ADeviceAsOutputIsRefused) {
  if (!fs::is_character_file("/dev/full")) GTEST_SKIP() << "no /dev/full here";
  const auto r = run_settle(scene() + " --max-steps 10 -o /dev/full", dir_);
  EXPECT_EQ(r.rc, 4) << r.err;
  EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_character_file("/dev/full")) << "the device was replaced";
}

TEST_F(BadState, PrintSceneToAFullDeviceIsAnError) {
  if (!fs::is_character_file("/dev/full")) GTEST_SKIP() << "no /dev/full here";
  const std::string cmd =
      dem::test::bin_dir() + "/settle " + scene() + " --print-scene > /dev/full 2> " + (dir_ / "err.txt").string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 4);
}

TEST_F(BadState, UnwritableOutputDirectoryIsRefused) {
  const auto r = run_settle(scene() + " --max-steps 10 -o /proc/silbert_out.h5", dir_);
  EXPECT_NE(r.rc, 0);
  EXPECT_FALSE(r.err.empty());
  EXPECT_FALSE(fs::exists("/proc/silbert_out.h5"));
}

TEST_F(BadState, FullDiskLeavesNoFile) {
  // A 4 KiB file-size limit: the output (tens of KiB) cannot be written.
  const fs::path out = dir_ / "big.h5";
  const std::string cmd = "bash -c 'ulimit -f 4; " + dem::test::bin_dir() + "/settle " + scene() +
                          " --max-steps 200 -o " + out.string() + "' 2> " + (dir_ / "err.txt").string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << "settle must exit, not crash";
  EXPECT_EQ(WEXITSTATUS(status), 4);
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "temporary file left: " << e.path();
  std::ifstream in(dir_ / "err.txt");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("settle:"), std::string::npos) << ss.str();
}

}  // namespace
