#pragma once
// Small shared pieces of the analysis programs: error types with their exit codes, SHA-256 of files,
// and atomic output (write to a temporary name, then rename) so that a failed run leaves no output file.
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace silbert::analysis {

// Exit codes shared by `measure` and `fit` (documented in analysis/README.md).
inline constexpr int exit_bad_input = 2;   // unreadable / corrupt / wrong-schema input, empty bulk, bad options
inline constexpr int exit_fit_failed = 3;  // singular Jacobian, non-convergence
inline constexpr int exit_io_error = 4;    // the output could not be written

// Anything wrong with what the user gave us. The message is printed as the single line of stderr.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A fit that cannot produce trustworthy numbers.
class FitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Lower-case hex SHA-256 of a file's bytes. Throws InputError when the file cannot be read.
std::string sha256_file(const std::string& path);

// Writes `content` to `path.tmp.<pid>` and renames it onto `path`; on failure nothing is left at `path`.
// Errors name `path` (not the temporary) and the reason (missing or unwritable directory, a directory at `path`, a
// full disk).
void write_file_atomic(const std::string& path, const std::string& content);

// write_file_atomic to `path`, or to standard output when `path` is empty; a failed or short write to standard output
// (e.g. a full disk, /dev/full) is an OutputError too.
void write_output(const std::string& path, const std::string& content);

// The build of this program as a JSON object (git commit, dirty flag and diff SHA-256, compiler, flags, build type,
// HDF5 and GSL versions): written as `build` into every measure and fit output.
nlohmann::json build_json();

}  // namespace silbert::analysis
