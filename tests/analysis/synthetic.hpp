#pragma once
// Test helper: synthetic packings with known answers, written in the simulator's H5MD layout (README "Output
// layout") with the HDF5 C API, so that `measure` is tested through exactly the files it reads in production.
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "analysis/packing.hpp"

namespace synth {

using silbert::analysis::Vec3;

struct Spec {
  double lx = 10, ly = 10;
  std::vector<Vec3> grains;
  std::vector<Vec3> bed;
  double diameter = 1.0;
  // Scene values written into /parameters/scene.
  double kn = 2e5, mu = 0.5, phi_initial = 0.13, gamma_n = 50.0;
  std::optional<double> restitution = 0.88;
  std::int64_t seed = 1;
  std::string law = "hooke";
  // ζ of contact k (|F_t| = ζ μ F_n); default 0.5 for every contact.
  std::function<double(std::size_t)> zeta = [](std::size_t) { return 0.5; };
  // Frames stored before the last one (the last frame is always `grains`). Empty: one decoy frame, the grains
  // shifted up by 100 d, so that reading the wrong frame is caught. Each earlier frame holds one position per grain.
  std::vector<std::vector<Vec3>> earlier_frames;
  // Corruptions for the error tests.
  std::string schema = "silbert-dem/1";
  bool h5md_group = true;
  bool fixed_length_strings = false;
};

struct PairContact {
  std::int64_t i, j;
  double overlap;
  Vec3 n;  // (r_i − r_j)/r, minimum image
};

// Every pair with overlap > 0 (grain–grain and grain–bed, minimum image in x, y), by brute force: deliberately a
// different algorithm from the analysis library's cell list.
std::vector<PairContact> brute_force_contacts(const Spec& s);

// Writes the file; returns the contacts it wrote.
std::vector<PairContact> write(const std::string& path, const Spec& s);

// Lattices: `layers` layers starting at height z0, nearest-neighbour distance a (a < 1 compresses).
// FCC in its cubic orientation ((001) layers a/√2 apart); cells of m × m conventional cubes in x, y.
std::vector<Vec3> fcc(int m, int layers, double a, double z0, double& lx);
// The small packing most CLI tests use: an FCC crystal of 4 × 4 cubes and 21 layers compressed to a = 0.999 from
// z = 0.5, its lowest 32 spheres made the bed (672 spheres in all: 640 grains).
Spec small_fcc(double mu = 0.5, double kn = 2e5);
std::vector<Vec3> simple_cubic(int m, int layers, double a, double z0, double& lx);
// A flat square bed of spheres with spacing `a` at height z, covering lx × ly.
std::vector<Vec3> square_bed(double lx, double ly, double a, double z);
// Uniform random points (an ideal gas: spheres may overlap) in [0,lx)×[0,ly)×[z0,z1).
std::vector<Vec3> ideal_gas(std::size_t n, double lx, double ly, double z0, double z1, std::mt19937_64& rng);

// Independent reference for φ in the slab [a, b] of a cell of the given area: Simpson quadrature of each
// sphere's (d = 1) cross-section, not the library's cap formula.
double phi_by_quadrature(const std::vector<Vec3>& g, double area, double a, double b);

// A unique scratch path under the system temporary directory.
std::string temp_path(const std::string& stem);

}  // namespace synth
