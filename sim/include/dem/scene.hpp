// A scene: everything that defines a run (model, packing, run control), with defaults, validation and a
// canonical TOML text whose SHA-256 is the run's identity. Keys and ranges are documented in README.md.
#pragma once
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/contact_law.hpp"
#include "dem/units.hpp"

namespace dem {

// Bad input: the message names the key or file, the value and the accepted range.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Scene {
  // [packing]
  std::int64_t n = 20000;  // the paper's N, in its 20 d x 20 d cell (a pile ~50 d high)
  double cell_x = 20, cell_y = 20;
  double phi_initial = 0.13;
  std::int64_t seed = 1;
  double initial_ke = 0;
  // [contact]
  LawKind law = LawKind::hooke;
  double kn = 2e5;
  double kt_over_kn = 2.0 / 7.0;
  std::optional<double> restitution = 0.88;
  std::optional<double> gamma_n;
  double gamma_t_over_gamma_n = 0.5;
  double mu = 0.5;
  // [run]
  double dt_factor = 0.05;
  double ke_stop = 1e-8;
  std::int64_t max_steps = 50'000'000;
  double skin = 0.1;
  std::int64_t frame_every = 0;
  std::int64_t observe_every = 1000;
  double max_overlap = 0.05;
  // Integrate the energy audit (dissipation, elastic energy, /observables/energy_residual). false runs the
  // compile-time variant without it: same trajectory bit for bit, less work per pair.
  bool energy_audit = true;

  // Derived quantities.
  ContactParams contact_params() const;
  double gamma_n_value() const;
  double dt() const;
  bool frictionless() const { return mu == 0.0; }
  // Canonical TOML with every key (defaults filled in); stable formatting, %.17g for doubles.
  std::string to_toml() const;
  std::string sha256() const;
};

// Parses a scene file and applies `--set section.key=value` overrides; validates everything.
// Throws InputError on any problem.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides);
// Parses a scene from TOML text (used for the scene stored in an output file).
Scene scene_from_text(const std::string& text, const std::string& name);
// Validates ranges (also those that involve several keys, e.g. the time step against t_col).
void validate(const Scene& s);

std::string sha256_hex(const std::string& data);

}  // namespace dem
