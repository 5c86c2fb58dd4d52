// HDF5 (H5MD 1.1) output of `settle` and reading a state back (`--from`). Layout: README.md, "Output layout".
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "dem/integrator.hpp"
#include "dem/state.hpp"

namespace dem {

inline constexpr const char* kSchema = "silbert-dem/1";

using Attr = std::variant<std::string, double, std::int64_t>;

struct OutputData {
  State final_state;              // box, bed, n
  std::vector<Frame> frames;      // first ... last
  std::vector<Contact> contacts;  // of the last frame
  bool frictional = true;
  bool energy_audit = true;  // false: no /observables/energy_residual (the caller leaves out the energy_* attributes)
  std::vector<Observation> observations;
  std::map<std::string, Attr> parameters;  // attributes of /parameters
};

// Writes `path` through a temporary file in the same directory, renamed into place at the end.
// Throws std::runtime_error (I/O) on failure, leaving nothing at `path`.
void write_output(const std::string& path, const OutputData& data);
// Removes `path.tmp.<pid>` files whose writer is no longer alive (killed between create and rename); called by every
// atomic write and by settle when it removes a finished run's checkpoint.
void remove_stale_temporaries(const std::string& path);

struct LoadedState {
  State state;
  std::string scene_text;
  bool has_history = false;
};
// Reads the last frame of a settle output. Throws InputError naming the problem.
LoadedState read_state(const std::string& path);

// Exact checkpoint: the State, what the integrator carries (Carry) and the RunRecord. Written to a
// temporary file, flushed, synced and renamed over `path` (the previous checkpoint stays until then).
inline constexpr const char* kCheckpointSchema = "silbert-dem-checkpoint/1";
struct Checkpoint {
  std::string scene_text, scene_sha256;
  std::string writer_build;  // the build that wrote it (settle's build identity; empty in checkpoints before it)
  State state;
  Carry carry;
  RunRecord record;
};
void write_checkpoint(const std::string& path, const Simulation& sim, const RunRecord& record,
                      const std::string& scene_text, const std::string& scene_sha256,
                      const std::string& writer_build = "");
Checkpoint read_checkpoint(const std::string& path);

}  // namespace dem
