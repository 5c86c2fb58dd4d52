// bench_settle: particle-steps per second of this project's simulator against LAMMPS
// `pair_style gran/hooke/history` on identical workloads (issue 6). Benchmarks print figures; they are not
// timed tests. Usage: bench/README section in bench/RESULTS.md, or `bench_settle --help`.
//
// Modes
//   bench_settle [--work DIR] [--reps R] [--results FILE] [--only NAME] [--no-lammps] [--steps-scale X]
//       the driver: prepares (or reuses) the workloads in DIR, runs every (workload, program, width) in a
//       child process R times, interleaved, and prints the medians; writes FILE (Markdown) when given. Then the
//       size scans (dense2k tiled K x K, and stacked K times in z; our 1-thread runs only); --only NAMES picks
//       workloads, "scan" the scans.
//   bench_settle --prepare [--work DIR]          only make the workload files
//   bench_settle --run FILE.h5 --threads T --steps S [--no-audit] [--active-skin D] [--repeat R] [--warmup W]
//       child: time S steps of our simulator on a workload file; prints one "RESULT key=value ..." line.
//       --repeat: the S steps R times, each from the file's start (R rounded up to odd); the median run is printed
//       --warmup: W untimed steps before the timed S (first list builds and first touch of their memory)
//       --no-audit: the scene key run.energy_audit = false (no energy audit, as LAMMPS: the like-for-like run)
//       --active-skin: SimOptions::active_skin (the no-audit pair loop's active list; tuning only)
//       --active-skin-max: SimOptions::active_skin_max (= --active-skin: a fixed active skin; tuning only)
//       --active-hot-steps: SimOptions::active_hot_steps (0: no hot grains; tuning only)
//       --pipeline-min: SimOptions::pipeline_min (a huge value: no pipelined steps; tuning only)
//   bench_settle --trajectory-write REF.h5 [--work DIR] [--threads T]
//   bench_settle --trajectory-check REF.h5 [--threads T] [--tol 1e-9] [--no-audit]
//       physics check: 10^4 steps of a fixed dense pile (N = 2000) from the initial state stored in REF.h5;
//       the final positions must agree with those stored to within --tol d (minimum image in x, y).
//
// Model and parameters (identical for both programs): Hooke, k_n = 2e5 mg/d, k_t = 2/7 k_n, ε = 0.88
// (γ_n by Eqs. 4-5 with m_eff = m/2, γ_t = γ_n/2), μ = 0.5 (μ = 0 for the frictionless workload relax20k, which
// our simulator runs as its frictionless variant and LAMMPS as gran/hooke + nve with xmu = 0: no history, no spin), δt
// = 1e-4 √(d/g) exactly (run.dt_factor = 1e-4·√(2e5)), skin 0.1 d, g = 1, bed spheres frozen (m_eff = m against the bed
// in both). Both programs start from the same positions, velocities and spins with zero tangential history.
#include <fcntl.h>
#include <hdf5.h>
#include <omp.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "dem/integrator.hpp"
#include "dem/neighbor.hpp"
#include "dem/rng.hpp"
#include "dem/scene.hpp"
#include "dem/setup.hpp"
#include "dem/state.hpp"

namespace fs = std::filesystem;
using dem::Vec3;

namespace {

constexpr double kDt = 1e-4;
// Recipe version of each cached workload file: bump one when its recipe changes (that file is then remade).
int prep_version(const std::string& path) { return path.find("dense200k") != std::string::npos ? 2 : 1; }

// ---------------------------------------------------------------------------------------------------------
// The model, as a Scene (the only place the parameters are set).
dem::Scene bench_scene(std::int64_t n, double lx, double ly, double mu = 0.5) {
  dem::Scene s;
  s.n = n;
  s.cell_x = lx;
  s.cell_y = ly;
  s.law = dem::LawKind::hooke;
  s.kn = 2e5;
  s.kt_over_kn = 2.0 / 7.0;
  s.restitution = 0.88;
  s.gamma_n.reset();
  s.gamma_t_over_gamma_n = 0.5;
  s.mu = mu;
  s.dt_factor = kDt * std::sqrt(s.kn);  // δt = dt_factor·√(m/k_n) = 1e-4
  s.skin = 0.1;
  s.max_overlap = 0.05;
  return s;
}

// The pair kernel a simulation of the benchmark model gets on this machine (DEM_SIMD applies).
std::string pair_kernel_in_use() {
  dem::State s;
  s.n = 1;
  s.box = dem::Box{4, 4};
  s.pos = {{2, 2, 2}};
  s.vel = {{0, 0, 0}};
  return dem::make_simulation(bench_scene(1, 4, 4), std::move(s))->pair_kernel();
}

// ---------------------------------------------------------------------------------------------------------
// Workload files: a small HDF5 layout of our own (attributes lx, ly, n, mu (absent: 0.5); datasets pos, vel,
// omega [N][3] (empty for μ = 0), bed [Nb][3]; the reference file adds final_pos [N][3] and attribute steps).
struct Workload {
  dem::State state;
  double mu = 0.5;              // the model's friction coefficient for this workload
  std::vector<Vec3> final_pos;  // reference only
  std::int64_t ref_steps = 0;
  std::map<std::string, std::string> notes;
};

void h5_write_vec3(hid_t f, const char* name, std::span<const Vec3> v) {
  hsize_t dims[2] = {v.size(), 3};
  hid_t sp = H5Screate_simple(2, dims, nullptr);
  hid_t ds = H5Dcreate2(f, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (ds < 0) throw std::runtime_error(std::string("cannot create dataset ") + name);
  if (!v.empty()) H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(ds);
  H5Sclose(sp);
}
std::vector<Vec3> h5_read_vec3(hid_t f, const char* name) {
  hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
  if (ds < 0) throw std::runtime_error(std::string("missing dataset ") + name);
  hid_t sp = H5Dget_space(ds);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  std::vector<Vec3> v(dims[0]);
  if (!v.empty()) H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(ds);
  return v;
}
void h5_attr_double(hid_t f, const char* name, double x) {
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(f, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &x);
  H5Aclose(a);
  H5Sclose(sp);
}
double h5_read_attr_double(hid_t f, const char* name) {
  double x = NAN;
  hid_t a = H5Aopen(f, name, H5P_DEFAULT);
  if (a < 0) throw std::runtime_error(std::string("missing attribute ") + name);
  H5Aread(a, H5T_NATIVE_DOUBLE, &x);
  H5Aclose(a);
  return x;
}
void h5_attr_string(hid_t f, const char* name, const std::string& s) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, s.size() + 1);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(f, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, s.c_str());
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

void save_workload(const std::string& path, const Workload& w) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot create " + tmp);
  const auto& s = w.state;
  h5_attr_double(f, "lx", s.box.lx);
  h5_attr_double(f, "ly", s.box.ly);
  h5_attr_double(f, "n", static_cast<double>(s.n));
  h5_attr_double(f, "mu", w.mu);
  h5_attr_double(f, "prep_version", prep_version(path));
  for (const auto& [k, v] : w.notes) h5_attr_string(f, k.c_str(), v);
  h5_write_vec3(f, "pos", s.pos);
  h5_write_vec3(f, "vel", s.vel);
  h5_write_vec3(f, "omega", s.omega);
  h5_write_vec3(f, "bed", s.bed);
  if (!w.final_pos.empty()) {
    h5_write_vec3(f, "final_pos", w.final_pos);
    h5_attr_double(f, "steps", static_cast<double>(w.ref_steps));
  }
  H5Fclose(f);
  fs::rename(tmp, path);
}

Workload load_workload(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!fs::exists(path)) throw std::runtime_error("workload file '" + path + "' does not exist");
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot open '" + path + "'");
  Workload w;
  auto& s = w.state;
  s.box.lx = h5_read_attr_double(f, "lx");
  s.box.ly = h5_read_attr_double(f, "ly");
  dem::assign_from(s.pos, h5_read_vec3(f, "pos"));
  dem::assign_from(s.vel, h5_read_vec3(f, "vel"));
  dem::assign_from(s.omega, h5_read_vec3(f, "omega"));
  s.bed = h5_read_vec3(f, "bed");
  s.n = static_cast<std::int64_t>(s.pos.size());
  if (H5Aexists(f, "mu") > 0) w.mu = h5_read_attr_double(f, "mu");
  if (H5Lexists(f, "final_pos", H5P_DEFAULT) > 0) {
    w.final_pos = h5_read_vec3(f, "final_pos");
    w.ref_steps = static_cast<std::int64_t>(h5_read_attr_double(f, "steps"));
  }
  H5Fclose(f);
  return w;
}

bool workload_current(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!fs::exists(path)) return false;
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  double v = NAN;
  hid_t a = H5Aopen(f, "prep_version", H5P_DEFAULT);
  if (a >= 0) {
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
  }
  H5Fclose(f);
  return v == prep_version(path);
}

void wrap_xy(dem::State& s) {
  for (auto& p : s.pos) {
    p.x -= s.box.lx * std::floor(p.x / s.box.lx);
    p.y -= s.box.ly * std::floor(p.y / s.box.ly);
    if (p.x >= s.box.lx) p.x = 0;
    if (p.y >= s.box.ly) p.y = 0;
  }
}

// ---------------------------------------------------------------------------------------------------------
// Workload recipes.
//
// Dense piles: the random gas of make_initial_state() at φ_i = 0.35 (the densest accepted, to shorten the
// fall), settled with our simulator and the benchmark's model but a longer step (dt_factor 0.2, i.e.
// δt = 4.5e-4, a ninth of t_col) until the mean KE per grain is below 1e-4 mgd (the grains have landed and
// the pile is nearly at rest) or 150 000 steps. Pile height ≈ 44 d for every N: cells are 20·√(N/20000) d
// wide (6.32, 20, 63.2 d). N = 200000 is the N = 2000 pile tiled 10 × 10 (bed and grains), so it is not
// settled separately; its tiles are exact periodic copies, and its grains are renumbered by a fixed random
// permutation (index uncorrelated with position, as in a pile settled from the gas).
// Dilute stage: the N = 20000 gas at φ_i = 0.13 (20 × 20, height 201 d) with every grain given
// v = −5 ẑ (free fall for t = 5 √(d/g), mid-fall of a real run): the bottom layer hits the bed during the
// measurement and the list is rebuilt every ~100 steps, as in the falling stage.
// Relaxing frictionless pile (μ = 0): the paper's start, the N = 20000 gas at φ_i = 0.13 (height 201 d) at rest,
// settled like the dense piles but with μ = 0, and stopped once the mean KE per grain falls below 0.15 mgd: the
// long middle stage of a frictionless run, after the bulk has landed, where the last grains of the tall column
// arrive fast and bounce on the surface (ε = 0.88) and the neighbour list is rebuilt every few tens of steps.
// (The paper-size μ = 0 run of the full profile passes KE/grain 0.15 at step ~2.1·10⁵, then stays near 0.12 for
// more than 4·10⁴ steps; it reaches ke_stop after 3.65·10⁶.)
// Landing pile (μ = 0.5): the same gas at rest, stopped once the grains have N contacts while the mean KE per grain
// is still above 1 mgd: the impact stage, where the lower part of the column has landed and is dense while the
// upper part still falls at up to ~10 √(gd), so more than 1/16 of the grains are fast (no hot grains) and the
// active list is rebuilt every few steps. (The paper-size μ = 0 run with 1 thread: ~800 steps/s there, t ≈ 14–19,
// against ~1300 in the relaxing stage after it.)
struct Spec {
  std::string name;
  std::string what;
  std::int64_t n;
  double cell;
  std::int64_t steps;  // per repetition (before --steps-scale)
  double mu = 0.5;
};

std::vector<Spec> specs() {
  return {
      {"dense20k", "(a) dense settled pile, N = 20000, 20 x 20", 20000, 20.0, 2000},
      {"dilute20k", "(b) dilute falling gas, N = 20000, 20 x 20, phi_i = 0.13, v = -5 z", 20000, 20.0, 2000},
      {"dense2k", "(c) dense pile, N = 2000, 6.32 x 6.32", 2000, 20.0 * std::sqrt(0.1), 10000},
      {"dense200k",
       "(c) dense pile, N = 200000, 63.2 x 63.2 (N = 2000 pile tiled 10 x 10, grains renumbered at random)", 200000,
       20.0 * std::sqrt(10.0), 200},
      {"relax20k",
       "(d) relaxing frictionless pile, N = 20000, 20 x 20, mu = 0, from phi_i = 0.13 at KE/grain 0.15 (the stage "
       "after the fall)",
       20000, 20.0, 2000, 0.0},
      {"land20k",
       "(e) landing pile, N = 20000, 20 x 20, mu = 0.5, from phi_i = 0.13 until N contacts at KE/grain > 1 (the "
       "impact stage)",
       20000, 20.0, 1000},
  };
}

// Settles until the mean KE per grain is below ke_target after landing (and past 10000 steps) or 150 000 steps.
// With min_contacts > 0: instead until there are that many contacts while KE per grain is above 1 (landing).
dem::State settle_pile(std::int64_t n, double cell, int threads, double mu = 0.5, double ke_target = 1e-4,
                       double phi_initial = 0.35, std::int64_t min_contacts = 0) {
  dem::Scene prep = bench_scene(n, cell, cell, mu);
  prep.phi_initial = phi_initial;
  prep.seed = 1;
  prep.dt_factor = 0.2;
  dem::validate(prep);
  dem::State init = dem::make_initial_state(prep);
  if (mu > 0 && init.omega.size() != init.pos.size()) init.omega.assign(init.pos.size(), Vec3{});
  omp_set_num_threads(threads);
  auto sim = dem::make_simulation(prep, std::move(init));
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t max_steps = 150000;
  std::int64_t k = 0;
  bool landed = false;
  for (; k < max_steps; ++k) {
    sim->step();
    const double ke = sim->kinetic_energy();
    if (!std::isfinite(ke)) throw std::runtime_error("workload preparation blew up");
    if (ke > 1e-2) landed = true;  // the gas has fallen and is colliding
    if ((k + 1) % 5000 == 0)
      std::fprintf(stderr, "bench: settling N=%lld: step %lld  KE/grain %.3e  contacts %lld  %.0f s\n",
                   static_cast<long long>(n), static_cast<long long>(k + 1), ke,
                   static_cast<long long>(sim->contact_count()),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (min_contacts > 0) {
      if (ke > 1 && sim->contact_count() >= min_contacts) break;
    } else if (landed && ke < ke_target && k > 10000) {
      break;
    }
  }
  dem::State s = sim->state();
  s.history = dem::ContactHistory{};
  s.step = 0;
  s.time = 0;
  s.ke_armed = false;
  wrap_xy(s);
  std::fprintf(stderr, "bench: settled N=%lld after %lld steps (KE/grain %.3e)\n", static_cast<long long>(n),
               static_cast<long long>(k), sim->kinetic_energy());
  return s;
}

// Grain numbering uncorrelated with position, as in a pile settled from the random gas (copy-major order would
// keep each copy's 2000 grains together in memory). A fixed permutation. It matters below SimOptions::sort_min
// only: from N = 4096 the simulator re-sorts the grains into cell order.
void renumber(dem::State& s) {
  dem::Rng rng(1, 99);
  for (std::size_t i = s.pos.size() - 1; i > 0; --i) {
    const std::size_t r = static_cast<std::size_t>(rng.next_u64() % (i + 1));
    std::swap(s.pos[i], s.pos[r]);
    std::swap(s.vel[i], s.vel[r]);
    std::swap(s.omega[i], s.omega[r]);
  }
}

// Appends a copy of base's grains and bed shifted by off.
void append_copy(dem::State& s, const dem::State& base, const Vec3& off) {
  for (std::size_t i = 0; i < base.pos.size(); ++i) {
    s.pos.push_back(base.pos[i] + off);
    s.vel.push_back(base.vel[i]);
    s.omega.push_back(base.omega[i]);
  }
  for (const auto& b : base.bed) s.bed.push_back(b + off);
  s.n = static_cast<std::int64_t>(s.pos.size());
}

dem::State tile(const dem::State& base, int k) {
  dem::State s;
  s.box = {base.box.lx * k, base.box.ly * k};
  for (int ty = 0; ty < k; ++ty)
    for (int tx = 0; tx < k; ++tx) append_copy(s, base, Vec3{tx * base.box.lx, ty * base.box.ly, 0});
  renumber(s);
  return s;
}

// The pile stacked k times in z, each copy on its own copy of the bed, the copies 2 d apart (bed sphere centres
// 2 d above the copy below's highest grain, so no pair crosses between copies and each copy rests on its bed as
// the pile does). The cross-section, and with it the grains per layer of height, stays that of the base pile while
// N grows.
dem::State stack(const dem::State& base, int k) {
  double zmax = -INFINITY, zbed = INFINITY;
  for (const auto& p : base.pos) zmax = std::max(zmax, p.z);
  for (const auto& b : base.bed) zbed = std::min(zbed, b.z);
  const double dz = zmax - zbed + 2.0;
  dem::State s;
  s.box = base.box;
  for (int c = 0; c < k; ++c) append_copy(s, base, Vec3{0, 0, c * dz});
  renumber(s);
  return s;
}

// Scaling in N (the size scan of `make bench`): the dense2k pile tiled K × K. Every tile is an exact periodic copy,
// so the pile height, the contacts per grain and the work per grain are the same at every N (the code path is
// settle's at each size: sorting from SimOptions::sort_min, the pipelined step from pipeline_min). The grain and
// pair data take ~0.7-0.8 kB per grain (peak RSS less the process's fixed ~16 MiB): N = 18000 fits the 32 MiB
// last-level cache, N = 50000 does not. K = 10 is the dense200k file.
// Every size runs the same 20 untimed and 200 timed steps from the same start, so every tile goes through the same
// motion and the same list builds (the tiles stay copies up to rounding), and the first lists are built and their
// memory touched before the clock starts; small piles repeat them (--repeat) to at least 2e7 particle-steps per
// timed run.
constexpr int kScanTiles[] = {1, 2, 3, 5, 7, 10, 14, 20};
// The second scan: the same pile stacked K times (stack()), the same N at K = tiles² (no K = 196), with the
// cross-section of N = 2000 (6.32 × 6.32 d, ~45 grains per d of height) at every N. Its K = 1 is the tiled scan's.
constexpr int kScanStacks[] = {4, 9, 25, 49, 100, 400};
constexpr std::int64_t kScanSteps = 200;  // timed, before --steps-scale
constexpr std::int64_t kScanWarmup = 20;
constexpr double kScanMinWork = 2e7;  // particle-steps per run, before --steps-scale

// The 10 x 10 tiling is dense200k itself (tile() renumbers with a fixed seed, so the file would be the same grains).
std::string scan_path(const std::string& work, int k, bool stacked = false) {
  if (stacked) return work + "/stacked" + std::to_string(k) + ".h5";
  return k == 10 ? work + "/dense200k.h5" : work + "/tiled" + std::to_string(k) + ".h5";
}

// A file tiled from `base` is current when its recipe version is and it is not older than `base`.
bool tiling_current(const std::string& path, const std::string& base) {
  return workload_current(path) && fs::last_write_time(path) >= fs::last_write_time(base);
}

dem::State dilute_gas(std::int64_t n, double cell) {
  dem::Scene sc = bench_scene(n, cell, cell);
  sc.phi_initial = 0.13;
  sc.seed = 1;
  dem::State s = dem::make_initial_state(sc);
  for (auto& v : s.vel) v = Vec3{0, 0, -5.0};
  s.omega.assign(s.pos.size(), Vec3{});
  return s;
}

std::string workload_path(const std::string& work, const std::string& name) { return work + "/" + name + ".h5"; }

// ---------------------------------------------------------------------------------------------------------
// LAMMPS input: a data file (atom_style sphere; type 1 grains, type 2 bed) and one input script.
void write_lammps_data(const std::string& path, const dem::State& s, const std::string& title) {
  std::ofstream o(path);
  double zmin = INFINITY, zmax = -INFINITY;
  for (const auto& p : s.pos) zmin = std::min(zmin, p.z), zmax = std::max(zmax, p.z);
  for (const auto& p : s.bed) zmin = std::min(zmin, p.z), zmax = std::max(zmax, p.z);
  char buf[512];
  o << "LAMMPS data file: " << title << "\n\n";
  o << s.pos.size() + s.bed.size() << " atoms\n2 atom types\n\n";
  std::snprintf(buf, sizeof buf, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n%.17g %.17g zlo zhi\n\n", s.box.lx, s.box.ly,
                zmin - 1.0, zmax + 1.0);
  o << buf;
  // density 6/π gives mass 1 for diameter 1 (LAMMPS: mass = density·π d³/6; I = m d²/10).
  const double rho = 6.0 / M_PI;
  o << "Atoms # sphere\n\n";
  std::size_t id = 1;
  for (const auto& p : s.pos) {
    std::snprintf(buf, sizeof buf, "%zu 1 1 %.17g %.17g %.17g %.17g\n", id++, rho, p.x, p.y, p.z);
    o << buf;
  }
  for (const auto& p : s.bed) {
    std::snprintf(buf, sizeof buf, "%zu 2 1 %.17g %.17g %.17g %.17g\n", id++, rho, p.x, p.y, p.z);
    o << buf;
  }
  o << "\nVelocities\n\n";
  id = 1;
  for (std::size_t i = 0; i < s.pos.size(); ++i) {
    const Vec3 v = s.vel[i], w = i < s.omega.size() ? s.omega[i] : Vec3{};
    std::snprintf(buf, sizeof buf, "%zu %.17g %.17g %.17g %.17g %.17g %.17g\n", id++, v.x, v.y, v.z, w.x, w.y, w.z);
    o << buf;
  }
  for (std::size_t b = 0; b < s.bed.size(); ++b) o << id++ << " 0 0 0 0 0 0\n";
  if (!o) throw std::runtime_error("cannot write " + path);
}

// The frictional input runs gran/hooke/history + nve/sphere. The frictionless one (relax20k, μ = 0) runs LAMMPS's
// cheapest equivalent, gran/hooke (no shear history) + nve (no spin), as our frictionless variant carries no
// history or spin either: with xmu = 0 both pair styles give the same forces (the tangential force is capped at
// 0), and a review's runs of relax20k gave the same KE with both at step 300, the cheap one 1.4-1.6x faster.
void write_lammps_input(const std::string& path, bool frictionless) {
  const dem::Scene sc = bench_scene(1, 20, 20);
  const auto cp = sc.contact_params();
  std::ofstream o(path);
  char buf[256];
  o << "# Silbert et al. model in LAMMPS (written by bench_settle). Variables: data, steps, newton, tmax, xmu.\n"
       "units lj\natom_style sphere\ndimension 3\nboundary p p m\nnewton ${newton}\ncomm_modify vel yes\n"
       "read_data ${data}\n"
       "group grains type 1\ngroup bed type 2\n"
       "neighbor 0.1 bin\nneigh_modify delay 0 every 1 check yes exclude type 2 2\n";
  // pair_style gran/hooke/history Kn Kt gamma_n gamma_t xmu dampflag;  F_n = k_n δ − m_eff γ_n v_n,
  // F_t = −(k_t Δs_t + m_eff γ_t v_t) capped at μ|F_n|; m_eff = m_i m_j/(m_i+m_j), = m against a frozen sphere.
  std::snprintf(buf, sizeof buf, "pair_style %s %.17g %.17g %.17g %.17g ${xmu} 1\n",
                frictionless ? "gran/hooke" : "gran/hooke/history", cp.kn, cp.kt, cp.gamma_n, cp.gamma_t);
  o << buf << "pair_coeff * *\n";
  std::snprintf(buf, sizeof buf, "timestep %.17g\n", kDt);
  o << buf << "fix frz bed freeze\nfix integ grains " << (frictionless ? "nve" : "nve/sphere")
    << "\nfix grav grains gravity 1.0 vector 0 0 -1\n"
       "compute tke grains ke\ncompute rke grains erotate/sphere\n"
       "thermo_style custom step atoms c_tke c_rke\nthermo_modify norm no\nthermo ${steps}\n"
       "timer timeout ${tmax} every 10\nrun ${steps}\n";
  if (!o) throw std::runtime_error("cannot write " + path);
}

void prepare(const std::string& work, int threads) {
  fs::create_directories(work + "/lammps");
  write_lammps_input(work + "/lammps/in.bench", false);
  write_lammps_input(work + "/lammps/in.bench_mu0", true);
  const auto all = specs();
  auto ensure = [&](const Spec& sp) {
    const std::string path = workload_path(work, sp.name);
    // dense200k is tiled from dense2k (made before it, below): made again whenever dense2k is newer.
    const bool current =
        sp.name == "dense200k" ? tiling_current(path, workload_path(work, "dense2k")) : workload_current(path);
    if (!current) {
      Workload w;
      w.notes["recipe"] = sp.what;
      w.mu = sp.mu;
      if (sp.name == "dilute20k") {
        w.state = dilute_gas(sp.n, sp.cell);
      } else if (sp.name == "dense200k") {
        const std::string base = workload_path(work, "dense2k");
        if (!workload_current(base)) throw std::runtime_error("dense2k must be prepared before dense200k");
        w.state = tile(load_workload(base).state, 10);
      } else if (sp.name == "relax20k") {
        w.state = settle_pile(sp.n, sp.cell, threads, sp.mu, 0.15, 0.13);
      } else if (sp.name == "land20k") {
        w.state = settle_pile(sp.n, sp.cell, threads, sp.mu, 0, 0.13, sp.n);
      } else {
        w.state = settle_pile(sp.n, sp.cell, threads);
      }
      save_workload(path, w);
      std::fprintf(stderr, "bench: wrote %s (N = %lld, %zu bed spheres)\n", path.c_str(),
                   static_cast<long long>(w.state.n), w.state.bed.size());
    }
    const std::string data = work + "/lammps/" + sp.name + ".data";
    if (!fs::exists(data) || fs::last_write_time(data) < fs::last_write_time(path))
      write_lammps_data(data, load_workload(path).state, sp.what);
  };
  // dense2k before dense200k (tiled from it).
  for (const auto& name : {"dense2k", "dense20k", "dilute20k", "dense200k", "relax20k", "land20k"})
    for (const auto& sp : all)
      if (sp.name == name) ensure(sp);
  // The size scan's other piles, likewise.
  const std::string base = workload_path(work, "dense2k");
  for (int k : kScanTiles) {
    const std::string path = scan_path(work, k);
    if (k == 10 || tiling_current(path, base)) continue;
    Workload w;
    w.state = tile(load_workload(base).state, k);
    w.notes["recipe"] =
        "dense2k tiled " + std::to_string(k) + " x " + std::to_string(k) + ", grains renumbered at random";
    save_workload(path, w);
  }
  for (int k : kScanStacks) {
    const std::string path = scan_path(work, k, true);
    if (tiling_current(path, base)) continue;
    Workload w;
    w.state = stack(load_workload(base).state, k);
    w.notes["recipe"] = "dense2k stacked " + std::to_string(k) + " times in z, each copy on its own bed, 2 d apart, " +
                        "grains renumbered at random";
    save_workload(path, w);
  }
}

// ---------------------------------------------------------------------------------------------------------
// Child mode: time our simulator.
long max_rss_kb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

// With repeat > 1 the same steps are run that many times (rounded up to an odd count), each from the workload's start
// in a new simulation (the file read again, untimed, so that no second copy of the state adds to the peak RSS), and
// the run with the median rate is reported (short runs of small piles, timed without changing what they do).
// warmup steps run untimed first (the first lists are built and their memory touched outside the timed loop).
int run_ours(const std::string& file, int threads, std::int64_t steps, double max_wall, bool audit, double active_skin,
             double active_skin_max, double active_hot_steps, std::int64_t pipeline_min, int repeat,
             std::int64_t warmup) {
  omp_set_num_threads(threads);
  Workload w = load_workload(file);
  dem::Scene sc = bench_scene(w.state.n, w.state.box.lx, w.state.box.ly, w.mu);
  sc.energy_audit = audit;
  repeat = std::max(1, repeat) | 1;
  dem::SimOptions options;
  if (active_skin >= 0) options.active_skin = active_skin;
  if (active_skin_max >= 0) options.active_skin_max = active_skin_max;
  if (active_hot_steps >= 0) options.active_hot_steps = active_hot_steps;
  if (pipeline_min >= 0) options.pipeline_min = pipeline_min;
  std::vector<std::pair<double, std::string>> runs;  // rate, RESULT line
  for (int rep = 0; rep < repeat; ++rep) {
    if (rep > 0) w = load_workload(file);
    auto sim = dem::make_simulation(sc, std::move(w.state), options);
    for (std::int64_t k = 0; k < warmup; ++k) sim->step();
    const auto t_before = sim->timing();
    const auto builds0 = sim->neighbors().builds;
    const auto t0 = std::chrono::steady_clock::now();
    // Stops early (and reports the steps done) past max_wall seconds: on an oversubscribed machine a
    // spinning OpenMP team can run 100× slower, and the benchmark must still finish.
    std::int64_t done = 0;
    double wall = 0;
    for (; done < steps; ++done) {
      sim->step();
      if ((done & 7) == 7) {
        wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (wall > max_wall) {
          ++done;
          break;
        }
      }
    }
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto t = sim->timing();
    const double n = static_cast<double>(sim->state().n), pss = n * static_cast<double>(done) / wall;
    char line[1024];
    std::snprintf(
        line, sizeof line,
        "RESULT wall=%.6f pss=%.6g nbr=%.6f frc=%.6f int=%.6f rebuilds=%lld contacts=%lld pairs=%zu "
        "ke=%.6g rss_kb=%ld threads=%d steps=%lld audit=%d active_builds=%lld pipelined=%lld active_skin=%.4g",
        wall, pss, t.neighbor - t_before.neighbor, t.forces - t_before.forces, t.integration - t_before.integration,
        static_cast<long long>(sim->neighbors().builds - builds0), static_cast<long long>(sim->contact_count()),
        sim->neighbors().size(), sim->kinetic_energy(), max_rss_kb(), omp_get_max_threads(),
        static_cast<long long>(done), audit ? 1 : 0, static_cast<long long>(t.active_builds - t_before.active_builds),
        static_cast<long long>(t.pipelined_steps - t_before.pipelined_steps), t.active_skin);
    runs.emplace_back(pss, line);
    if (done < steps) break;  // out of wall time: no more repeats
  }
  std::sort(runs.begin(), runs.end());
  std::printf("%s runs=%zu\n", runs[(runs.size() - 1) / 2].second.c_str(), runs.size());
  return 0;
}

// ---------------------------------------------------------------------------------------------------------
// Driver.
const char* const kCaveats =
    "\n## Reading these figures\n\n"
    "- Every (workload, program, width) runs in its own process, interleaved within each repetition, so all "
    "face the same load; still, on a shared 2-core machine the load (table above) moves single figures by up "
    "to 2x between repetitions. The 1-thread / 1-rank ratios are the robust numbers: in each repetition our "
    "1-thread runs and LAMMPS's 1-rank run are pinned to the same CPU (repetition r on the r-th CPU, cycling), "
    "since one vCPU of this virtual machine can run 25% slower than the other for minutes.\n"
    "- 2 threads / 2 ranks need both cores; with a load average above 2 they measure the contention, not the "
    "code. With libgomp's default (spinning) wait policy a nice'd 2-thread run loses a whole time slice at "
    "each of the ~6 barriers per step when another process holds a core (up to 100x slower); "
    "OMP_WAIT_POLICY=passive avoids that but pays a futex wake-up per loop even on a free machine (1.4-3x "
    "here); GOMP_SPINCOUNT=1000, the \"spin\" runs, is close to the better of the two either way.\n"
    "- Runs stop early after --max-wall seconds (default 20; LAMMPS: `timer timeout`) and are rated on the "
    "steps done; the KE comparison is printed only for runs that completed.\n"
    "- The last column of the split table compares the mean KE per grain after the run: the two programs "
    "integrate the same model (agreement to ~5 digits after 10^2-10^4 steps).\n";

struct ChildResult {
  int rc = -1;
  std::string out;
  long rss_kb = 0;  // largest process of the child tree
};

// `cpu` >= 0: the child (and what it starts) runs on that CPU only. Its output goes to `log`.
pid_t start_child(const std::vector<std::string>& argv, const std::string& log,
                  const std::vector<std::pair<std::string, std::string>>& env, int cpu) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      if (sched_setaffinity(0, sizeof set, &set) != 0) std::perror("sched_setaffinity");
    }
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execvp(a[0], a.data());
    std::perror("execvp");
    _exit(127);
  }
  return pid;
}

ChildResult finish_child(pid_t pid, const std::string& log) {
  ChildResult r;
  int status = 0;
  rusage ru{};
  if (pid < 0 || wait4(pid, &status, 0, &ru) != pid) return r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.rss_kb = ru.ru_maxrss;
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.out = ss.str();
  return r;
}

ChildResult run_child(const std::vector<std::string>& argv, const std::string& log,
                      const std::vector<std::pair<std::string, std::string>>& env = {}, int cpu = -1) {
  return finish_child(start_child(argv, log, env, cpu), log);
}

std::map<std::string, double> parse_kv(const std::string& out) {
  std::map<std::string, double> m;
  const auto p = out.find("RESULT ");
  if (p == std::string::npos) return m;
  std::istringstream in(out.substr(p + 7, out.find('\n', p) - p - 7));
  std::string tok;
  while (in >> tok) {
    const auto e = tok.find('=');
    if (e != std::string::npos) m[tok.substr(0, e)] = std::atof(tok.c_str() + e + 1);
  }
  return m;
}

// "Loop time of T on P procs for S steps with A atoms" and the section table (avg column).
std::map<std::string, double> parse_lammps(const std::string& out) {
  std::map<std::string, double> m;
  const auto p = out.find("Loop time of ");
  if (p == std::string::npos) return m;
  double t = 0;
  int procs = 0;
  long steps = 0, atoms = 0;
  if (std::sscanf(out.c_str() + p, "Loop time of %lf on %d procs for %ld steps with %ld atoms", &t, &procs, &steps,
                  &atoms) == 4) {
    m["wall"] = t;
    m["procs"] = procs;
    m["steps"] = static_cast<double>(steps);
    m["atoms"] = static_cast<double>(atoms);
  }
  for (const char* sec : {"Pair", "Neigh", "Comm", "Output", "Modify", "Other"}) {
    const std::string key = std::string("\n") + sec;
    const auto q = out.find(key, p);
    if (q == std::string::npos) continue;
    // "Name | min | avg | max | %varavg | %total" (Other has only avg): the third field.
    const std::string line = out.substr(q + 1, out.find('\n', q + 1) - q - 1);
    std::vector<std::string> f;
    std::size_t a = 0, e;
    while ((e = line.find('|', a)) != std::string::npos) f.push_back(line.substr(a, e - a)), a = e + 1;
    f.push_back(line.substr(a));
    if (f.size() >= 3) m[sec] = std::atof(f[2].c_str());
  }
  const auto q = out.find("Per MPI rank memory allocation");
  if (q != std::string::npos) {
    double a = 0, b = 0, c = 0;
    if (std::sscanf(out.c_str() + q, "Per MPI rank memory allocation (min/avg/max) = %lf | %lf | %lf", &a, &b, &c) == 3)
      m["mem_mb"] = c;
  }
  // Last thermo line before the loop summary: step atoms KE_trans KE_rot (totals over grains).
  {
    const auto ls = out.rfind('\n', p > 0 ? p - 1 : 0);
    const auto ls2 = ls == std::string::npos ? std::string::npos : out.rfind('\n', ls - 1);
    if (ls2 != std::string::npos) {
      long st = 0, at = 0;
      double tk = 0, rk = 0;
      if (std::sscanf(out.c_str() + ls2 + 1, "%ld %ld %lf %lf", &st, &at, &tk, &rk) == 4 && st == steps)
        m["ke_total"] = tk + rk;
    }
  }
  const auto nb = out.find("Neighbor list builds = ");
  if (nb != std::string::npos) m["rebuilds"] = std::atof(out.c_str() + nb + 23);
  return m;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string sh(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

struct Row {
  Spec spec;
  std::map<std::string, std::vector<double>> ours1, ours2, ours2s;  // key -> samples (2s: GOMP_SPINCOUNT=1000)
  std::map<std::string, std::vector<double>> ours1n, ours2n;        // the same without the energy audit
  // dense20k only: two 1-thread runs without the audit at once, one on each of the first two CPUs; "pss" is their
  // sum, the most two independent threads get from this machine at that moment (the 1 -> 2 goal's ceiling).
  std::map<std::string, std::vector<double>> pair1n;
  std::map<std::string, std::vector<double>> lmp1, lmp2;
  long rss_ours1 = 0, rss_ours2 = 0, rss_ours2s = 0, rss_ours1n = 0, rss_ours2n = 0, rss_lmp1 = 0, rss_lmp2 = 0;
  std::string load_before, load_after;
  std::int64_t steps = 0;
};

int driver(const std::string& self, const std::string& work, int reps, const std::string& results,
           const std::string& only, bool lammps, double steps_scale, const std::string& newton,
           const std::string& command_line, const std::string& source, double max_wall) {
  const std::string uptime_start = sh("uptime");
  prepare(work, 2);
  const std::string lmp = sh("command -v lmp");
  const std::string mpirun = sh("command -v mpirun");
  std::vector<int> cpus;  // the CPUs this process may use; repetition r pins its 1-thread runs to cpus[r mod size]
  {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0)
      for (int c = 0; c < CPU_SETSIZE; ++c)
        if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  auto cpu_of = [&cpus](int rep) { return cpus.empty() ? -1 : cpus[static_cast<std::size_t>(rep) % cpus.size()]; };
  if (lammps && (lmp.empty() || mpirun.empty())) {
    std::fprintf(stderr, "bench: lmp or mpirun not found (apt-get install lammps), or pass --no-lammps\n");
    return 2;
  }
  std::vector<Row> rows;
  for (const auto& sp : specs()) {
    if (!only.empty() && only.find(sp.name) == std::string::npos) continue;
    Row row;
    row.spec = sp;
    row.steps = std::max<std::int64_t>(10, static_cast<std::int64_t>(std::llround(sp.steps * steps_scale)));
    row.load_before = sh("cat /proc/loadavg");
    const std::string file = workload_path(work, sp.name);
    const std::string data = work + "/lammps/" + sp.name + ".data";
    const double n = static_cast<double>(sp.n);
    for (int rep = 0; rep < reps; ++rep) {
      // The 1-thread and 1-rank runs of a repetition share one CPU (cpu_of), so that their ratio compares the
      // programs and not the CPUs: on this virtual machine one vCPU can run 25% slower than the other for minutes.
      // 1 thread, the same without the energy audit, 2 threads, the same without the audit, 2 threads with
      // GOMP_SPINCOUNT=1000 (what pipeline/run_one.sh sets for multi-threaded runs): each audit-off run next to its
      // audit-on one, so both see the same load.
      for (int variant : {1, 4, 2, 5, 3}) {
        const int t = variant == 1 || variant == 4 ? 1 : 2;
        const bool spin = variant == 3, audit = variant <= 3;
        const std::string log = work + "/logs/" + sp.name + "_ours" + std::to_string(t) + (spin ? "s" : "") +
                                (audit ? "" : "n") + "_" + std::to_string(rep) + ".log";
        std::vector<std::pair<std::string, std::string>> env;
        if (spin) env.emplace_back("GOMP_SPINCOUNT", "1000");
        std::vector<std::string> args = {self,
                                         "--run",
                                         file,
                                         "--threads",
                                         std::to_string(t),
                                         "--steps",
                                         std::to_string(row.steps),
                                         "--max-wall",
                                         std::to_string(max_wall)};
        if (!audit) args.push_back("--no-audit");
        auto r = run_child(args, log, env, t == 1 ? cpu_of(rep) : -1);
        auto kv = parse_kv(r.out);
        if (r.rc != 0 || kv.empty()) {
          std::fprintf(stderr, "bench: our run failed (rc %d), see %s\n", r.rc, log.c_str());
          return 1;
        }
        auto& dst = variant == 1   ? row.ours1
                    : variant == 2 ? row.ours2
                    : variant == 3 ? row.ours2s
                    : variant == 4 ? row.ours1n
                                   : row.ours2n;
        for (const auto& [k, v] : kv) dst[k].push_back(v);
        long& rss = variant == 1   ? row.rss_ours1
                    : variant == 2 ? row.rss_ours2
                    : variant == 3 ? row.rss_ours2s
                    : variant == 4 ? row.rss_ours1n
                                   : row.rss_ours2n;
        rss = std::max(rss, r.rss_kb);
        std::fprintf(stderr, "bench: %-10s ours   %d thread%s%s rep %d: %.3e particle-steps/s\n", sp.name.c_str(), t,
                     t == 1 ? " " : "s",
                     spin    ? " (spin 1e3)"
                     : audit ? "          "
                             : " no audit ",
                     rep + 1, kv["pss"]);
      }
      if (sp.name == "dense20k" && cpus.size() >= 2) {
        // The machine's ceiling for the 1 -> 2 goal: two independent 1-thread runs at once (no shared data, no
        // barriers), one pinned to each CPU. Their summed rate over one run's alone says what the two CPUs give
        // together now (memory bandwidth, a host taking time from a vCPU), so the 2-thread ratio can be read against
        // it.
        std::vector<std::string> args = {self,
                                         "--run",
                                         file,
                                         "--threads",
                                         "1",
                                         "--steps",
                                         std::to_string(row.steps),
                                         "--max-wall",
                                         std::to_string(max_wall),
                                         "--no-audit"};
        pid_t pid[2];
        std::string log[2];
        for (int c = 0; c < 2; ++c) {
          log[c] = work + "/logs/" + sp.name + "_pair" + std::to_string(c) + "_" + std::to_string(rep) + ".log";
          pid[c] = start_child(args, log[c], {}, cpus[static_cast<std::size_t>(c)]);
        }
        double sum = 0;
        bool ok = true;
        for (int c = 0; c < 2; ++c) {
          const auto r = finish_child(pid[c], log[c]);
          auto kv = parse_kv(r.out);
          if (r.rc != 0 || !kv.count("pss")) {
            std::fprintf(stderr, "bench: our run failed (rc %d), see %s\n", r.rc, log[c].c_str());
            ok = false;
          }
          sum += kv["pss"];
        }
        if (!ok) return 1;
        row.pair1n["pss"].push_back(sum);
        std::fprintf(stderr, "bench: %-10s ours   2 x 1 thread at once, no audit rep %d: %.3e particle-steps/s\n",
                     sp.name.c_str(), rep + 1, sum);
      }
      if (!lammps) continue;
      for (int p : {1, 2}) {
        const std::string log =
            work + "/logs/" + sp.name + "_lammps" + std::to_string(p) + "_" + std::to_string(rep) + ".log";
        auto r = run_child({mpirun,
                            "--allow-run-as-root",
                            "--bind-to",
                            "none",
                            "-np",
                            std::to_string(p),
                            lmp,
                            "-in",
                            work + (sp.mu == 0 ? "/lammps/in.bench_mu0" : "/lammps/in.bench"),
                            "-var",
                            "data",
                            data,
                            "-var",
                            "steps",
                            std::to_string(row.steps),
                            "-var",
                            "newton",
                            newton,
                            "-var",
                            "tmax",
                            std::to_string(static_cast<int>(max_wall)),
                            "-var",
                            "xmu",
                            fmt("%.17g", sp.mu),
                            "-log",
                            "none",
                            "-echo",
                            "none"},
                           log, {}, p == 1 ? cpu_of(rep) : -1);
        auto kv = parse_lammps(r.out);
        if (r.rc != 0 || !kv.count("wall")) {
          std::fprintf(stderr, "bench: LAMMPS failed (rc %d), see %s\n", r.rc, log.c_str());
          return 1;
        }
        kv["pss"] = n * kv["steps"] / kv["wall"];  // steps actually done (timer timeout)
        auto& dst = p == 1 ? row.lmp1 : row.lmp2;
        for (const auto& [k, v] : kv) dst[k].push_back(v);
        (p == 1 ? row.rss_lmp1 : row.rss_lmp2) = std::max(p == 1 ? row.rss_lmp1 : row.rss_lmp2, r.rss_kb);
        std::fprintf(stderr, "bench: %-10s LAMMPS %d rank%s              rep %d: %.3e particle-steps/s\n",
                     sp.name.c_str(), p, p == 1 ? " " : "s", rep + 1, kv["pss"]);
      }
    }
    row.load_after = sh("cat /proc/loadavg");
    rows.push_back(std::move(row));
  }

  // The size scan: 1 thread without the audit (what the figure profiles run), every size in each repetition, on that
  // repetition's CPU, so that the ratios within a repetition compare sizes on one CPU.
  struct ScanRow {
    int tiles = 0;         // K of K × K tiles, or K copies when stacked
    bool stacked = false;  // kScanStacks (a fixed cross-section) instead of kScanTiles
    std::int64_t n = 0, steps = 0;
    int repeat = 1;
    std::vector<double> pss;
    long rss_kb = 0;
  };
  std::vector<ScanRow> scan;
  if (only.empty() || only.find("scan") != std::string::npos) {
    auto add = [&](int k, bool stacked) {
      ScanRow sr;
      sr.tiles = k;
      sr.stacked = stacked;
      sr.n = stacked ? 2000LL * k : 2000LL * k * k;
      sr.steps = std::max<std::int64_t>(20, std::llround(static_cast<double>(kScanSteps) * steps_scale));
      sr.repeat =
          static_cast<int>(std::max(1.0, std::ceil(kScanMinWork * steps_scale /
                                                   (static_cast<double>(sr.n) * static_cast<double>(sr.steps))))) |
          1;  // odd, as the child makes it: a true median
      scan.push_back(sr);
    };
    for (int k : kScanTiles) add(k, false);
    for (int k : kScanStacks) add(k, true);
    // In order of N, the tiled pile before the stacked one at the same N, so that the two shapes of one N run back
    // to back on one CPU (their ratio is the comparison of interest) and each scan's sizes stay in order of N.
    std::stable_sort(scan.begin(), scan.end(), [](const ScanRow& a, const ScanRow& b) { return a.n < b.n; });
    // Odd repetitions go from the largest size down, so that a drift of the machine's speed during a repetition
    // (~1 min) tilts the ratios one way in one repetition and the other way in the next.
    // At least 5 repetitions: single ~1 s runs here swing by ±15%, and the ratios of interest are ~10%.
    const int scan_reps = std::max(reps, 5);
    for (int rep = 0; rep < scan_reps; ++rep)
      for (std::size_t q = 0; q < scan.size(); ++q) {
        ScanRow& sr = scan[rep % 2 == 0 ? q : scan.size() - 1 - q];
        const std::string log = work + "/logs/scan_" + (sr.stacked ? "stacked" : "tiled") + std::to_string(sr.tiles) +
                                "_" + std::to_string(rep) + ".log";
        auto r = run_child({self, "--run", scan_path(work, sr.tiles, sr.stacked), "--threads", "1", "--steps",
                            std::to_string(sr.steps), "--repeat", std::to_string(sr.repeat), "--warmup",
                            std::to_string(kScanWarmup), "--max-wall", std::to_string(max_wall), "--no-audit"},
                           log, {}, cpu_of(rep));
        auto kv = parse_kv(r.out);
        if (r.rc != 0 || !kv.count("pss")) {
          std::fprintf(stderr, "bench: our run failed (rc %d), see %s\n", r.rc, log.c_str());
          return 1;
        }
        sr.pss.push_back(kv["pss"]);
        sr.rss_kb = std::max(sr.rss_kb, r.rss_kb);
        std::fprintf(stderr, "bench: scan %s N=%-7lld ours   1 thread  no audit  rep %d: %.3e particle-steps/s\n",
                     sr.stacked ? "stacked" : "tiled  ", static_cast<long long>(sr.n), rep + 1, kv["pss"]);
      }
  }

  // ---- report
  auto med = [](const std::map<std::string, std::vector<double>>& m, const std::string& k) {
    auto it = m.find(k);
    return it == m.end() ? NAN : median(it->second);
  };
  std::ostringstream t;
  t << "| workload | N | steps/rep | ours 1 thr | ours 2 thr | ours 2 thr spin | LAMMPS 1 rank | LAMMPS 2 ranks | "
       "ours/LAMMPS 1 | ours/LAMMPS 2 | ours spin/LAMMPS 2 | ours 1->2 | ours 1->2 spin | LAMMPS 1->2 |\n"
       "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    const double o1 = med(r.ours1, "pss"), o2 = med(r.ours2, "pss"), o2s = med(r.ours2s, "pss"),
                 l1 = med(r.lmp1, "pss"), l2 = med(r.lmp2, "pss");
    t << "| " << r.spec.name << " | " << r.spec.n << " | " << r.steps << " | " << fmt("%.3e", o1) << " | "
      << fmt("%.3e", o2) << " | " << fmt("%.3e", o2s) << " | " << fmt("%.3e", l1) << " | " << fmt("%.3e", l2) << " | "
      << fmt("%.2f", o1 / l1) << " | " << fmt("%.2f", o2 / l2) << " | " << fmt("%.2f", o2s / l2) << " | "
      << fmt("%.2f", o2 / o1) << " | " << fmt("%.2f", o2s / o1) << " | " << fmt("%.2f", l2 / l1) << " |\n";
  }
  t << "\nParticle-steps per second (grains × steps / wall time of the stepping loop; bed spheres not counted), "
       "medians of "
    << reps
    << " repetitions. \"spin\": the same binary run with GOMP_SPINCOUNT=1000 (threads spin 1000 times at "
       "a barrier, then sleep, instead of libgomp's 3e5; what the pipeline sets for multi-threaded runs; matters "
       "when the cores are shared). \"ours\" computes the energy audit; the "
       "table below has our runs without it.\n\n";
  // LAMMPS computes no energy audit: our runs with run.energy_audit = false are the like-for-like comparison.
  t << "| workload | ours 1 thr, audit on | audit off | off/on | LAMMPS 1 rank | ours off/LAMMPS 1 | ours 2 thr, "
       "audit on | audit off | off/on | LAMMPS 2 ranks | ours off/LAMMPS 2 | ours off 1->2 |\n"
       "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    const double o1 = med(r.ours1, "pss"), n1 = med(r.ours1n, "pss"), o2 = med(r.ours2, "pss"),
                 n2 = med(r.ours2n, "pss"), l1 = med(r.lmp1, "pss"), l2 = med(r.lmp2, "pss");
    t << "| " << r.spec.name << " | " << fmt("%.3e", o1) << " | " << fmt("%.3e", n1) << " | " << fmt("%.3f", n1 / o1)
      << " | " << fmt("%.3e", l1) << " | " << fmt("%.2f", n1 / l1) << " | " << fmt("%.3e", o2) << " | "
      << fmt("%.3e", n2) << " | " << fmt("%.3f", n2 / o2) << " | " << fmt("%.3e", l2) << " | " << fmt("%.2f", n2 / l2)
      << " | " << fmt("%.2f", n2 / n1) << " |\n";
  }
  t << "\nThe same units and medians; \"audit off\": `--run ... --no-audit` (scene key run.energy_audit = false: "
       "no dissipation, elastic energy or residual is computed; the trajectory is bitwise the same).\n\n";
  t << "| workload | ours 1 thr: neighbour / forces / integration (s per 1000 steps) | ours 1 thr audit off: same | "
       "ours 2 thr: same | ours 2 thr spin: same | "
       "ours rebuilds | contacts | LAMMPS 1 rank: Pair / Neigh / Comm / Modify+Other (s per 1000 steps) | "
       "LAMMPS rebuilds | KE/grain at the end, ours / LAMMPS |\n|---|---|---|---|---|---:|---:|---|---:|---|\n";
  for (const auto& r : rows) {
    const double k1 = 1000.0 / static_cast<double>(r.steps);
    auto split = [&](const std::map<std::string, std::vector<double>>& m) {
      return fmt("%.3f", med(m, "nbr") * k1) + " / " + fmt("%.3f", med(m, "frc") * k1) + " / " +
             fmt("%.3f", med(m, "int") * k1);
    };
    t << "| " << r.spec.name << " | " << split(r.ours1) << " | " << split(r.ours1n) << " | " << split(r.ours2) << " | "
      << split(r.ours2s) << " | " << fmt("%.0f", med(r.ours1, "rebuilds")) << " | "
      << fmt("%.0f", med(r.ours1, "contacts")) << " | " << fmt("%.3f", med(r.lmp1, "Pair") * k1) << " / "
      << fmt("%.3f", med(r.lmp1, "Neigh") * k1) << " / " << fmt("%.3f", med(r.lmp1, "Comm") * k1) << " / "
      << fmt("%.3f", (med(r.lmp1, "Modify") + med(r.lmp1, "Other") + med(r.lmp1, "Output")) * k1) << " | "
      << fmt("%.0f", med(r.lmp1, "rebuilds")) << " | " << fmt("%.4e", med(r.ours1, "ke")) << " / "
      << fmt("%.4e", med(r.lmp1, "ke_total") / static_cast<double>(r.spec.n)) << " |\n";
  }
  t << "\n| workload | peak RSS ours 1 thr | ours 2 thr | ours 1 thr, audit off | LAMMPS 1 rank | LAMMPS 2 ranks "
       "(largest rank) | LAMMPS own estimate, 1 rank |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows)
    t << "| " << r.spec.name << " | " << fmt("%.1f MiB", r.rss_ours1 / 1024.0) << " | "
      << fmt("%.1f MiB", r.rss_ours2 / 1024.0) << " | " << fmt("%.1f MiB", r.rss_ours1n / 1024.0) << " | "
      << fmt("%.1f MiB", r.rss_lmp1 / 1024.0) << " | " << fmt("%.1f MiB", r.rss_lmp2 / 1024.0) << " | "
      << fmt("%.1f MB", med(r.lmp1, "mem_mb")) << " |\n";
  t << "\n| workload | load average before | after |\n|---|---|---|\n";
  for (const auto& r : rows) t << "| " << r.spec.name << " | " << r.load_before << " | " << r.load_after << " |\n";
  // Ratio of scan size a to scan size b: the median over repetitions of the ratio within each repetition (both runs
  // on that repetition's CPU).
  auto scan_ratio = [&scan](std::size_t a, std::size_t b) {
    std::vector<double> q;
    for (std::size_t r = 0; r < std::min(scan[a].pss.size(), scan[b].pss.size()); ++r)
      q.push_back(scan[a].pss[r] / scan[b].pss[r]);
    return median(q);
  };
  // The two scans as lists of indices into `scan`, each from N = 2000 (the tiled scan's K = 1, shared), and in
  // each the first size on the larger sizes' code path, pipelined (N = 18000).
  std::vector<std::size_t> tiled_ix, stacked_ix;
  for (std::size_t k = 0; k < scan.size(); ++k) (scan[k].stacked ? stacked_ix : tiled_ix).push_back(k);
  if (!tiled_ix.empty() && !stacked_ix.empty()) stacked_ix.insert(stacked_ix.begin(), tiled_ix.front());
  auto first_pipelined = [&](const std::vector<std::size_t>& ix) {
    std::size_t q = 0;
    while (q + 1 < ix.size() && scan[ix[q]].n < dem::SimOptions{}.pipeline_min) ++q;
    return q;
  };
  auto scan_table = [&](const std::vector<std::size_t>& ix, const std::string& title, const std::string& col) {
    if (ix.empty()) return;
    const std::size_t q18 = first_pipelined(ix);
    t << "\n### " << title << "\n\n| " << col
      << " | N | timed steps x runs per repetition | particle-steps/s (median) | per repetition | vs N = 2000 | "
         "vs N = "
      << scan[ix[q18]].n << " | peak RSS | RSS per grain |\n|---:|---:|---:|---:|---|---:|---:|---:|---:|\n";
    for (std::size_t q = 0; q < ix.size(); ++q) {
      const ScanRow& sr = scan[ix[q]];
      std::string each;
      for (std::size_t r = 0; r < sr.pss.size(); ++r) each += (r ? ", " : "") + fmt("%.3e", sr.pss[r]);
      const std::string shape = sr.stacked                ? std::to_string(sr.tiles) + " copies"
                                : scan[ix.back()].stacked ? "1 (the tiled scan's)"
                                                          : std::to_string(sr.tiles) + " x " + std::to_string(sr.tiles);
      t << "| " << shape << " | " << sr.n << " | " << sr.steps << " x " << sr.repeat << " | "
        << fmt("%.3e", median(sr.pss)) << " | " << each << " | " << fmt("%.2f", scan_ratio(ix[q], ix[0])) << " | "
        << fmt("%.2f", scan_ratio(ix[q], ix[q18])) << " | " << fmt("%.1f MiB", sr.rss_kb / 1024.0) << " | "
        << fmt("%.0f B", sr.rss_kb * 1024.0 / static_cast<double>(sr.n)) << " |\n";
    }
  };
  if (!scan.empty()) {
    scan_table(tiled_ix, "Size scan: the dense2k pile tiled K x K, 1 thread, audit off", "tiles");
    t << "\nEvery tile is a periodic copy of the same N = 2000 pile (44 d high) and every size runs the same steps "
         "from the same start, so the work per grain is the same at every N. The code path is settle's at each "
         "size: grains are re-sorted from N = 4096 and the step is pipelined from N = 8192 (`SimOptions::sort_min`, "
         "`pipeline_min`), so N = 18000 is the smallest size on the larger sizes' path. A repetition's figure is the "
         "median of its runs (`--repeat`); the ratios are medians over the repetitions of ratios within one "
         "repetition (both sizes on the same CPU). Peak RSS includes the process's fixed ~16 MiB.\n";
    scan_table(stacked_ix, "The same pile stacked K times in z: N grows at a fixed cross-section (6.32 x 6.32 d)",
               "stack");
    if (!stacked_ix.empty())
      t << "\nEach copy rests on its own copy of the bed, 2 d above the copy below, so no pair crosses between "
           "copies; the same steps, runs and ratios as the tiled scan, in the same repetitions (its N = 2000 row is "
           "the tiled scan's), each stacked pile run right after the tiled one of the same N. In the pipelined step "
           "(integrator.cpp) a grain is drifted when the first pair that reads it is computed and kicked when its "
           "last pair is; between the two the step works through a stage of 1024 grains and the partners one "
           "diameter up in the grains' z-major storage order, about one layer of the pile: ~45 grains per d of "
           "height here at every N, ~45 K^2 in the tiled scan.\n";
  }

  // Goals of issue 6.
  std::ostringstream g;
  for (const auto& r : rows) {
    if (r.spec.name == "dense20k") {
      const double o1 = med(r.ours1, "pss"), o2 = med(r.ours2, "pss"), l1 = med(r.lmp1, "pss");
      const double n1 = med(r.ours1n, "pss");
      g << "- dense stage, ours 1 thread / LAMMPS 1 rank = " << fmt("%.2f", n1 / l1)
        << " without the energy audit (like-for-like: LAMMPS computes none), " << fmt("%.2f", o1 / l1)
        << " with it (goal >= 3): " << (n1 / l1 >= 3 ? "met" : "NOT met") << " without, "
        << (o1 / l1 >= 3 ? "met" : "NOT met") << " with; per repetition (both on the same CPU) without the audit:";
      const auto& on = r.ours1n.at("pss");
      const auto& lm = r.lmp1.count("pss") ? r.lmp1.at("pss") : std::vector<double>{};
      for (std::size_t k = 0; k < std::min(on.size(), lm.size()); ++k)
        g << (k ? ", " : " ") << fmt("%.2f", on[k] / lm[k]) << " (CPU " << cpu_of(static_cast<int>(k)) << ")";
      g << "\n";
      const double o2s = med(r.ours2s, "pss"), n2 = med(r.ours2n, "pss");
      g << "- dense stage, ours 1 -> 2 threads = " << fmt("%.2f", o2 / o1) << " x default, " << fmt("%.2f", o2s / o1)
        << " x with GOMP_SPINCOUNT=1000, " << fmt("%.2f", n2 / n1)
        << " x without the energy audit (goal >= 1.8): " << (n2 / n1 >= 1.8 ? "met" : "NOT met")
        << " without the audit (the variant the figure profiles run), " << (o2 / o1 >= 1.8 ? "met" : "NOT met")
        << " with it; per repetition without the audit (2 threads against that repetition's 1 thread):";
      {
        // Single repetitions of a 2-thread run swing by up to ±30% on a shared 2-core machine: the spread says how
        // far the median ratio can be trusted.
        const auto& one = r.ours1n.count("pss") ? r.ours1n.at("pss") : std::vector<double>{};
        const auto& two = r.ours2n.count("pss") ? r.ours2n.at("pss") : std::vector<double>{};
        for (std::size_t k = 0; k < std::min(one.size(), two.size()); ++k)
          g << (k ? ", " : " ") << fmt("%.2f", two[k] / one[k]);
      }
      g << "\n";
      if (r.pair1n.count("pss")) {
        const auto& one = r.ours1n.count("pss") ? r.ours1n.at("pss") : std::vector<double>{};
        const auto& two = r.ours2n.count("pss") ? r.ours2n.at("pss") : std::vector<double>{};
        const auto& pair = r.pair1n.at("pss");
        const double c = med(r.pair1n, "pss");
        g << "- the machine's ceiling for that goal: two independent 1-thread runs at once, one per CPU, "
          << fmt("%.2f", c / n1) << " x one alone; ours 2 threads / that ceiling = " << fmt("%.2f", n2 / c)
          << " (without the audit); per repetition, ceiling and ours/ceiling:";
        for (std::size_t k = 0; k < std::min({one.size(), two.size(), pair.size()}); ++k)
          g << (k ? ", " : " ") << fmt("%.2f", pair[k] / one[k]) << " and " << fmt("%.2f", two[k] / pair[k]);
        g << "\n";
      }
      // The figure profiles run without the audit (pipeline/profiles/*.profile), so the paper run's rate is the
      // best of all variants.
      const double best = std::max({o1, o2, o2s, n1, n2});
      const double hours = 20000.0 * 5e6 / best / 3600.0;
      g << "- full paper run (N = 20000, 5e6 steps) at the best dense-stage rate ("
        << (best == o1    ? "1 thread"
            : best == o2  ? "2 threads"
            : best == o2s ? "2 threads, spin 1e3"
            : best == n1  ? "1 thread, audit off"
                          : "2 threads, audit off")
        << "): " << fmt("%.2f", hours) << " h (goal < 1 h): " << (hours < 1 ? "met" : "NOT met") << "\n";
    }
  }
  // Linear in N, with and without the audit (the figure profiles run without it), and LAMMPS's for reference.
  using Samples = std::map<std::string, std::vector<double>>;
  const std::pair<const char*, Samples Row::*> series[] = {
      {"ours, audit on", &Row::ours1}, {"ours, audit off", &Row::ours1n}, {"LAMMPS 1 rank", &Row::lmp1}};
  for (const auto& [which, member] : series) {
    double c2 = NAN, c20 = NAN, c200 = NAN;
    for (const auto& r : rows) {
      const Samples& m = r.*member;
      if (r.spec.name == "dense2k") c2 = med(m, "pss");
      if (r.spec.name == "dense20k") c20 = med(m, "pss");
      if (r.spec.name == "dense200k") c200 = med(m, "pss");
    }
    if (std::isfinite(c2) && std::isfinite(c200))
      g << "- linear in N (1 thread, particle-steps/s should not depend on N), " << which << ": N=2000 "
        << fmt("%.3e", c2) << ", N=20000 " << fmt("%.3e", c20) << ", N=200000 " << fmt("%.3e", c200)
        << "; 200000 vs 2000: " << fmt("%.2f", c200 / c2) << "\n";
  }
  auto scan_goal = [&](const std::vector<std::size_t>& ix, const std::string& what) {
    if (ix.size() < 2) return;
    const std::size_t q18 = first_pipelined(ix);
    g << "- linear in N, " << what
      << " (1 thread, audit off; medians of same-CPU ratios): particle-steps/s vs N = 2000:";
    for (std::size_t q = 0; q < ix.size(); ++q)
      g << " N=" << scan[ix[q]].n << " " << fmt("%.2f", scan_ratio(ix[q], ix[0])) << ";";
    g << " vs N = " << scan[ix[q18]].n << " (the same code path):";
    for (std::size_t q = q18; q < ix.size(); ++q)
      g << " N=" << scan[ix[q]].n << " " << fmt("%.2f", scan_ratio(ix[q], ix[q18])) << ";";
    g << " each size vs the one before:";
    for (std::size_t q = 1; q < ix.size(); ++q) g << (q > 1 ? ", " : " ") << fmt("%.2f", scan_ratio(ix[q], ix[q - 1]));
    g << "\n";
  };
  // The same ratio on the size scan (one pile at every size), and the step between each size and the next, so that
  // a fall confined to where the arrays leave the caches can be told from a cost growing with N throughout; then at
  // a fixed cross-section, which tells a cost set by N from one set by the pile's width.
  scan_goal(tiled_ix, "size scan (the dense2k pile tiled K x K)");
  scan_goal(stacked_ix, "at a fixed cross-section (the dense2k pile stacked K times)");
  // The two shapes at one N, run back to back in each repetition.
  std::string same_n;
  for (std::size_t a : stacked_ix)
    for (std::size_t b : tiled_ix)
      if (a != b && scan[a].stacked && scan[a].n == scan[b].n)
        same_n += " N=" + std::to_string(scan[a].n) + " " + fmt("%.2f", scan_ratio(a, b)) + ";";
  if (!same_n.empty())
    g << "- stacked against tiled at the same N (adjacent runs, medians of same-repetition ratios):" << same_n << "\n";

  const std::string machine = "nproc " + sh("nproc") +
                              ", CPU: " + sh("grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'") + ", " +
                              sh("uname -sr") + ", " + sh("grep MemTotal /proc/meminfo | tr -s ' '");
  const char* simd_env = std::getenv("DEM_SIMD");
  const std::string kernel = pair_kernel_in_use() + " (DEM_SIMD=" + (simd_env ? simd_env : "unset") + ")";
  std::cout << "\n" << t.str() << "\nour pair kernel: " << kernel << "\nGoals (issue 6):\n" << g.str() << "\n";
  if (!results.empty()) {
    std::ofstream o(results);
    o << "# Benchmark: settle vs LAMMPS gran/hooke/history (issue 6)\n\n"
      << "Generated by `bench_settle` (`make bench`); benchmarks print figures, they are not timed tests.\n\n"
      << "- date: " << sh("date -u '+%Y-%m-%d %H:%M UTC'") << "\n"
      << "- machine: " << machine << "\n"
      << "- our pair kernel: " << kernel << "\n"
      << "- load when measured: at the start `" << uptime_start << "`, at the end `" << sh("uptime") << "`\n"
      << "- command: `" << command_line << "`\n"
      << "- our code: "
      << (source.empty() ? sh("git rev-parse --short HEAD 2>/dev/null || echo unknown") +
                               sh("git diff --quiet -- sim 2>/dev/null || echo ' + uncommitted sim/ changes'")
                         : source)
      << "; binary " << self << "\n"
      << "- LAMMPS: Debian `lammps` " << sh("dpkg-query -W -f '${Version}' lammps 2>/dev/null") << " ("
      << sh("lmp -h 2>/dev/null | grep -m1 'Large-scale' | sed 's/.*Simulator - //'") << "), `mpirun -np P`, newton "
      << newton << ", no OPENMP package in the Debian build\n\n"
      << "## Figures\n\n"
      << t.str() << "\n## Goals\n\n"
      << g.str() << "\n"
      << "## Workloads (same files for both programs)\n\n";
    for (const auto& sp : specs()) o << "- `" << sp.name << "`: " << sp.what << "\n";
    o << "\nRecipes: see the comment above `struct Spec` in bench/bench_settle.cpp. Model: Hooke, k_n = 2e5, "
         "k_t = 2/7 k_n, e = 0.88 (gamma_n from Eqs. 4-5 with m_eff = m/2; gamma_t = gamma_n/2), mu = 0.5 "
         "(relax20k: mu = 0, our frictionless variant, LAMMPS's gran/hooke + nve with xmu = 0, no history or spin), "
         "dt = 1e-4, skin 0.1, bed frozen (LAMMPS: `fix freeze`, which makes m_eff = m against the bed, as here). "
         "Both start from the same positions, velocities and spins with zero tangential history.\n"
      << kCaveats;
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------------------
// Physics check: 10^4 steps of a fixed dense pile.
constexpr std::int64_t kTrajSteps = 10000;

std::vector<Vec3> trajectory(dem::State s, int threads, std::int64_t steps, std::string* kernel = nullptr,
                             bool audit = true) {
  omp_set_num_threads(threads);
  dem::Scene sc = bench_scene(s.n, s.box.lx, s.box.ly);
  sc.energy_audit = audit;
  auto sim = dem::make_simulation(sc, std::move(s));
  if (kernel) *kernel = sim->pair_kernel();
  for (std::int64_t k = 0; k < steps; ++k) sim->step();
  return dem::to_vector(sim->state().pos);
}

int trajectory_write(const std::string& ref, const std::string& work, int threads, const std::string& source) {
  prepare(work, threads);
  Workload w = load_workload(workload_path(work, "dense2k"));
  w.final_pos = trajectory(w.state, threads, kTrajSteps);
  w.ref_steps = kTrajSteps;
  w.notes["recipe"] = "dense2k initial state; final_pos after 10^4 steps of the benchmark model";
  w.notes["source"] = source;
  fs::create_directories(fs::absolute(ref).parent_path());
  save_workload(ref, w);
  std::printf("bench: wrote reference %s (N = %lld, %lld steps)\n", ref.c_str(), static_cast<long long>(w.state.n),
              static_cast<long long>(kTrajSteps));
  return 0;
}

int trajectory_check(const std::string& ref, int threads, double tol, bool audit) {
  Workload w = load_workload(ref);
  if (w.final_pos.empty()) throw std::runtime_error("'" + ref + "' has no final_pos");
  const dem::Box box = w.state.box;
  std::string kernel;
  const auto pos = trajectory(w.state, threads, w.ref_steps, &kernel, audit);
  double worst = 0;
  std::size_t at = 0;
  for (std::size_t i = 0; i < pos.size(); ++i) {
    const double d = dem::norm(dem::min_image(pos[i] - w.final_pos[i], box));
    if (!(d <= worst)) worst = d, at = i;  // NaN counts as worst
  }
  double moved = 0;  // how far the grains moved in the reference run (the check is not vacuous)
  for (std::size_t i = 0; i < pos.size(); ++i)
    moved = std::max(moved, dem::norm(dem::min_image(w.final_pos[i] - w.state.pos[i], box)));
  std::printf("trajectory check: largest displacement of a grain in the reference run: %.3e d\n", moved);
  const bool ok = worst <= tol;
  std::printf(
      "trajectory check: %lld steps of N = %lld on %d thread(s), %s pair kernel, energy audit %s: "
      "max |dx| = %.3e d (grain %zu), tolerance %.1e: %s\n",
      static_cast<long long>(w.ref_steps), static_cast<long long>(w.state.n), threads, kernel.c_str(),
      audit ? "on" : "off", worst, at, tol, ok ? "PASS" : "FAIL");
  return ok ? 0 : 1;
}

void usage() {
  std::puts(
      "bench_settle [--work DIR] [--reps R] [--results FILE.md] [--only NAMES] [--no-lammps] [--steps-scale X]\n"
      "             [--newton on|off] [--max-wall SECONDS]\n"
      "bench_settle --prepare [--work DIR]\n"
      "bench_settle --run FILE.h5 --threads T --steps S [--max-wall SECONDS] [--no-audit] [--active-skin D]\n"
      "             [--active-skin-max D] [--active-hot-steps K] [--pipeline-min N] [--repeat R]\n"
      "             [--warmup W]\n"
      "bench_settle --trajectory-write REF.h5 [--work DIR] [--threads T]\n"
      "bench_settle --trajectory-check REF.h5 [--threads T] [--tol 1e-9] [--no-audit]\n"
      "--no-audit: run.energy_audit = false (no energy audit; the driver runs both)\n"
      "--repeat R: run the S steps R times from the workload's start, report the run of median rate\n"
      "--warmup W: W untimed steps before the timed S (in every repeat)\n"
      "workloads: dense20k dilute20k dense2k dense200k relax20k land20k, and scan (the size scans: dense2k tiled\n"
      "K x K for K = 1, 2, 3, 5, 7, 10, 14, 20, and stacked K times in z for K = 4, 9, 25, 49, 100, 400; with\n"
      "--only, name it to run it)");
}

}  // namespace

int main(int argc, char** argv) {
  std::string work = "build-bench", results, only, run_file, traj_write, traj_check, newton = "on", source;
  int reps = 3, threads = 0, repeat = 1;
  std::int64_t warmup = 0;
  std::int64_t steps = 1000;
  double steps_scale = 1.0, tol = 1e-9, max_wall = 20, active_skin = -1, active_skin_max = -1,
         active_hot_steps = -1;  // < 0: SimOptions' default
  std::int64_t pipeline_min = -1;
  bool lammps = true, prep_only = false, audit = true;
  std::ostringstream cmd;
  for (int i = 0; i < argc; ++i) cmd << (i ? " " : "") << argv[i];
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto val = [&]() -> std::string {
        if (i + 1 >= argc) throw std::runtime_error("option " + a + " needs a value");
        return argv[++i];
      };
      if (a == "--work") work = val();
      else if (a == "--reps") reps = std::stoi(val());
      else if (a == "--results") results = val();
      else if (a == "--only") only = val();
      else if (a == "--no-lammps") lammps = false;
      else if (a == "--no-audit") audit = false;
      else if (a == "--active-skin") active_skin = std::stod(val());
      else if (a == "--active-skin-max") active_skin_max = std::stod(val());
      else if (a == "--active-hot-steps") active_hot_steps = std::stod(val());
      else if (a == "--pipeline-min") pipeline_min = std::stoll(val());
      else if (a == "--steps-scale") steps_scale = std::stod(val());
      else if (a == "--newton") newton = val();
      else if (a == "--prepare") prep_only = true;
      else if (a == "--run") run_file = val();
      else if (a == "--threads") threads = std::stoi(val());
      else if (a == "--steps") steps = std::stoll(val());
      else if (a == "--repeat") repeat = std::stoi(val());
      else if (a == "--warmup") warmup = std::stoll(val());
      else if (a == "--trajectory-write") traj_write = val();
      else if (a == "--trajectory-check") traj_check = val();
      else if (a == "--tol") tol = std::stod(val());
      else if (a == "--max-wall") max_wall = std::stod(val());
      else if (a == "--source") source = val();
      else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        std::fprintf(stderr, "bench_settle: unknown argument '%s'\n", a.c_str());
        usage();
        return 2;
      }
    }
    if (threads <= 0) threads = omp_get_max_threads();
    if (!run_file.empty())
      return run_ours(run_file, threads, steps, max_wall, audit, active_skin, active_skin_max, active_hot_steps,
                      pipeline_min, repeat, warmup);
    if (!traj_check.empty()) return trajectory_check(traj_check, threads, tol, audit);
    if (!traj_write.empty()) return trajectory_write(traj_write, work, threads, source);
    if (prep_only) {
      prepare(work, threads);
      return 0;
    }
    fs::create_directories(work + "/logs");
    const std::string self = fs::canonical("/proc/self/exe").string();
    std::string command = cmd.str();
    if (std::getenv("MAKELEVEL")) command = "make bench  (runs: " + command + ")";
    return driver(self, work, reps, results, only, lammps, steps_scale, newton, command, source, max_wall);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_settle: %s\n", e.what());
    return 1;
  }
}
