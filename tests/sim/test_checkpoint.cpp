// Exact checkpoint/restart: runs killed (SIGKILL) or terminated (SIGTERM) at random moments and resumed end
// with datasets byte-identical to an uninterrupted run, at 1 and 2 threads.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "dem/h5io.hpp"
#include "h5compare.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace {

int sh(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const char* kScene = R"([packing]
n = 400
cell = [6, 6]
seed = 5
phi_initial = 0.2
[contact]
mu = 0.5
restitution = 0.7
[run]
max_steps = 300000
ke_stop = 1e-12
frame_every = 100000
observe_every = 500
)";

// Threads, and whether the energy audit runs (without it the pair loop keeps Δs_t in its active list's copy, which
// a checkpoint must capture and a resume re-read: integrator.cpp, history_to_state).
struct CheckpointCase {
  int threads;
  bool audit;
};
// Printed into the test list (and so into CTest's test names): without this GoogleTest prints the raw bytes, padding
// included, which differ from run to run.
void PrintTo(const CheckpointCase& c, std::ostream* os) {
  *os << c.threads << " threads, audit " << (c.audit ? "on" : "off");
}
class Checkpoint : public ::testing::TestWithParam<CheckpointCase> {};

TEST_P(Checkpoint, KilledAtRandomMomentsAndResumedIsByteIdentical) {
  const int threads = GetParam().threads;
  const bool audit = GetParam().audit;
  const fs::path dir = fs::temp_directory_path() / ("silbert_ckpt_" + std::to_string(threads) + (audit ? "" : "_off") +
                                                    "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "s.toml") << kScene << (audit ? "" : "energy_audit = false\n");
  const std::string settle =
      dem::test::bin_dir() + "/settle " + (dir / "s.toml").string() + " --threads " + std::to_string(threads);
  const std::string quiet = " 2>> " + (dir / "log.txt").string();
  ASSERT_EQ(sh(settle + " -o " + (dir / "ref.h5").string() + quiet), 0);

  const std::string resumable = settle + " -o " + (dir / "out.h5").string() + " --checkpoint " +
                                (dir / "ck.h5").string() + " --checkpoint-every 0.2 --resume";
  std::mt19937 gen(1234u + static_cast<unsigned>(threads) + (audit ? 0u : 7u));
  std::uniform_real_distribution<double> delay(0.4, 1.6);
  int kills = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    char t[32];
    std::snprintf(t, sizeof t, "%.2f", delay(gen));
    const int rc = sh("timeout -s KILL " + std::string(t) + " " + resumable + quiet);
    if (rc == 0) break;  // finished before the kill
    ASSERT_EQ(rc, 137) << "expected SIGKILL";
    ++kills;
    EXPECT_FALSE(fs::exists(dir / "out.h5")) << "a killed run must leave no output";
  }
  // One SIGTERM: the run writes a checkpoint and exits with code 5.
  if (!fs::exists(dir / "out.h5")) {
    const int rc = sh("timeout --preserve-status -s TERM 0.8 " + resumable + quiet);
    if (rc != 0) {
      EXPECT_EQ(rc, 5) << "SIGTERM must checkpoint and exit with code 5";
      EXPECT_TRUE(fs::exists(dir / "ck.h5"));
    }
  }
  ASSERT_EQ(sh(resumable + quiet), 0);
  EXPECT_GE(kills, 3) << "the run was too short to be killed three times";
  EXPECT_FALSE(fs::exists(dir / "ck.h5")) << "a finished run removes its checkpoint";
  const auto ref = dem::test::dataset_bytes((dir / "ref.h5").string());
  const auto out = dem::test::dataset_bytes((dir / "out.h5").string());
  ASSERT_GT(ref.size(), 10u);
  EXPECT_EQ(ref, out);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "temporary file left: " << e.path();
  // A finished output makes another --resume a no-op.
  EXPECT_EQ(sh(resumable + quiet), 0);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Threads, Checkpoint,
                         ::testing::Values(CheckpointCase{1, true}, CheckpointCase{2, true}, CheckpointCase{1, false}),
                         [](const auto& p) {
                           return std::to_string(p.param.threads) + (p.param.audit ? "" : "_no_audit");
                         });

// A SIGKILL between create and rename leaves `X.tmp.<pid>`; the next writer of X (a resumed run) removes it, but
// never the temporary file of a live writer, its own, or a name that only looks similar.
TEST(StaleTemporaries, DeadWritersFilesAreRemovedLiveOnesKept) {
  const fs::path dir = fs::temp_directory_path() / ("silbert_stale_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // reaped: its pid names no process now
  const std::string base = (dir / "ck.h5").string();
  const std::string dead = base + ".tmp." + std::to_string(child);
  const std::string own = base + ".tmp." + std::to_string(::getpid());
  const std::string live = base + ".tmp." + std::to_string(::getppid());
  const std::string other = (dir / "out.h5").string() + ".tmp." + std::to_string(child);
  const std::string odd = base + ".tmp.12ab";
  for (const auto& f : {dead, own, live, other, odd}) std::ofstream(f) << "x";
  dem::remove_stale_temporaries(base);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(own));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other)) << "another output's temporary file is not this writer's to judge";
  EXPECT_TRUE(fs::exists(odd));
  fs::remove_all(dir);
}

TEST(CheckpointInput, CorruptedCheckpointIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("silbert_ckbad_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "s.toml") << kScene;
  std::ofstream(dir / "ck.h5") << "not an hdf5 file";
  const int rc = sh(dem::test::bin_dir() + "/settle " + (dir / "s.toml").string() + " -o " + (dir / "o.h5").string() +
                    " --checkpoint " + (dir / "ck.h5").string() + " --resume 2> " + (dir / "err.txt").string());
  EXPECT_EQ(rc, 2);
  std::ifstream in(dir / "err.txt");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("checkpoint"), std::string::npos) << ss.str();
  EXPECT_FALSE(fs::exists(dir / "o.h5"));
  fs::remove_all(dir);
}

// A checkpoint names the build that wrote it; a resumed output records it (`checkpoint_build`), and a resume by
// another build says so (the continuation is then correct but not guaranteed bitwise).
TEST(CheckpointInput, AResumeRecordsTheBuildThatWroteTheCheckpoint) {
  const fs::path dir = fs::temp_directory_path() / ("silbert_ckbuild_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string scene = kScene;  // 60000 steps, ~1 s here; the SIGTERM comes at 0.2 s
  scene.replace(scene.find("max_steps = 300000"), 18, "max_steps = 60000");
  std::ofstream(dir / "s.toml") << scene;
  const std::string run = dem::test::bin_dir() + "/settle " + (dir / "s.toml").string() + " -o " +
                          (dir / "o.h5").string() + " --checkpoint " + (dir / "ck.h5").string() + " --resume 2> " +
                          (dir / "err.txt").string();
  auto err = [&] {
    std::ifstream in(dir / "err.txt");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  auto recorded = [&] {
    const auto par = dem::test::attribute_bytes((dir / "o.h5").string(), "/parameters");
    if (!par.count("checkpoint_build")) return std::string("(none)");
    const auto& b = par.at("checkpoint_build");
    return std::string(std::string(b.begin(), b.end()).c_str());  // stored without a terminator when it fills the type
  };
  for (const bool other : {false, true}) {
    SCOPED_TRACE(other ? "resumed by another build" : "resumed by the same build");
    fs::remove(dir / "o.h5");
    ASSERT_EQ(sh("timeout --preserve-status -s TERM 0.2 " + run), 5) << "SIGTERM must checkpoint and exit 5: " << err();
    std::string writer = dem::read_checkpoint((dir / "ck.h5").string()).writer_build;
    EXPECT_EQ(writer.rfind("git ", 0), 0u) << writer;
    if (other) {  // as if an older binary had written it
      writer = "git 0000000; another compiler";
      hid_t f = H5Fopen((dir / "ck.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      ASSERT_GE(H5Adelete(f, "writer_build"), 0);
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, writer.size() + 1);
      hid_t sp = H5Screate(H5S_SCALAR);
      hid_t a = H5Acreate2(f, "writer_build", t, sp, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(a, t, writer.c_str());
      H5Aclose(a);
      H5Sclose(sp);
      H5Tclose(t);
      H5Fclose(f);
    }
    ASSERT_EQ(sh(run), 0) << err();
    EXPECT_EQ(err().find("another build") != std::string::npos, other) << err();
    EXPECT_EQ(recorded(), writer);
  }
  fs::remove_all(dir);
}

// run.max_steps says only where a run stops, so an interrupted run may be resumed with another --max-steps: the
// output is then byte-identical to an uninterrupted run with the new cap, and records the new scene. A checkpoint
// at or past the new cap, or of a scene that differs in any other key, is refused (exit 2, no output).
TEST(CheckpointInput, AResumeMayChangeOnlyMaxSteps) {
  const fs::path dir = fs::temp_directory_path() / ("silbert_ckcap_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string scene = kScene;  // ke_stop = 1e-12: the run ends at its cap
  scene.replace(scene.find("max_steps = 300000"), 18, "max_steps = 60000");
  std::ofstream(dir / "s.toml") << scene;
  const std::string settle = dem::test::bin_dir() + "/settle " + (dir / "s.toml").string() + " --threads 1";
  const std::string err = " 2> " + (dir / "err.txt").string();
  auto said = [&] {
    std::ifstream in(dir / "err.txt");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  ASSERT_EQ(sh(settle + " --max-steps 90000 -o " + (dir / "ref.h5").string() + err), 0) << said();
  const std::string resumable =
      settle + " -o " + (dir / "out.h5").string() + " --checkpoint " + (dir / "ck.h5").string() + " --resume";
  ASSERT_EQ(sh("timeout --preserve-status -s TERM 0.3 " + resumable + err), 5) << "SIGTERM must checkpoint: " << said();
  const auto ck = dem::read_checkpoint((dir / "ck.h5").string());
  const std::int64_t done = ck.state.step - ck.record.first_step;
  ASSERT_GT(done, 1) << "the checkpoint must be some steps into the run";
  ASSERT_LT(done, 60000);

  // Refused: another key changed, or a cap the checkpoint is already past.
  EXPECT_EQ(sh(resumable + " --max-steps 90000 --set contact.mu=0.4" + err), 2);
  EXPECT_NE(said().find("belongs to another scene"), std::string::npos) << said();
  EXPECT_EQ(sh(resumable + " --max-steps " + std::to_string(done) + err), 2);  // would end without a step
  EXPECT_NE(said().find("run.max_steps >= " + std::to_string(done + 1)), std::string::npos) << said();
  EXPECT_FALSE(fs::exists(dir / "out.h5"));
  EXPECT_TRUE(fs::exists(dir / "ck.h5")) << "a refused resume keeps the checkpoint";

  ASSERT_EQ(sh(resumable + " --max-steps 90000" + err), 0) << said();
  EXPECT_NE(said().find("run.max_steps was 60000"), std::string::npos) << said();
  EXPECT_EQ(dem::test::dataset_bytes((dir / "ref.h5").string()), dem::test::dataset_bytes((dir / "out.h5").string()));
  const auto ref_par = dem::test::attribute_bytes((dir / "ref.h5").string(), "/parameters");
  const auto out_par = dem::test::attribute_bytes((dir / "out.h5").string(), "/parameters");
  for (const char* a : {"scene", "scene_sha256", "steps", "stop_reason"}) EXPECT_EQ(ref_par.at(a), out_par.at(a)) << a;
  fs::remove_all(dir);
}

}  // namespace
