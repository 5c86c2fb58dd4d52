// settle: drop N spheres on a rough bed and let them come to rest (Silbert et al. 2002, Sec. II).
// Usage and exit codes: README.md, "settle".
#include <omp.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "build_info.hpp"
#include "dem/h5io.hpp"
#include "dem/integrator.hpp"
#include "dem/scene.hpp"
#include "dem/setup.hpp"
#include "dem/units.hpp"

namespace {
constexpr int kExitInput = 2, kExitGuard = 3, kExitIo = 4;

dem::Frame snapshot(const dem::State& s) { return dem::Frame{s.step, s.time, s.pos, s.vel, s.omega}; }

// Wraps x, y into the cell for output (the integrator wraps only at list rebuilds).
void wrap_frame(dem::Frame& f, const dem::Box& b) {
  for (auto& p : f.pos) {
    p.x -= b.lx * std::floor(p.x / b.lx);
    p.y -= b.ly * std::floor(p.y / b.ly);
    if (p.x >= b.lx) p.x = 0;
    if (p.y >= b.ly) p.y = 0;
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"settle: settle frictional or frictionless spheres under gravity on a rough bed"};
  std::string scene_path, out_path, from_path;
  std::vector<std::string> sets;
  int threads = 0;
  std::int64_t max_steps = -1;
  bool print_scene = false;
  app.add_option("scene", scene_path, "scene file (TOML)")->required();
  app.add_option("-o,--output", out_path, "output file (HDF5, H5MD layout)");
  app.add_option("--set", sets, "override a scene key: section.key=value (repeatable)");
  app.add_option("--threads", threads, "OpenMP threads (results do not depend on it)")->check(CLI::Range(1, 1024));
  app.add_option("--from", from_path, "start from the last frame of an earlier output");
  app.add_option("--max-steps", max_steps, "override run.max_steps")->check(CLI::Range(int64_t{1}, int64_t{1'000'000'000'000}));
  app.add_flag("--print-scene", print_scene, "print the resolved scene and its SHA-256, then exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitInput;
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
    return 0;
  }
  if (out_path.empty()) {
    std::cerr << "settle: option -o OUT.h5 is required\n";
    return kExitInput;
  }
  {
    namespace fs = std::filesystem;
    const fs::path parent = fs::absolute(out_path).parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec)) {
      std::cerr << "settle: output directory '" << parent.string() << "' does not exist\n";
      return kExitIo;
    }
    if (::access(parent.c_str(), W_OK) != 0) {
      std::cerr << "settle: output directory '" << parent.string() << "' is not writable\n";
      return kExitIo;
    }
  }
  if (threads > 0) omp_set_num_threads(threads);
  const int used_threads = omp_get_max_threads();

  dem::State initial;
  try {
    if (!from_path.empty()) {
      auto loaded = dem::read_state(from_path);
      initial = std::move(loaded.state);
      if (initial.n != scene.n)
        throw dem::InputError("--from state has " + std::to_string(initial.n) + " grains but packing.n = " +
                              std::to_string(scene.n) + "; they must match");
      if (initial.box.lx != scene.cell_x || initial.box.ly != scene.cell_y)
        throw dem::InputError("--from state's cell differs from packing.cell; they must match");
      if (initial.omega.size() != initial.pos.size()) initial.omega.assign(initial.pos.size(), dem::Vec3{});
      initial.ke_armed = true;  // a state given by the user may already be at rest
    } else {
      initial = dem::make_initial_state(scene);
    }
  } catch (const dem::InputError& e) {
    std::cerr << "settle: " << e.what() << "\n";
    return kExitInput;
  }

  auto sim = dem::make_simulation(scene, std::move(initial));
  if (!from_path.empty()) {
    // Refuse a state that would blow up: overlaps above 5% of d or grains below the bed.
    if (sim->max_overlap() > 0.05) {
      std::cerr << "settle: --from state has an overlap of " << sim->max_overlap()
                << " d (grain " << sim->max_overlap_grain() << "); accepted: at most 0.05 d\n";
      return kExitInput;
    }
    for (std::size_t i = 0; i < sim->state().pos.size(); ++i)
      if (sim->state().pos[i].z < 0) {
        std::cerr << "settle: --from state has grain " << i << " below the bed (z = " << sim->state().pos[i].z
                  << "); accepted: z >= 0\n";
        return kExitInput;
      }
  }
  std::vector<dem::Frame> frames;
  frames.push_back(snapshot(sim->state()));
  auto on_frame = [&](const dem::Simulation& s) {
    if (s.state().step != frames.back().step) frames.push_back(snapshot(s.state()));
  };
  auto progress = [](const std::string& line) { std::cerr << "settle: " << line << std::endl; };
  dem::RunResult res;
  try {
    res = dem::run_to_rest(*sim, scene, scene.max_steps, on_frame, progress);
  } catch (const dem::GuardError& e) {
    std::cerr << "settle: " << e.what() << "\n";
    return kExitGuard;
  }
  if (frames.back().step != sim->state().step) frames.push_back(snapshot(sim->state()));
  for (auto& f : frames) wrap_frame(f, sim->state().box);

  dem::OutputData out;
  out.final_state = sim->state();
  out.frames = std::move(frames);
  out.contacts = sim->contacts();
  out.frictional = sim->frictional();
  out.observations = res.observations;
  const auto cp = scene.contact_params();
  auto& P = out.parameters;
  P["schema"] = std::string(dem::kSchema);
  P["scene"] = scene.to_toml();
  P["scene_sha256"] = scene.sha256();
  P["seed"] = scene.seed;
  P["git_commit"] = std::string(build_info::git_commit);
  P["git_dirty"] = static_cast<std::int64_t>(build_info::git_dirty);
  P["compiler"] = std::string(build_info::compiler);
  P["cxx_flags"] = std::string(build_info::cxx_flags);
  P["build_type"] = std::string(build_info::build_type);
  P["hdf5_version"] = std::string(build_info::hdf5_version);
  P["threads"] = static_cast<std::int64_t>(used_threads);
  P["command_line"] = cmdline.str();
  P["from"] = from_path;
  P["stop_reason"] = res.stop_reason;
  P["steps"] = sim->state().step;
  P["wall_seconds"] = res.wall_seconds;
  P["gamma_n"] = cp.gamma_n;
  P["gamma_t"] = cp.gamma_t;
  P["kt"] = cp.kt;
  P["dt"] = scene.dt();
  P["collision_time"] = dem::collision_time(cp.kn, cp.gamma_n, 0.5 * dem::units::mass);
  P["final_kinetic_energy"] = sim->kinetic_energy();
  P["n_bed"] = static_cast<std::int64_t>(sim->state().bed.size());
  P["unit_length"] = std::string(dem::units::length_name);
  P["unit_mass"] = std::string(dem::units::mass_name);
  P["unit_time"] = std::string(dem::units::time_name);
  try {
    dem::write_output(out_path, out);
  } catch (const std::exception& e) {
    std::cerr << "settle: " << e.what() << "\n";
    return kExitIo;
  }
  std::cerr << "settle: " << res.stop_reason << " after " << res.steps << " steps, " << res.wall_seconds
            << " s wall, KE/grain " << sim->kinetic_energy() << ", " << sim->contact_count() << " contacts\n";
  return 0;
}
