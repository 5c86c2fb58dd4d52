// settle: drop N spheres on a rough bed and let them come to rest (Silbert et al. 2002, Sec. II).
// Usage and exit codes: README.md, "settle".
#include <omp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "build_info.hpp"
#include "dem/h5io.hpp"
#include "dem/integrator.hpp"
#include "dem/scene.hpp"
#include "dem/setup.hpp"
#include "dem/units.hpp"

namespace {
constexpr int kExitInput = 2, kExitGuard = 3, kExitIo = 4, kExitInterrupted = 5;
constexpr double kCheckpointEveryMin = 0.01, kCheckpointEveryMax = 1e7;  // seconds

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }

// Scene identity of an existing output (empty when unreadable).
std::string output_scene_sha(const std::string& path) {
  if (!std::filesystem::exists(path)) return {};
  try {
    return dem::scene_from_text(dem::read_state(path).scene_text, path).sha256();
  } catch (const std::exception&) {
    return {};
  }
}

// The flags the simulator was compiled with: every target's, then sim/'s own (cmake/BuildInfo.cmake).
std::string sim_cxx_flags() {
  const std::string common = build_info::cxx_flags, own = build_info::sim_flags;
  return own.empty() ? common : common.empty() ? own : common + " " + own;
}

// One line that tells builds apart: commit (and the diff's SHA-256 when the tree was dirty), compiler, flags,
// build type. Written into checkpoints and compared on --resume.
std::string build_identity() {
  std::string id = std::string("git ") + build_info::git_commit;
  if (build_info::git_dirty) id += std::string(" dirty diff-sha256 ") + build_info::git_diff_sha256;
  return id + "; " + build_info::compiler + "; " + sim_cxx_flags() + "; " + build_info::build_type;
}

// SHA-256 of a file's bytes (the --from state's identity).
std::string file_sha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return dem::sha256_hex(bytes.str());
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"settle: settle frictional or frictionless spheres under gravity on a rough bed"};
  std::string scene_path, out_path, from_path;
  std::vector<std::string> sets;
  int threads = 0;
  std::int64_t max_steps = -1;
  bool print_scene = false, resume = false;
  std::string checkpoint_path;
  double checkpoint_every = 600;
  app.add_option("scene", scene_path, "scene file (TOML)")->required();
  app.add_option("-o,--output", out_path, "output file (HDF5, H5MD layout)");
  // One value per --set (CLI11 would otherwise let a vector option swallow the scene path that follows it).
  app.add_option("--set", sets, "override a scene key: section.key=value (repeatable, one key each)")
      ->allow_extra_args(false);
  app.add_option("--threads", threads, "OpenMP threads (results do not depend on it)")->check(CLI::Range(1, 1024));
  app.add_option("--from", from_path, "start from the last frame of an earlier output");
  app.add_option("--max-steps", max_steps, "override run.max_steps")
      ->check(CLI::Range(int64_t{1}, int64_t{1'000'000'000'000}));
  app.add_flag("--print-scene", print_scene, "print the resolved scene and its SHA-256, then exit");
  auto* checkpoint_opt = app.add_option("--checkpoint", checkpoint_path,
                                        "write an exact checkpoint here periodically and on SIGTERM/SIGINT");
  app.add_option("--checkpoint-every", checkpoint_every, "seconds of wall time between checkpoints (default 600)")
      ->check(CLI::Range(kCheckpointEveryMin, kCheckpointEveryMax))
      ->needs(checkpoint_opt);
  app.add_flag("--resume", resume, "continue from --checkpoint if it exists (else start afresh)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::cerr << "settle: " << e.what() << " (settle --help lists the options)\n";
    return kExitInput;
  }
  // CLI::Range lets NaN through (every comparison with it is false).
  if (!std::isfinite(checkpoint_every)) {
    std::cerr << "settle: --checkpoint-every " << checkpoint_every << ": accepted: [" << kCheckpointEveryMin << ", "
              << kCheckpointEveryMax << "] seconds\n";
    return kExitInput;
  }
  std::ostringstream cmdline;
  for (int i = 0; i < argc; ++i) cmdline << (i ? " " : "") << argv[i];

  dem::Scene scene;
  try {
    scene = dem::load_scene(scene_path, sets);
    if (max_steps > 0) scene.max_steps = max_steps;
  } catch (const dem::InputError& e) {
    std::cerr << "settle: " << e.what() << "\n";
    return kExitInput;
  }
  if (print_scene) {
    std::cout << scene.to_toml() << "# sha256 " << scene.sha256() << "\n";
    std::cout.flush();
    if (!std::cout) {
      std::cerr << "settle: cannot write the scene to standard output\n";
      return kExitIo;
    }
    return 0;
  }
  if (out_path.empty()) {
    std::cerr << "settle: option -o OUT.h5 is required\n";
    return kExitInput;
  }
  {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!checkpoint_path.empty() && fs::weakly_canonical(out_path, ec) == fs::weakly_canonical(checkpoint_path, ec)) {
      std::cerr << "settle: -o and --checkpoint name the same file '" << out_path << "'; give two different files\n";
      return kExitInput;
    }
    // Both files are renamed into place: the directory must take a new file, and what is there now must be an
    // earlier file of ours (a regular file), never a directory or a device.
    for (const auto& [what, path] : {std::pair{"output", out_path}, std::pair{"checkpoint", checkpoint_path}}) {
      if (path.empty()) continue;
      const fs::path parent = fs::absolute(path).parent_path();
      if (!fs::is_directory(parent, ec)) {
        std::cerr << "settle: " << what << " directory '" << parent.string() << "' does not exist\n";
        return kExitIo;
      }
      if (::access(parent.c_str(), W_OK) != 0) {
        std::cerr << "settle: " << what << " directory '" << parent.string() << "' is not writable\n";
        return kExitIo;
      }
      if (fs::exists(path, ec) && !fs::is_regular_file(path, ec)) {
        std::cerr << "settle: " << what << " '" << path << "' exists and is not a regular file; accepted: a new "
                  << "file or an earlier " << what << "\n";
        return kExitIo;
      }
    }
  }
  if (threads > 0) omp_set_num_threads(threads);
  const int used_threads = omp_get_max_threads();

  if (resume && checkpoint_path.empty()) {
    std::cerr << "settle: --resume needs --checkpoint FILE\n";
    return kExitInput;
  }
  const std::string scene_text = scene.to_toml(), scene_sha = scene.sha256();
  const std::string build_id = build_identity();
  if (resume && output_scene_sha(out_path) == scene_sha) {
    std::cerr << "settle: " << out_path << " already holds this scene's finished run; nothing to do\n";
    return 0;
  }

  std::unique_ptr<dem::Simulation> sim;
  dem::RunRecord record;
  bool resumed = false;
  std::string checkpoint_build, from_sha;
  try {
    if (resume && std::filesystem::exists(checkpoint_path)) {
      auto ck = dem::read_checkpoint(checkpoint_path);
      if (ck.scene_sha256 != scene_sha) {
        // run.max_steps only says where the run stops, so a checkpoint of the same scene with another cap is a
        // state of this run's trajectory too (an interrupted run may be resumed with a new --max-steps), as long
        // as it has not gone past this run's cap. Any other key is another run.
        std::int64_t their_cap = 0;
        bool same_but_cap = false;
        try {
          dem::Scene theirs = dem::scene_from_text(ck.scene_text, checkpoint_path);
          their_cap = theirs.max_steps;
          theirs.max_steps = scene.max_steps;
          same_but_cap = theirs.sha256() == scene_sha;
        } catch (const dem::InputError&) {
        }
        if (!same_but_cap)
          throw dem::InputError("checkpoint '" + checkpoint_path + "' belongs to another scene (sha256 " +
                                ck.scene_sha256 + ", this scene " + scene_sha + ")");
        // At done = max_steps the run would end without a step, its last contacts not recomputed as an
        // uninterrupted run's are: so the new cap must lie beyond the checkpoint.
        const std::int64_t done = ck.state.step - ck.record.first_step;
        if (done >= scene.max_steps)
          throw dem::InputError(
              "checkpoint '" + checkpoint_path + "' is " + std::to_string(done) +
              " steps into its run, not before this run's run.max_steps = " + std::to_string(scene.max_steps) +
              "; accepted: run.max_steps >= " + std::to_string(done + 1));
        std::cerr << "settle: the checkpoint's run.max_steps was " << their_cap << ", this run's is " << scene.max_steps
                  << "\n";
      }
      if (ck.state.n != scene.n) throw dem::InputError("checkpoint grain count differs from packing.n");
      sim = dem::make_simulation(scene, std::move(ck.state), {}, &ck.carry);
      record = std::move(ck.record);
      resumed = true;
      checkpoint_build = ck.writer_build;
      // Bitwise continuation holds for the build that wrote the checkpoint; another one continues correctly but
      // may round differently. Allowed (a sweep may be resumed after an update), said, and recorded.
      if (checkpoint_build != build_id)
        std::cerr << "settle: warning: checkpoint written by another build ("
                  << (checkpoint_build.empty() ? std::string("not recorded") : checkpoint_build)
                  << "); the output records it as checkpoint_build\n";
      std::cerr << "settle: resuming from " << checkpoint_path << " at step " << sim->state().step << "\n";
    } else {
      dem::State initial;
      if (!from_path.empty()) {
        auto loaded = dem::read_state(from_path);
        from_sha = file_sha256(from_path);
        initial = std::move(loaded.state);
        if (initial.n != scene.n)
          throw dem::InputError("--from state has " + std::to_string(initial.n) +
                                " grains but packing.n = " + std::to_string(scene.n) + "; they must match");
        if (initial.box.lx != scene.cell_x || initial.box.ly != scene.cell_y)
          throw dem::InputError("--from state's cell is [" + std::to_string(initial.box.lx) + ", " +
                                std::to_string(initial.box.ly) + "] d but packing.cell = [" +
                                std::to_string(scene.cell_x) + ", " + std::to_string(scene.cell_y) +
                                "] d; they must match");
        if (initial.omega.size() != initial.pos.size()) initial.omega.assign(initial.pos.size(), dem::Vec3{});
        for (std::size_t i = 0; i < initial.pos.size(); ++i)
          if (initial.pos[i].z < 0)
            throw dem::InputError("--from state has grain " + std::to_string(i) +
                                  " below the bed (z = " + std::to_string(initial.pos[i].z) + "); accepted: z >= 0");
        initial.ke_armed = true;  // a state given by the user may already be at rest
      } else {
        initial = dem::make_initial_state(scene);
      }
      sim = dem::make_simulation(scene, std::move(initial));
      if (!from_path.empty() && sim->max_overlap() > 0.05)
        throw dem::InputError("--from state has an overlap of " + std::to_string(sim->max_overlap()) + " d (grain " +
                              std::to_string(sim->max_overlap_grain()) + "); accepted: at most 0.05 d");
      record = dem::begin_run(*sim);
    }
  } catch (const dem::InputError& e) {
    std::cerr << "settle: " << e.what() << "\n";
    return kExitInput;
  }

  // A file-size limit (ulimit -f) must surface as a write error, not kill us with a partial file behind.
  std::signal(SIGXFSZ, SIG_IGN);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  using clock = std::chrono::steady_clock;
  auto last_checkpoint = clock::now();
  auto save_checkpoint = [&](const dem::Simulation& s, const dem::RunRecord& r) {
    bool ok = true;
    try {
      dem::write_checkpoint(checkpoint_path, s, r, scene_text, scene_sha, build_id);
    } catch (const std::exception& e) {
      std::cerr << "settle: warning: checkpoint not written (" << e.what() << "); the previous one is kept\n";
      ok = false;
    }
    last_checkpoint = clock::now();
    return ok;
  };
  dem::RunHooks hooks;
  hooks.progress = [](const std::string& line) { std::cerr << "settle: " << line << std::endl; };
  if (!checkpoint_path.empty()) {
    hooks.checkpoint_due = [&] {
      return clock::now() - last_checkpoint > std::chrono::duration<double>(checkpoint_every);
    };
    hooks.checkpoint = [&](const dem::Simulation& s, const dem::RunRecord& r) { save_checkpoint(s, r); };
  }
  hooks.stop_flag = &g_stop;
  bool finished = false;
  try {
    finished = dem::run_to_rest(*sim, scene, scene.max_steps, record, hooks);
  } catch (const dem::GuardError& e) {
    std::cerr << "settle: " << e.what() << "\n";
    if (!checkpoint_path.empty()) std::cerr << "settle: the last good checkpoint is kept: " << checkpoint_path << "\n";
    return kExitGuard;
  }
  if (!finished) {
    if (checkpoint_path.empty()) {
      std::cerr << "settle: interrupted at step " << sim->state().step << "; no --checkpoint was given, nothing kept\n";
    } else {
      if (save_checkpoint(*sim, record))
        std::cerr << "settle: interrupted at step " << sim->state().step << "; checkpoint written to "
                  << checkpoint_path << " (continue with --resume)\n";
      else
        std::cerr << "settle: interrupted at step " << sim->state().step << "; no new checkpoint ("
                  << (std::filesystem::exists(checkpoint_path) ? "the previous one is kept" : "none was written")
                  << ")\n";
    }
    return kExitInterrupted;
  }

  dem::OutputData out;
  out.final_state = sim->state();
  out.frames = record.frames;
  out.contacts = sim->contacts();
  out.frictional = sim->frictional();
  out.energy_audit = sim->energy_audit();
  out.observations = record.observations;
  const auto cp = scene.contact_params();
  const auto en = sim->energies();
  const auto& st = sim->state();
  auto& P = out.parameters;
  P["schema"] = std::string(dem::kSchema);
  P["scene"] = scene_text;
  P["scene_sha256"] = scene_sha;
  P["seed"] = scene.seed;
  P["git_commit"] = std::string(build_info::git_commit);
  P["git_dirty"] = static_cast<std::int64_t>(build_info::git_dirty);
  P["git_diff_sha256"] = std::string(build_info::git_diff_sha256);
  P["compiler"] = std::string(build_info::compiler);
  P["cxx_flags"] = sim_cxx_flags();
  P["build_type"] = std::string(build_info::build_type);
  P["hdf5_version"] = std::string(build_info::hdf5_version);
  P["threads"] = static_cast<std::int64_t>(used_threads);
  P["command_line"] = cmdline.str();
  P["from"] = from_path;
  P["from_sha256"] = from_sha;
  P["resumed"] = static_cast<std::int64_t>(resumed);
  if (resumed) P["checkpoint_build"] = checkpoint_build;
  P["stop_reason"] = record.stop_reason;
  P["steps"] = st.step;
  P["wall_seconds"] = record.wall_seconds;
  P["gamma_n"] = cp.gamma_n;
  P["gamma_t"] = cp.gamma_t;
  P["kt"] = cp.kt;
  P["dt"] = scene.dt();
  P["collision_time"] = dem::collision_time(cp.kn, cp.gamma_n, 0.5 * dem::units::mass);
  P["final_kinetic_energy"] = sim->kinetic_energy();
  P["max_overlap"] = sim->max_overlap();
  P["n_bed"] = static_cast<std::int64_t>(st.bed.size());
  if (sim->energy_audit()) {  // without the audit these are not computed (README, "Output layout")
    P["energy_gravity_work"] = record.potential0 - en.potential;
    P["energy_kinetic"] = en.kinetic;
    P["energy_elastic"] = en.elastic;
    P["energy_dissipated_normal"] = st.dissipated.normal_dashpot;
    P["energy_dissipated_tangential"] = st.dissipated.tangential_dashpot;
    P["energy_dissipated_coulomb"] = st.dissipated.coulomb;
    P["energy_residual"] = dem::energy_residual(*sim, record);
  }
  P["unit_length"] = std::string(dem::units::length_name);
  P["unit_mass"] = std::string(dem::units::mass_name);
  P["unit_time"] = std::string(dem::units::time_name);
  P["unit_velocity"] = std::string(dem::units::velocity_name);
  P["unit_angular_velocity"] = std::string(dem::units::angular_velocity_name);
  P["unit_force"] = std::string(dem::units::force_name);
  P["unit_energy"] = std::string(dem::units::energy_name);
  P["unit_stiffness"] = std::string(dem::units::stiffness_name);
  P["unit_damping"] = std::string(dem::units::damping_name);
  try {
    dem::write_output(out_path, out);
  } catch (const std::exception& e) {
    std::cerr << "settle: " << e.what() << "\n";
    // After a failed write, HDF5's own exit handler may crash closing the broken file: skip it (the temporary
    // file is already removed).
    std::cerr.flush();
    std::fflush(nullptr);
    ::_exit(kExitIo);
  }
  if (!checkpoint_path.empty()) {
    std::error_code ec;
    std::filesystem::remove(checkpoint_path, ec);    // the output is complete; a re-run with --resume is a no-op
    dem::remove_stale_temporaries(checkpoint_path);  // a checkpoint write cut short by SIGKILL in an earlier attempt
  }
  std::cerr << "settle: " << record.stop_reason << " after " << (st.step - record.first_step) << " steps, "
            << record.wall_seconds << " s wall, KE/grain " << sim->kinetic_energy() << ", " << sim->contact_count()
            << " contacts, max overlap " << sim->max_overlap() << " d";
  if (sim->energy_audit()) std::cerr << ", energy residual " << dem::energy_residual(*sim, record);
  else std::cerr << ", no energy audit (run.energy_audit = false)";
  std::cerr << "\n";
  return 0;
}
