// h5tool -- small reader of settle's HDF5 output (README "Output layout") for the pipeline.
//
//   h5tool info RUN.h5                       scalar attributes of /parameters (and the sizes) as one JSON object
//   h5tool observables RUN.h5                table: step time kinetic_energy contacts max_overlap
//   h5tool lammps RUN.h5 -o OUT [--frames last|all]
//                                            LAMMPS text dump (ITEM: ATOMS id type x y z vx vy vz radius);
//                                            type 1 = grain, type 2 = frozen bed sphere. OVITO opens it.
//   h5tool xdmf RUN.h5 -o OUT.xdmf           XDMF 3 file that points into the HDF5 (ParaView): grains of every
//                                            stored frame as a temporal collection, plus the bed
//
// It reads the file only through the documented layout, never the simulator's code, and checks every dataset it
// uses (presence, type, shape) before writing anything. Exit codes as measure/fit: 0 success, 2 bad input (file,
// layout, options), 4 the output could not be written, 1 internal error; every error is one line on stderr.
// Output files are written as OUT.tmp.<pid>, synced and renamed into place, so a failed run leaves no output file
// and an existing OUT untouched.
#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

constexpr int exit_bad_input = 2;
constexpr int exit_io_error = 4;

// Anything wrong with what the user gave us (file, layout, options): exit 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The output could not be written: exit 4.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string quote(const std::string& s) { return "'" + s + "'"; }

std::string shape_str(const std::vector<hsize_t>& d) {
  std::string s = "[";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? "][" : "") + std::to_string(d[i]);
  return d.empty() ? "scalar" : s + "]";
}

// ---------------------------------------------------------------------------------------------------------------
// Input: an HDF5 file of the documented layout; every failure names the file and the dataset.

class Input {
 public:
  explicit Input(const std::string& path) : path_(path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // one sentence of ours instead of HDF5's error stack
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (!fs::exists(st)) throw InputError(path + ": no such file");
    if (!fs::is_regular_file(st)) throw InputError(path + ": not a regular file");
    if (::access(path.c_str(), R_OK) != 0) throw InputError(path + ": cannot be read: " + std::strerror(errno));
    if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path + ": not an HDF5 file");
    id_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id_ < 0) throw InputError(path + ": HDF5 file cannot be opened (truncated or corrupt)");
    if (!exists("/h5md")) fail("no /h5md group: not an H5MD output of settle");
    if (!exists("/parameters")) fail("no /parameters group: not an output of settle");
    const auto schema = string_attr("/parameters", "schema");
    if (!schema) fail("/parameters has no string attribute 'schema'; expected 'silbert-dem/1'");
    if (*schema != "silbert-dem/1") fail("/parameters schema is " + quote(*schema) + ", expected 'silbert-dem/1'");
  }
  ~Input() {
    if (id_ >= 0) H5Fclose(id_);
  }
  Input(const Input&) = delete;
  Input& operator=(const Input&) = delete;

  hid_t id() const { return id_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& msg) const { throw InputError(path_ + ": " + msg); }

  // true when every component of the absolute path exists (a missing parent is not an error)
  bool exists(const std::string& p) const {
    size_t pos = 1;
    while (pos <= p.size()) {
      size_t next = p.find('/', pos);
      if (next == std::string::npos) next = p.size();
      if (H5Lexists(id_, p.substr(0, next).c_str(), H5P_DEFAULT) <= 0) return false;
      pos = next + 1;
    }
    return true;
  }

  // Shape of dataset `ds`, which must exist and hold numbers of class `cls` (64-bit floats for H5T_FLOAT).
  std::vector<hsize_t> shape(const std::string& ds, H5T_class_t cls) const {
    if (!exists(ds)) fail("missing dataset " + ds);
    const hid_t d = H5Dopen2(id_, ds.c_str(), H5P_DEFAULT);
    if (d < 0) fail(ds + " is not a dataset");
    const hid_t t = H5Dget_type(d);
    const bool type_ok = H5Tget_class(t) == cls && (cls != H5T_FLOAT || H5Tget_size(t) == 8);
    H5Tclose(t);
    const hid_t s = H5Dget_space(d);
    const int nd = H5Sget_simple_extent_ndims(s);
    std::vector<hsize_t> dims(static_cast<size_t>(std::max(nd, 0)));
    if (nd > 0) H5Sget_simple_extent_dims(s, dims.data(), nullptr);
    H5Sclose(s);
    H5Dclose(d);
    if (nd < 0) fail("cannot read the shape of " + ds + " (file truncated or corrupt?)");
    if (!type_ok) fail(ds + " is not " + (cls == H5T_FLOAT ? "64-bit floating point" : "integer"));
    return dims;
  }

  // Checks that `ds` has exactly the shape `want`; `why` says where the expected sizes come from.
  std::vector<hsize_t> expect(const std::string& ds, H5T_class_t cls, const std::vector<hsize_t>& want,
                              const std::string& why) const {
    const auto got = shape(ds, cls);
    if (got != want) fail(ds + " has shape " + shape_str(got) + ", expected " + shape_str(want) + " (" + why + ")");
    return got;
  }

  std::vector<double> doubles(const std::string& ds) const { return read<double>(ds, H5T_NATIVE_DOUBLE); }
  std::vector<long long> ints(const std::string& ds) const { return read<long long>(ds, H5T_NATIVE_LLONG); }

  // frame `fr` ([N][3]) of a [F][N][3] dataset whose shape was checked
  std::vector<double> frame(const std::string& ds, hsize_t fr, hsize_t n) const {
    const hid_t d = H5Dopen2(id_, ds.c_str(), H5P_DEFAULT);
    if (d < 0) fail("missing dataset " + ds);
    const hid_t s = H5Dget_space(d);
    const hsize_t start[3] = {fr, 0, 0}, count[3] = {1, n, 3};
    H5Sselect_hyperslab(s, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t m = H5Screate_simple(3, count, nullptr);
    std::vector<double> v(n * 3);
    const herr_t rc = n == 0 ? 0 : H5Dread(d, H5T_NATIVE_DOUBLE, m, s, H5P_DEFAULT, v.data());
    H5Sclose(m);
    H5Sclose(s);
    H5Dclose(d);
    if (rc < 0) fail("cannot read frame " + std::to_string(fr) + " of " + ds + " (file truncated or corrupt?)");
    return v;
  }

  // a string attribute (variable or fixed length); nullopt when absent or not a string
  std::optional<std::string> string_attr(const std::string& obj, const std::string& name) const {
    if (H5Aexists_by_name(id_, obj.c_str(), name.c_str(), H5P_DEFAULT) <= 0) return std::nullopt;
    const hid_t a = H5Aopen_by_name(id_, obj.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) return std::nullopt;
    const hid_t t = H5Aget_type(a);
    std::optional<std::string> out;
    if (H5Tget_class(t) == H5T_STRING) {
      const hid_t mt = H5Tcopy(H5T_C_S1);
      if (H5Tis_variable_str(t) > 0) {
        char* buf = nullptr;
        H5Tset_size(mt, H5T_VARIABLE);
        if (H5Aread(a, mt, &buf) >= 0 && buf) {
          out = std::string(buf);
          H5free_memory(buf);
        }
      } else {
        const size_t sz = H5Tget_size(t);
        std::vector<char> buf(sz + 1, '\0');
        H5Tset_size(mt, sz);
        if (H5Aread(a, mt, buf.data()) >= 0) out = std::string(buf.data(), strnlen(buf.data(), sz));
      }
      H5Tclose(mt);
    }
    H5Tclose(t);
    H5Aclose(a);
    return out;
  }

 private:
  template <class T>
  std::vector<T> read(const std::string& ds, hid_t memtype) const {
    const hid_t d = H5Dopen2(id_, ds.c_str(), H5P_DEFAULT);
    if (d < 0) fail("missing dataset " + ds);
    const hid_t s = H5Dget_space(d);
    const hssize_t n = H5Sget_simple_extent_npoints(s);
    std::vector<T> v(static_cast<size_t>(std::max<hssize_t>(n, 0)));
    const herr_t rc = n > 0 ? H5Dread(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) : 0;
    H5Sclose(s);
    H5Dclose(d);
    if (n < 0 || rc < 0) fail("cannot read dataset " + ds + " (file truncated or corrupt?)");
    return v;
  }

  std::string path_;
  hid_t id_ = -1;
};

// The particle part of the layout that both exporters use, every shape checked against [F][N][3] of the positions.
struct Particles {
  hsize_t frames = 0, n = 0, nb = 0;
  std::vector<long long> steps;
  std::vector<double> times, edges, diameter, bed, bed_diameter;
};

constexpr const char* kPos = "/particles/grains/position/value";
constexpr const char* kVel = "/particles/grains/velocity/value";

Particles read_particles(const Input& in) {
  Particles p;
  const auto pd = in.shape(kPos, H5T_FLOAT);
  if (pd.size() != 3 || pd[2] != 3) in.fail(std::string(kPos) + " has shape " + shape_str(pd) + ", expected [F][N][3]");
  if (pd[0] == 0) in.fail(std::string(kPos) + " holds no frame (shape " + shape_str(pd) + ")");
  p.frames = pd[0];
  p.n = pd[1];
  const std::string fn =
      "F = " + std::to_string(p.frames) + " frames, N = " + std::to_string(p.n) + " grains in " + kPos;
  in.expect("/particles/grains/position/step", H5T_INTEGER, {p.frames}, fn);
  in.expect("/particles/grains/position/time", H5T_FLOAT, {p.frames}, fn);
  in.expect(kVel, H5T_FLOAT, {p.frames, p.n, 3}, fn);
  in.expect("/particles/grains/diameter", H5T_FLOAT, {p.n}, fn);
  in.expect("/particles/grains/box/edges", H5T_FLOAT, {3}, "L_x, L_y, height");
  const auto bd = in.shape("/particles/bed/position", H5T_FLOAT);
  if (bd.size() != 2 || bd[1] != 3)
    in.fail("/particles/bed/position has shape " + shape_str(bd) + ", expected [Nb][3]");
  p.nb = bd[0];
  in.expect("/particles/bed/diameter", H5T_FLOAT, {p.nb},
            "Nb = " + std::to_string(p.nb) + " bed spheres in /particles/bed/position");
  p.steps = in.ints("/particles/grains/position/step");
  p.times = in.doubles("/particles/grains/position/time");
  p.edges = in.doubles("/particles/grains/box/edges");
  if (!(std::isfinite(p.edges[0]) && std::isfinite(p.edges[1]) && p.edges[0] > 0 && p.edges[1] > 0))
    in.fail("/particles/grains/box/edges: L_x = " + std::to_string(p.edges[0]) +
            ", L_y = " + std::to_string(p.edges[1]) + "; both must be positive and finite");
  p.diameter = in.doubles("/particles/grains/diameter");
  p.bed = in.doubles("/particles/bed/position");
  p.bed_diameter = in.doubles("/particles/bed/diameter");
  return p;
}

// ---------------------------------------------------------------------------------------------------------------
// Output: OUT.tmp.<pid> created exclusively beside OUT, written through a checked buffer, fsync'ed, closed and
// renamed onto OUT; any failure removes the temporary file and throws OutputError. OUT itself is never opened, and
// is refused when it exists and is not a regular file (a directory, a device, a symbolic link, ...).

class FdBuf : public std::streambuf {
 public:
  explicit FdBuf(int fd) : fd_(fd), buf_(1 << 16) { setp(buf_.data(), buf_.data() + buf_.size()); }
  int error() const { return err_; }
  bool drain() {
    const char* p = pbase();
    size_t left = static_cast<size_t>(pptr() - pbase());
    while (left > 0) {
      const ssize_t w = ::write(fd_, p, left);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        err_ = w < 0 ? errno : EIO;
        return false;
      }
      p += w;
      left -= static_cast<size_t>(w);
    }
    setp(buf_.data(), buf_.data() + buf_.size());
    return true;
  }

 protected:
  int_type overflow(int_type c) override {
    if (err_ || !drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return err_ || !drain() ? -1 : 0; }

 private:
  int fd_;
  std::vector<char> buf_;
  int err_ = 0;
};

const char* file_kind(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISLNK(m)) return "a symbolic link";
  if (S_ISCHR(m) || S_ISBLK(m)) return "a device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

class AtomicOutput {
 public:
  explicit AtomicOutput(const std::string& path) : path_(path), tmp_(path + ".tmp." + std::to_string(::getpid())) {
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
      throw OutputError("output " + quote(path) + " exists and is " + file_kind(st.st_mode) + "; not replaced");
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0)
      throw OutputError("cannot create " + quote(tmp_) + " for output " + quote(path) + ": " + std::strerror(errno));
    buf_.emplace(fd_);
    os_.emplace(&*buf_);
  }
  ~AtomicOutput() {
    if (committed_) return;
    os_.reset();
    if (fd_ >= 0) ::close(fd_);
    ::unlink(tmp_.c_str());
  }
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  std::ostream& stream() { return *os_; }
  bool good() const { return os_->good(); }

  void commit() {
    os_->flush();
    if (!*os_) fail("write to " + quote(tmp_) + " failed", buf_->error() ? buf_->error() : EIO);
    if (::fsync(fd_) != 0) fail("fsync of " + quote(tmp_) + " failed", errno);
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail("closing " + quote(tmp_) + " failed", errno);
    struct stat st {};
    if (::lstat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
      throw OutputError("output " + quote(path_) + " exists and is " + file_kind(st.st_mode) + "; not replaced");
    if (::rename(tmp_.c_str(), path_.c_str()) != 0) fail("cannot rename " + quote(tmp_) + " to " + quote(path_), errno);
    committed_ = true;
    // make the rename durable too (best effort: the file is complete and in place either way)
    const std::string dir = fs::path(path_).parent_path().empty() ? "." : fs::path(path_).parent_path().string();
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      ::fsync(dfd);
      ::close(dfd);
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what, int err) {
    throw OutputError(what + " (output " + quote(path_) + "): " + std::strerror(err));
  }

  std::string path_, tmp_;
  int fd_ = -1;
  std::optional<FdBuf> buf_;
  std::optional<std::ostream> os_;
  bool committed_ = false;
};

// Standard output, checked: a failed write (e.g. > /dev/full) is an I/O error, not a silent success.
void write_stdout(const std::string& text) {
  errno = 0;
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0 ||
      std::ferror(stdout))
    throw OutputError(std::string("write to standard output failed: ") + std::strerror(errno ? errno : EIO));
}

// An output must not replace the input it is made from.
void refuse_input_as_output(const std::string& in, const std::string& out) {
  std::error_code ec;
  if (fs::equivalent(in, out, ec)) throw InputError("-o " + quote(out) + " is the input file " + quote(in));
}

// ---------------------------------------------------------------------------------------------------------------
// Subcommands

herr_t attr_cb(hid_t loc, const char* name, const H5A_info_t*, void* op) {
  auto& j = *static_cast<nlohmann::json*>(op);
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  if (a < 0) return 0;
  hid_t t = H5Aget_type(a);
  hid_t s = H5Aget_space(a);
  hssize_t n = H5Sget_simple_extent_npoints(s);
  H5T_class_t c = H5Tget_class(t);
  if (c == H5T_STRING) {
    if (H5Tis_variable_str(t) > 0) {
      char* buf = nullptr;
      hid_t mt = H5Tcopy(H5T_C_S1);
      H5Tset_size(mt, H5T_VARIABLE);
      if (H5Aread(a, mt, &buf) >= 0 && buf) {
        j[name] = std::string(buf);
        H5free_memory(buf);
      }
      H5Tclose(mt);
    } else {
      size_t sz = H5Tget_size(t);
      std::vector<char> buf(sz * static_cast<size_t>(n > 0 ? n : 1) + 1, '\0');
      hid_t mt = H5Tcopy(H5T_C_S1);
      H5Tset_size(mt, sz);
      H5Aread(a, mt, buf.data());
      if (n <= 1) {
        j[name] = std::string(buf.data(), strnlen(buf.data(), sz));
      } else {
        nlohmann::json arr = nlohmann::json::array();
        for (hssize_t i = 0; i < n; ++i)
          arr.push_back(std::string(buf.data() + i * sz, strnlen(buf.data() + i * sz, sz)));
        j[name] = arr;
      }
      H5Tclose(mt);
    }
  } else if (c == H5T_INTEGER || c == H5T_FLOAT) {
    bool isint = c == H5T_INTEGER;
    std::vector<double> dv(static_cast<size_t>(n));
    std::vector<long long> iv(static_cast<size_t>(n));
    if (isint) H5Aread(a, H5T_NATIVE_LLONG, iv.data());
    else H5Aread(a, H5T_NATIVE_DOUBLE, dv.data());
    if (n == 1) {
      if (isint) j[name] = iv[0];
      else j[name] = dv[0];
    } else {
      nlohmann::json arr = nlohmann::json::array();
      for (hssize_t i = 0; i < n; ++i) {
        if (isint) arr.push_back(iv[static_cast<size_t>(i)]);
        else arr.push_back(dv[static_cast<size_t>(i)]);
      }
      j[name] = arr;
    }
  }
  H5Sclose(s);
  H5Tclose(t);
  H5Aclose(a);
  return 0;
}

int cmd_info(const std::string& path) {
  Input in(path);
  nlohmann::json j = nlohmann::json::object();
  hid_t g = H5Gopen2(in.id(), "/parameters", H5P_DEFAULT);
  if (g < 0) in.fail("/parameters is not a group");
  hsize_t idx = 0;
  const herr_t rc = H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, attr_cb, &j);
  H5Gclose(g);
  if (rc < 0) in.fail("cannot read the attributes of /parameters (file truncated or corrupt?)");
  j.erase("scene");  // the resolved scene is in runs/<sha>/scene.toml
  const auto pd = in.shape(kPos, H5T_FLOAT);
  if (pd.size() != 3 || pd[2] != 3) in.fail(std::string(kPos) + " has shape " + shape_str(pd) + ", expected [F][N][3]");
  const auto bd = in.shape("/particles/bed/position", H5T_FLOAT);
  if (bd.size() != 2 || bd[1] != 3)
    in.fail("/particles/bed/position has shape " + shape_str(bd) + ", expected [Nb][3]");
  const auto cd = in.shape("/contacts/pairs", H5T_INTEGER);
  if (cd.size() != 2 || cd[1] != 2) in.fail("/contacts/pairs has shape " + shape_str(cd) + ", expected [M][2]");
  j["frames"] = pd[0];
  j["n_grains"] = pd[1];
  j["n_bed"] = bd[0];
  j["n_contacts"] = cd[0];
  j["file"] = path;
  write_stdout(j.dump() + "\n");
  return 0;
}

int cmd_observables(const std::string& path) {
  Input in(path);
  const std::string ke = "/observables/kinetic_energy/";
  const auto sd = in.shape(ke + "step", H5T_INTEGER);
  if (sd.size() != 1) in.fail(ke + "step has shape " + shape_str(sd) + ", expected [S]");
  const std::vector<hsize_t> s1 = sd;
  const std::string why = "S = " + std::to_string(sd[0]) + " samples in " + ke + "step";
  in.expect(ke + "time", H5T_FLOAT, s1, why);
  in.expect(ke + "value", H5T_FLOAT, s1, why);
  in.expect("/observables/contacts/value", H5T_INTEGER, s1, why);
  in.expect("/observables/max_overlap/value", H5T_FLOAT, s1, why);
  const auto step = in.ints(ke + "step");
  const auto time = in.doubles(ke + "time");
  const auto kin = in.doubles(ke + "value");
  const auto nc = in.ints("/observables/contacts/value");
  const auto mo = in.doubles("/observables/max_overlap/value");
  std::string text = "# " + path + ": step time(sqrt(d/g)) kinetic_energy(mgd/grain) contacts(pairs) max_overlap(d)\n";
  char line[160];
  for (size_t i = 0; i < step.size(); ++i) {
    std::snprintf(line, sizeof line, "%lld %.9g %.6e %lld %.6e\n", step[i], time[i], kin[i], nc[i], mo[i]);
    text += line;
  }
  write_stdout(text);
  return 0;
}

int cmd_lammps(const std::string& path, const std::string& out, bool all) {
  Input in(path);
  refuse_input_as_output(path, out);
  const Particles p = read_particles(in);
  const hsize_t N = p.n, Nb = p.nb;
  AtomicOutput file(out);
  std::ostream& o = file.stream();
  o.precision(10);
  for (hsize_t fr = all ? 0 : p.frames - 1; fr < p.frames && file.good(); ++fr) {
    const auto x = in.frame(kPos, fr, N);
    const auto v = in.frame(kVel, fr, N);
    double zlo = 0, zhi = p.edges[2];
    for (hsize_t i = 0; i < N; ++i) {
      zlo = std::min(zlo, x[i * 3 + 2] - 0.5);
      zhi = std::max(zhi, x[i * 3 + 2] + 0.5);
    }
    for (hsize_t b = 0; b < Nb; ++b) zlo = std::min(zlo, p.bed[b * 3 + 2] - 0.5);
    o << "ITEM: TIMESTEP\n" << p.steps[fr] << "\n";
    o << "ITEM: NUMBER OF ATOMS\n" << N + Nb << "\n";
    o << "ITEM: BOX BOUNDS pp pp ff\n0 " << p.edges[0] << "\n0 " << p.edges[1] << "\n" << zlo << " " << zhi << "\n";
    o << "ITEM: ATOMS id type x y z vx vy vz radius\n";
    for (hsize_t i = 0; i < N; ++i)
      o << i + 1 << " 1 " << x[i * 3] << " " << x[i * 3 + 1] << " " << x[i * 3 + 2] << " " << v[i * 3] << " "
        << v[i * 3 + 1] << " " << v[i * 3 + 2] << " " << 0.5 * p.diameter[i] << "\n";
    for (hsize_t b = 0; b < Nb; ++b)
      o << N + b + 1 << " 2 " << p.bed[b * 3] << " " << p.bed[b * 3 + 1] << " " << p.bed[b * 3 + 2] << " 0 0 0 "
        << 0.5 * p.bed_diameter[b] << "\n";
  }
  file.commit();
  return 0;
}

std::string xml_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&':
        r += "&amp;";
        break;
      case '<':
        r += "&lt;";
        break;
      case '>':
        r += "&gt;";
        break;
      case '"':
        r += "&quot;";
        break;
      case '\'':
        r += "&apos;";
        break;
      default:
        r += c;
    }
  }
  return r;
}

int cmd_xdmf(const std::string& path, const std::string& out) {
  Input in(path);
  refuse_input_as_output(path, out);
  const Particles p = read_particles(in);
  const hsize_t F = p.frames, N = p.n, Nb = p.nb;
  // XDMF readers resolve the HDF5 name relative to the XDMF file: the input's path relative to the output's
  // directory (its bare name when the two sit side by side, as `make export` puts them).
  std::error_code ec;
  const fs::path out_dir = fs::absolute(out, ec).parent_path();
  fs::path rel = fs::relative(fs::absolute(path, ec), out_dir, ec);
  if (ec || rel.empty()) rel = fs::absolute(path, ec);
  const std::string h5 = xml_escape(rel.generic_string());
  AtomicOutput file(out);
  std::ostream& o = file.stream();
  auto slab = [&](const std::string& ds, hsize_t fr, const std::string& name) {
    o << "        <Attribute Name=\"" << name << "\" AttributeType=\"Vector\" Center=\"Node\">\n"
      << "          <DataItem ItemType=\"HyperSlab\" Dimensions=\"" << N << " 3\" Type=\"HyperSlab\">\n"
      << "            <DataItem Dimensions=\"3 3\" Format=\"XML\">" << fr << " 0 0  1 1 1  1 " << N << " 3</DataItem>\n"
      << "            <DataItem Dimensions=\"" << F << " " << N
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ":" << ds << "</DataItem>\n"
      << "          </DataItem>\n        </Attribute>\n";
  };
  o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n";
  o << "    <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (hsize_t fr = 0; fr < F && file.good(); ++fr) {
    o << "      <Grid Name=\"frame" << fr << "\" GridType=\"Uniform\">\n"
      << "        <Time Value=\"" << p.times[fr] << "\"/>\n"
      << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\"/>\n"
      << "        <Geometry GeometryType=\"XYZ\">\n"
      << "          <DataItem ItemType=\"HyperSlab\" Dimensions=\"" << N << " 3\" Type=\"HyperSlab\">\n"
      << "            <DataItem Dimensions=\"3 3\" Format=\"XML\">" << fr << " 0 0  1 1 1  1 " << N << " 3</DataItem>\n"
      << "            <DataItem Dimensions=\"" << F << " " << N
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ":" << kPos << "</DataItem>\n"
      << "          </DataItem>\n        </Geometry>\n";
    slab(kVel, fr, "velocity");
    o << "        <Attribute Name=\"diameter\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << "          <DataItem Dimensions=\"" << N << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
      << ":/particles/grains/diameter</DataItem>\n        </Attribute>\n      </Grid>\n";
  }
  o << "    </Grid>\n";
  o << "    <Grid Name=\"bed\" GridType=\"Uniform\">\n"
    << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << Nb << "\"/>\n"
    << "      <Geometry GeometryType=\"XYZ\">\n"
    << "        <DataItem Dimensions=\"" << Nb << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
    << ":/particles/bed/position</DataItem>\n      </Geometry>\n"
    << "      <Attribute Name=\"diameter\" AttributeType=\"Scalar\" Center=\"Node\">\n"
    << "        <DataItem Dimensions=\"" << Nb << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
    << ":/particles/bed/diameter</DataItem>\n      </Attribute>\n    </Grid>\n";
  o << "  </Domain>\n</Xdmf>\n";
  file.commit();
  return 0;
}

// ---------------------------------------------------------------------------------------------------------------
// Command line

constexpr const char* kUsage =
    "usage: h5tool info RUN.h5 | observables RUN.h5 | lammps RUN.h5 -o OUT [--frames last|all] | xdmf RUN.h5 -o "
    "OUT.xdmf\n";

struct Args {
  std::string cmd, input, out, frames = "last";
};

Args parse(const std::vector<std::string>& a) {
  if (a.empty()) throw InputError("missing subcommand; accepted: info, observables, lammps, xdmf (-h for usage)");
  Args r;
  r.cmd = a[0];
  const bool exporter = r.cmd == "lammps" || r.cmd == "xdmf";
  if (!exporter && r.cmd != "info" && r.cmd != "observables")
    throw InputError("unknown subcommand " + quote(r.cmd) + "; accepted: info, observables, lammps, xdmf");
  const std::string accepted = r.cmd == "lammps" ? "-o OUT, --frames last|all"
                               : r.cmd == "xdmf" ? "-o OUT.xdmf"
                                                 : "none (it writes to standard output)";
  bool have_input = false, have_out = false, have_frames = false;
  for (size_t i = 1; i < a.size(); ++i) {
    const std::string& s = a[i];
    const bool is_o = s == "-o" && exporter;
    const bool is_frames = s == "--frames" && r.cmd == "lammps";
    if (is_o || is_frames) {
      if (i + 1 >= a.size()) throw InputError(r.cmd + ": option " + s + " needs a value; accepted: " + accepted);
      const std::string& v = a[++i];
      if (is_o) {
        if (have_out) throw InputError(r.cmd + ": option -o given twice");
        if (v.empty()) throw InputError(r.cmd + ": -o '': the output path is empty");
        r.out = v;
        have_out = true;
      } else {
        if (have_frames) throw InputError(r.cmd + ": option --frames given twice");
        if (v != "last" && v != "all") throw InputError("--frames " + quote(v) + ": accepted: last, all");
        r.frames = v;
        have_frames = true;
      }
    } else if (s.size() > 1 && s[0] == '-') {
      throw InputError(r.cmd + ": unknown option " + quote(s) + "; accepted: " + accepted);
    } else if (!have_input) {
      r.input = s;
      have_input = true;
    } else {
      throw InputError(r.cmd + ": unexpected argument " + quote(s) + "; accepted: one input file RUN.h5");
    }
  }
  if (!have_input) throw InputError(r.cmd + ": missing input file RUN.h5");
  if (exporter && !have_out) throw InputError(r.cmd + ": missing -o OUT (the output file)");
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  // With a file-size limit (ulimit -f) a write past it fails with EFBIG, which is reported and cleaned up, instead
  // of the default SIGXFSZ killing us with the temporary file left behind.
  std::signal(SIGXFSZ, SIG_IGN);
  const std::vector<std::string> a(argv + 1, argv + argc);
  if (a.size() == 1 && (a[0] == "-h" || a[0] == "--help")) {
    std::fputs(kUsage, stdout);
    return std::fflush(stdout) == 0 ? 0 : exit_io_error;
  }
  try {
    const Args r = parse(a);
    if (r.cmd == "info") return cmd_info(r.input);
    if (r.cmd == "observables") return cmd_observables(r.input);
    if (r.cmd == "lammps") return cmd_lammps(r.input, r.out, r.frames == "all");
    return cmd_xdmf(r.input, r.out);
  } catch (const InputError& e) {
    std::cerr << "h5tool: " << e.what() << "\n";
    return exit_bad_input;
  } catch (const OutputError& e) {
    std::cerr << "h5tool: " << e.what() << "\n";
    return exit_io_error;
  } catch (const std::exception& e) {
    std::cerr << "h5tool: internal error: " << e.what() << "\n";
    return 1;
  }
}
