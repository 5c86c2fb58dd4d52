#pragma once
// A settled packing as read from the simulator's H5MD file (README "Output layout"): the last frame, and on request
// the positions of every stored frame (for `measure --series`).
// Nothing here knows the simulator's internals: only the documented datasets and attributes are read.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace silbert::analysis {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

// The model parameters copied into every measurement, taken from the `/parameters` attribute `scene`
// (resolved TOML) and, for γ_n, the `/parameters` attribute `gamma_n` (what the simulator actually used).
struct SceneParams {
  double kn = 0;
  double mu = 0;
  std::optional<double> restitution;  // absent when the scene gives gamma_n instead
  double gamma_n = 0;
  double phi_initial = 0;
  std::int64_t n = 0;
  std::array<double, 2> cell{0, 0};
  std::string law;
  std::int64_t seed = 0;
};

// One touching pair at the last frame: indices as in the file (grains 0..N-1, bed N..N+Nb-1), i < j.
struct Contact {
  std::int64_t i = 0, j = 0;
  double overlap = 0;
  double normal_force = 0;  // signed, on i along n_ij
  Vec3 tangential_force;    // on i
};

struct Packing {
  std::string path;
  std::string sha256;
  std::string scene_text;
  std::string scene_sha256;  // the run's identity (/parameters scene_sha256; empty if the file has none)
  SceneParams params;
  double lx = 0, ly = 0;  // periodic cell
  std::vector<Vec3> grains;
  std::vector<double> grain_diameter;
  std::vector<Vec3> bed;
  std::vector<double> bed_diameter;
  std::vector<Contact> contacts;

  [[nodiscard]] std::size_t n_grains() const { return grains.size(); }
  // Index i of the combined numbering (grains then bed) to its centre and diameter.
  [[nodiscard]] const Vec3& centre(std::int64_t i) const {
    return i < static_cast<std::int64_t>(grains.size()) ? grains[static_cast<std::size_t>(i)]
                                                        : bed[static_cast<std::size_t>(i) - grains.size()];
  }
  [[nodiscard]] double diameter(std::int64_t i) const {
    return i < static_cast<std::int64_t>(grains.size()) ? grain_diameter[static_cast<std::size_t>(i)]
                                                        : bed_diameter[static_cast<std::size_t>(i) - grains.size()];
  }
};

// One stored frame of /particles/grains/position: its step, time and grain positions.
struct Frame {
  std::int64_t step = 0;
  double time = 0;
  std::vector<Vec3> grains;
};

// Reads and validates a simulator output file. Throws InputError with one clear sentence naming the file and the
// problem (not HDF5, truncated, missing group/dataset, other schema, inconsistent shapes, non-finite values).
// With `frames`, also reads every stored frame (value, step, time) in file order; the last equals Packing::grains.
Packing read_packing(const std::string& path, std::vector<Frame>* frames = nullptr);

// Parses the resolved scene TOML (exposed for tests). Missing keys take the simulator's documented defaults.
SceneParams parse_scene(const std::string& toml_text, const std::string& where);

}  // namespace silbert::analysis
