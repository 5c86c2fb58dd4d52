#include "dem/h5io.hpp"

#include <hdf5.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <span>
#include <stdexcept>

#include "dem/scene.hpp"
#include "dem/units.hpp"

namespace dem {
namespace {

// RAII handle for hid_t.
struct H {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  H(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  H(const H&) = delete;
  H& operator=(const H&) = delete;
  ~H() {
    if (id >= 0 && close) close(id);
  }
  operator hid_t() const { return id; }
};

void check(herr_t e, const char* what) {
  if (e < 0) throw std::runtime_error(std::string("HDF5 error while writing ") + what);
}
hid_t checked(hid_t id, const char* what) {
  if (id < 0) throw std::runtime_error(std::string("HDF5 error while writing ") + what);
  return id;
}

// Property lists with object time stamps off: identical runs write identical bytes.
hid_t gcpl() {
  hid_t p = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(p, 0);
  return p;
}
hid_t dcpl() {
  hid_t p = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_obj_track_times(p, 0);
  return p;
}

hid_t make_group(hid_t parent, const char* name) {
  H pl(gcpl(), H5Pclose);
  return checked(H5Gcreate2(parent, name, H5P_DEFAULT, pl, H5P_DEFAULT), name);
}

void attr_string(hid_t obj, const char* name, const std::string& value) {
  H type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, value.empty() ? 1 : value.size());
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(checked(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  std::string v = value.empty() ? std::string(1, '\0') : value;
  check(H5Awrite(a, type, v.data()), name);
}

// `unit`: the H5MD `unit` attribute of a dataset with a dimension (units.hpp); dimensionless ones and counts have none.
void write_ds(hid_t parent, const char* name, hid_t mem_type, hid_t file_type, const std::vector<hsize_t>& dims,
              const void* data, const char* unit = nullptr) {
  H space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  H pl(dcpl(), H5Pclose);
  H ds(checked(H5Dcreate2(parent, name, file_type, space, H5P_DEFAULT, pl, H5P_DEFAULT), name), H5Dclose);
  bool empty = false;
  for (auto d : dims) empty = empty || d == 0;
  if (!empty) check(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
  if (unit) attr_string(ds, "unit", unit);
}
void write_doubles(hid_t parent, const char* name, const std::vector<hsize_t>& dims, const double* data,
                   const char* unit = nullptr) {
  write_ds(parent, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, dims, data, unit);
}
void write_int64s(hid_t parent, const char* name, const std::vector<hsize_t>& dims, const std::int64_t* data) {
  write_ds(parent, name, H5T_NATIVE_INT64, H5T_STD_I64LE, dims, data);
}

void attr_strings(hid_t obj, const char* name, const std::vector<std::string>& values) {
  std::size_t len = 1;
  for (const auto& v : values) len = std::max(len, v.size() + 1);
  std::vector<char> buf(len * values.size(), '\0');
  for (std::size_t i = 0; i < values.size(); ++i) std::memcpy(&buf[i * len], values[i].data(), values[i].size());
  H type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, len);
  hsize_t dim = values.size();
  H space(H5Screate_simple(1, &dim, nullptr), H5Sclose);
  H a(checked(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  check(H5Awrite(a, type, buf.data()), name);
}
template <class T>
void attr_scalar(hid_t obj, const char* name, hid_t mem, hid_t file, T value) {
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(checked(H5Acreate2(obj, name, file, space, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  check(H5Awrite(a, mem, &value), name);
}
void attr_ints(hid_t obj, const char* name, const std::vector<std::int32_t>& v) {
  hsize_t dim = v.size();
  H space(H5Screate_simple(1, &dim, nullptr), H5Sclose);
  H a(checked(H5Acreate2(obj, name, H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  check(H5Awrite(a, H5T_NATIVE_INT32, v.data()), name);
}

// H5MD time-dependent element: group with value [F][N][3], step [F], time [F].
void write_element(hid_t parent, const char* name, const std::vector<Frame>& frames, std::vector<Vec3> Frame::*member,
                   std::size_t n, const char* unit) {
  H g(make_group(parent, name), H5Gclose);
  std::vector<double> buf;
  buf.reserve(frames.size() * n * 3);
  std::vector<std::int64_t> steps;
  std::vector<double> times;
  for (const auto& f : frames) {
    for (const auto& v : f.*member) {
      buf.push_back(v.x);
      buf.push_back(v.y);
      buf.push_back(v.z);
    }
    steps.push_back(f.step);
    times.push_back(f.time);
  }
  write_doubles(g, "value", {frames.size(), n, 3}, buf.data(), unit);
  write_int64s(g, "step", {frames.size()}, steps.data());
  write_doubles(g, "time", {frames.size()}, times.data(), units::time_name);
}

std::vector<double> flatten(std::span<const Vec3> v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const auto& a : v) {
    out.push_back(a.x);
    out.push_back(a.y);
    out.push_back(a.z);
  }
  return out;
}

// The observables as columns (output and checkpoint store them alike).
struct ObservationColumns {
  std::vector<std::int64_t> step, contacts;
  std::vector<double> time, ke, max_overlap, residual;
};
ObservationColumns columns(const std::vector<Observation>& obs) {
  ObservationColumns c;
  for (const auto& o : obs) {
    c.step.push_back(o.step);
    c.contacts.push_back(o.contacts);
    c.time.push_back(o.time);
    c.ke.push_back(o.ke);
    c.max_overlap.push_back(o.max_overlap);
    c.residual.push_back(o.energy_residual);
  }
  return c;
}

void write_file(hid_t file, const OutputData& d) {
  const std::size_t n = static_cast<std::size_t>(d.final_state.n);
  {
    H h5md(make_group(file, "h5md"), H5Gclose);
    attr_ints(h5md, "version", {1, 1});
    H author(make_group(h5md, "author"), H5Gclose);
    attr_string(author, "name", "silbert-packings settle");
    H creator(make_group(h5md, "creator"), H5Gclose);
    attr_string(creator, "name", "settle");
    attr_string(creator, "version", "0.1.0");
  }
  H particles(make_group(file, "particles"), H5Gclose);
  {
    H grains(make_group(particles, "grains"), H5Gclose);
    H box(make_group(grains, "box"), H5Gclose);
    attr_scalar<std::int32_t>(box, "dimension", H5T_NATIVE_INT32, H5T_STD_I32LE, 3);
    attr_strings(box, "boundary", {"periodic", "periodic", "none"});
    double top = 0;
    for (const auto& p : d.final_state.pos) top = std::max(top, p.z + units::radius);
    const double edges[3] = {d.final_state.box.lx, d.final_state.box.ly, top};
    write_doubles(box, "edges", {3}, edges, units::length_name);
    write_element(grains, "position", d.frames, &Frame::pos, n, units::length_name);
    write_element(grains, "velocity", d.frames, &Frame::vel, n, units::velocity_name);
    if (d.frictional)
      write_element(grains, "angular_velocity", d.frames, &Frame::omega, n, units::angular_velocity_name);
    std::vector<double> diam(n, units::diameter);
    write_doubles(grains, "diameter", {n}, diam.data(), units::length_name);
  }
  {
    H bed(make_group(particles, "bed"), H5Gclose);
    const auto flat = flatten(d.final_state.bed);
    write_doubles(bed, "position", {d.final_state.bed.size(), 3}, flat.data(), units::length_name);
    std::vector<double> diam(d.final_state.bed.size(), units::diameter);
    write_doubles(bed, "diameter", {diam.size()}, diam.data(), units::length_name);
  }
  {
    H c(make_group(file, "contacts"), H5Gclose);
    const std::size_t m = d.contacts.size();
    std::vector<std::int64_t> pairs;
    std::vector<double> ov, fn;
    std::vector<Vec3> nv, ft, xi;
    for (const auto& k : d.contacts) {
      pairs.push_back(k.i);
      pairs.push_back(k.j);
      ov.push_back(k.overlap);
      fn.push_back(k.fn);
      nv.push_back(k.normal);
      ft.push_back(k.ft);
      xi.push_back(k.xi);
    }
    write_int64s(c, "pairs", {m, 2}, pairs.data());
    write_doubles(c, "overlap", {m}, ov.data(), units::length_name);
    write_doubles(c, "normal_vector", {m, 3}, flatten(nv).data());
    write_doubles(c, "normal_force", {m}, fn.data(), units::force_name);
    write_doubles(c, "tangential_force", {m, 3}, flatten(ft).data(), units::force_name);
    if (d.frictional) write_doubles(c, "tangential_displacement", {m, 3}, flatten(xi).data(), units::length_name);
    const auto& last = d.frames.back();
    attr_scalar<std::int64_t>(c, "step", H5T_NATIVE_INT64, H5T_STD_I64LE, last.step);
    attr_scalar<double>(c, "time", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, last.time);
  }
  {
    H obs(make_group(file, "observables"), H5Gclose);
    const auto [steps, contacts, times, ke, mo, res] = columns(d.observations);
    const hsize_t s = steps.size();
    auto element = [&](const char* name, auto write_value) {
      H g(make_group(obs, name), H5Gclose);
      write_value(static_cast<hid_t>(g));
      write_int64s(g, "step", {s}, steps.data());
      write_doubles(g, "time", {s}, times.data(), units::time_name);
    };
    element("kinetic_energy", [&](hid_t g) { write_doubles(g, "value", {s}, ke.data(), units::energy_name); });
    element("contacts", [&](hid_t g) { write_int64s(g, "value", {s}, contacts.data()); });
    element("max_overlap", [&](hid_t g) { write_doubles(g, "value", {s}, mo.data(), units::length_name); });
    if (d.energy_audit) element("energy_residual", [&](hid_t g) { write_doubles(g, "value", {s}, res.data()); });
  }
  {
    H par(make_group(file, "parameters"), H5Gclose);
    for (const auto& [k, v] : d.parameters) {
      if (const auto* s = std::get_if<std::string>(&v)) attr_string(par, k.c_str(), *s);
      else if (const auto* x = std::get_if<double>(&v))
        attr_scalar<double>(par, k.c_str(), H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, *x);
      else attr_scalar<std::int64_t>(par, k.c_str(), H5T_NATIVE_INT64, H5T_STD_I64LE, std::get<std::int64_t>(v));
    }
  }
}

}  // namespace

// Removes `path.tmp.<pid>` files left by writers that were killed (SIGKILL, OOM, node loss) between create and
// rename: those whose <pid> is not a live process on this machine. A live writer's file is never touched. Why here:
// a resumed run (--resume) writes the same checkpoint and output names, so it is the one that can tidy up after the
// killed attempt. Assumes, as the pipeline guarantees, that one path is written from one machine at a time.
void remove_stale_temporaries(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const std::string prefix = p.filename().string() + ".tmp.";
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    if (pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    std::error_code rm;
    fs::remove(it->path(), rm);
  }
}

namespace {
// Creates `path` through a temporary file: `body(file)` fills it; flush, close, fsync, rename.
template <class Body>
void write_atomically(const std::string& path, Body&& body) {
  namespace fs = std::filesystem;
  remove_stale_temporaries(path);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  try {
    H fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
    H file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT), H5Fclose);
    if (file.id < 0) throw std::runtime_error("cannot create output file '" + tmp + "' (is the directory writable?)");
    body(static_cast<hid_t>(file));
    if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error("cannot flush '" + tmp + "' (disk full?)");
    // Close explicitly to catch errors (a full disk shows up here).
    const herr_t closed = H5Fclose(file.id);
    file.id = -1;
    if (closed < 0) throw std::runtime_error("cannot close '" + tmp + "' (disk full?)");
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  // Sync, then rename into place.
  FILE* f = std::fopen(tmp.c_str(), "rb+");
  if (!f) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error("output '" + tmp + "' vanished before rename");
  }
  const bool sync_ok = ::fsync(fileno(f)) == 0;
  std::fclose(f);
  std::error_code ec;
  if (!sync_ok) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot sync '" + tmp + "' (disk full?)");
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
  }
}
}  // namespace

void write_output(const std::string& path, const OutputData& data) {
  write_atomically(path, [&](hid_t file) { write_file(file, data); });
}

namespace {
std::vector<hsize_t> dims_of(hid_t ds) {
  H space(H5Dget_space(ds), H5Sclose);
  const int r = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(static_cast<std::size_t>(std::max(r, 0)));
  if (r > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return d;
}
std::vector<double> read_doubles(hid_t file, const std::string& path, const std::string& src,
                                 std::vector<hsize_t>& dims) {
  H ds(H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds.id < 0)
    throw InputError("'" + src + "' has no dataset " + path + " (not a settle output of schema " + kSchema + ")");
  dims = dims_of(ds);
  std::size_t total = 1;
  for (auto d : dims) total *= d;
  std::vector<double> buf(total);
  if (total && H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    throw InputError("'" + src + "': cannot read " + path + " (truncated or corrupted file)");
  return buf;
}
std::string read_attr_string(hid_t obj, const char* name) {
  H a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (a.id < 0) return {};
  H type(H5Aget_type(a), H5Tclose);
  if (H5Tget_class(type) != H5T_STRING) return {};
  const std::size_t len = H5Tget_size(type);
  std::string buf(len, '\0');
  H mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem, len);
  if (H5Aread(a, mem, buf.data()) < 0) return {};
  buf.resize(std::strlen(buf.c_str()));
  return buf;
}
std::vector<Vec3> last_frame(const std::vector<double>& v, const std::vector<hsize_t>& dims) {
  std::vector<Vec3> out;
  if (dims.size() != 3 || dims[2] != 3 || dims[0] == 0) return out;
  const std::size_t n = dims[1], off = (dims[0] - 1) * n * 3;
  for (std::size_t i = 0; i < n; ++i) out.push_back({v[off + 3 * i], v[off + 3 * i + 1], v[off + 3 * i + 2]});
  return out;
}
}  // namespace

LoadedState read_state(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!std::filesystem::exists(path)) throw InputError("--from file '" + path + "' does not exist");
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError("--from file '" + path + "' is not an HDF5 file (or is truncated)");
  H file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (file.id < 0) throw InputError("cannot open --from file '" + path + "' (truncated or corrupted HDF5)");
  H par(H5Gopen2(file, "/parameters", H5P_DEFAULT), H5Gclose);
  if (par.id < 0) throw InputError("'" + path + "' has no /parameters group: not a settle output");
  const std::string schema = read_attr_string(par, "schema");
  if (schema != kSchema) throw InputError("'" + path + "' has schema '" + schema + "'; accepted: '" + kSchema + "'");
  LoadedState out;
  out.scene_text = read_attr_string(par, "scene");
  std::vector<hsize_t> dims;
  auto pos = read_doubles(file, "/particles/grains/position/value", path, dims);
  assign_from(out.state.pos, last_frame(pos, dims));
  const std::vector<hsize_t> pos_dims = dims;
  // The state is the last frame of each element: they must be the same frames of the same grains.
  auto same_frames = [&](const char* element, const std::vector<hsize_t>& d) {
    if (d != pos_dims) {
      auto shape = [](const std::vector<hsize_t>& v) {
        std::string t = "[";
        for (std::size_t i = 0; i < v.size(); ++i) t += (i ? "][" : "") + std::to_string(v[i]);
        return t + "]";
      };
      throw InputError("'" + path + "': /particles/grains/" + element + "/value has shape " + shape(d) +
                       ", position/value " + shape(pos_dims) + "; they must match (frames, grains, 3)");
    }
  };
  auto vel = read_doubles(file, "/particles/grains/velocity/value", path, dims);
  same_frames("velocity", dims);
  assign_from(out.state.vel, last_frame(vel, dims));
  if (out.state.pos.empty() || out.state.vel.size() != out.state.pos.size())
    throw InputError("'" + path + "': position/velocity datasets have inconsistent shapes");
  out.state.n = static_cast<std::int64_t>(out.state.pos.size());
  if (H5Lexists(file, "/particles/grains/angular_velocity", H5P_DEFAULT) > 0) {
    auto om = read_doubles(file, "/particles/grains/angular_velocity/value", path, dims);
    same_frames("angular_velocity", dims);
    assign_from(out.state.omega, last_frame(om, dims));
  }
  auto bed = read_doubles(file, "/particles/bed/position", path, dims);
  for (std::size_t i = 0; i + 2 < bed.size(); i += 3) out.state.bed.push_back({bed[i], bed[i + 1], bed[i + 2]});
  auto edges = read_doubles(file, "/particles/grains/box/edges", path, dims);
  if (edges.size() != 3) throw InputError("'" + path + "': box/edges must have 3 entries");
  out.state.box = Box{edges[0], edges[1]};
  {
    H pd(H5Dopen2(file, "/particles/grains/position/step", H5P_DEFAULT), H5Dclose);
    auto d = pd.id >= 0 ? dims_of(pd) : std::vector<hsize_t>{};
    std::vector<std::int64_t> steps(d.empty() ? 0 : d[0]);
    if (!steps.empty() && H5Dread(pd, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, steps.data()) >= 0)
      out.state.step = steps.back();
  }
  if (H5Lexists(file, "/contacts/tangential_displacement", H5P_DEFAULT) > 0) {
    auto xi = read_doubles(file, "/contacts/tangential_displacement", path, dims);
    H pd(H5Dopen2(file, "/contacts/pairs", H5P_DEFAULT), H5Dclose);
    if (pd.id < 0) throw InputError("'" + path + "': /contacts/pairs missing");
    auto pdims = dims_of(pd);
    std::vector<std::int64_t> pairs(pdims.empty() ? 0 : pdims[0] * 2);
    if (!pairs.empty() && H5Dread(pd, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, pairs.data()) < 0)
      throw InputError("'" + path + "': cannot read /contacts/pairs");
    if (xi.size() != 3 * (pairs.size() / 2)) throw InputError("'" + path + "': contact datasets disagree in length");
    for (std::size_t c = 0; c < pairs.size() / 2; ++c) {
      out.state.history.keys.push_back(
          ContactHistory::key(static_cast<std::uint32_t>(pairs[2 * c]), static_cast<std::uint32_t>(pairs[2 * c + 1])));
      out.state.history.xi.push_back({xi[3 * c], xi[3 * c + 1], xi[3 * c + 2]});
    }
    out.has_history = true;
  }
  return out;
}

}  // namespace dem

namespace dem {
namespace {

void write_vecs(hid_t g, const char* name, std::span<const Vec3> v) {
  const auto flat = flatten(v);
  write_doubles(g, name, {v.size(), 3}, flat.data());
}
void attr_d(hid_t g, const char* name, double v) { attr_scalar<double>(g, name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, v); }
void attr_i(hid_t g, const char* name, std::int64_t v) {
  attr_scalar<std::int64_t>(g, name, H5T_NATIVE_INT64, H5T_STD_I64LE, v);
}

struct Reader {
  hid_t file;
  std::string path;
  [[noreturn]] void corrupt(const std::string& what) const {
    throw InputError("checkpoint '" + path + "' is unreadable: " + what + " (truncated or corrupted)");
  }
  template <class T>
  std::vector<T> read(const char* name, hid_t mem, std::vector<hsize_t>* dims_out = nullptr) const {
    H ds(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
    if (ds.id < 0) corrupt(std::string("no dataset ") + name);
    const auto dims = dims_of(ds);
    std::size_t total = 1;
    for (auto d : dims) total *= d;
    std::vector<T> buf(total);
    if (total && H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
      corrupt(std::string("dataset ") + name);
    if (dims_out) *dims_out = dims;
    return buf;
  }
  std::vector<Vec3> vecs(const char* name) const {
    const auto v = read<double>(name, H5T_NATIVE_DOUBLE);
    std::vector<Vec3> out(v.size() / 3);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
    return out;
  }
  double d(const char* name) const {
    double v = 0;
    H a(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
    if (a.id < 0 || H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0) corrupt(std::string("attribute ") + name);
    return v;
  }
  std::int64_t i(const char* name) const {
    std::int64_t v = 0;
    H a(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
    if (a.id < 0 || H5Aread(a, H5T_NATIVE_INT64, &v) < 0) corrupt(std::string("attribute ") + name);
    return v;
  }
};

}  // namespace

void write_checkpoint(const std::string& path, const Simulation& sim, const RunRecord& rec,
                      const std::string& scene_text, const std::string& scene_sha256, const std::string& writer_build) {
  const State& s = sim.state();
  const Carry c = sim.carry();
  // Only touching pairs carry a non-zero Δs_t.
  std::vector<std::uint64_t> keys;
  std::vector<Vec3> xi;
  for (std::size_t k = 0; k < s.history.keys.size(); ++k)
    if (norm2(s.history.xi[k]) != 0.0) {
      keys.push_back(s.history.keys[k]);
      xi.push_back(s.history.xi[k]);
    }
  write_atomically(path, [&](hid_t f) {
    attr_string(f, "schema", kCheckpointSchema);
    attr_string(f, "scene", scene_text);
    attr_string(f, "scene_sha256", scene_sha256);
    attr_string(f, "writer_build", writer_build);
    attr_i(f, "n", s.n);
    attr_d(f, "lx", s.box.lx);
    attr_d(f, "ly", s.box.ly);
    attr_i(f, "step", s.step);
    attr_d(f, "time", s.time);
    attr_i(f, "ke_armed", s.ke_armed);
    attr_d(f, "dissipated_normal", s.dissipated.normal_dashpot);
    attr_d(f, "dissipated_tangential", s.dissipated.tangential_dashpot);
    attr_d(f, "dissipated_coulomb", s.dissipated.coulomb);
    attr_i(f, "first_step", rec.first_step);
    attr_d(f, "wall_seconds", rec.wall_seconds);
    attr_d(f, "energy0", rec.energy0);
    attr_d(f, "potential0", rec.potential0);
    attr_i(f, "settling_began", rec.settling_began);
    attr_d(f, "ke_peak", rec.ke_peak);
    attr_d(f, "z_limit", rec.z_limit);
    write_vecs(f, "pos", s.pos);
    write_vecs(f, "vel", s.vel);
    write_vecs(f, "omega", s.omega);
    write_vecs(f, "bed", s.bed);
    write_vecs(f, "force", c.force);
    write_vecs(f, "torque", c.torque);
    write_vecs(f, "pos_at_build", c.pos_at_build);
    write_ds(f, "slot_grain", H5T_NATIVE_UINT32, H5T_STD_U32LE, {s.id.size()}, s.id.data());
    write_ds(f, "history_keys", H5T_NATIVE_UINT64, H5T_STD_U64LE, {keys.size()}, keys.data());
    write_vecs(f, "history_xi", xi);
    const auto [os, oc, ot, ok, om, orr] = columns(rec.observations);
    const hsize_t no = os.size();
    write_int64s(f, "obs_step", {no}, os.data());
    write_doubles(f, "obs_time", {no}, ot.data());
    write_doubles(f, "obs_ke", {no}, ok.data());
    write_int64s(f, "obs_contacts", {no}, oc.data());
    write_doubles(f, "obs_max_overlap", {no}, om.data());
    write_doubles(f, "obs_residual", {no}, orr.data());
    write_element(f, "frame_pos", rec.frames, &Frame::pos, static_cast<std::size_t>(s.n), units::length_name);
    write_element(f, "frame_vel", rec.frames, &Frame::vel, static_cast<std::size_t>(s.n), units::velocity_name);
    if (!s.omega.empty())
      write_element(f, "frame_omega", rec.frames, &Frame::omega, static_cast<std::size_t>(s.n),
                    units::angular_velocity_name);
  });
}

Checkpoint read_checkpoint(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError("checkpoint '" + path + "' is not an HDF5 file (or is truncated)");
  H file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (file.id < 0) throw InputError("cannot open checkpoint '" + path + "' (truncated or corrupted)");
  const std::string schema = read_attr_string(file, "schema");
  if (schema != kCheckpointSchema)
    throw InputError("'" + path + "' has schema '" + schema + "'; accepted: '" + kCheckpointSchema + "'");
  Reader r{file, path};
  Checkpoint c;
  c.scene_text = read_attr_string(file, "scene");
  c.scene_sha256 = read_attr_string(file, "scene_sha256");
  c.writer_build = read_attr_string(file, "writer_build");
  State& s = c.state;
  s.n = r.i("n");
  s.box = Box{r.d("lx"), r.d("ly")};
  s.step = r.i("step");
  s.time = r.d("time");
  s.ke_armed = r.i("ke_armed") != 0;
  s.dissipated = EnergyLedger{r.d("dissipated_normal"), r.d("dissipated_tangential"), r.d("dissipated_coulomb")};
  assign_from(s.pos, r.vecs("pos"));
  assign_from(s.vel, r.vecs("vel"));
  assign_from(s.omega, r.vecs("omega"));
  s.bed = r.vecs("bed");
  c.carry.force = r.vecs("force");
  c.carry.torque = r.vecs("torque");
  c.carry.pos_at_build = r.vecs("pos_at_build");
  s.history.keys = r.read<std::uint64_t>("history_keys", H5T_NATIVE_UINT64);
  s.id = r.read<std::uint32_t>("slot_grain", H5T_NATIVE_UINT32);
  s.history.xi = r.vecs("history_xi");
  const auto n = static_cast<std::size_t>(s.n);
  if (s.pos.size() != n || s.vel.size() != n || c.carry.force.size() != n || c.carry.pos_at_build.size() != n ||
      s.history.keys.size() != s.history.xi.size() || (!s.id.empty() && s.id.size() != n))
    r.corrupt("inconsistent array lengths");
  RunRecord& rec = c.record;
  rec.first_step = r.i("first_step");
  rec.wall_seconds = r.d("wall_seconds");
  rec.energy0 = r.d("energy0");
  rec.potential0 = r.d("potential0");
  rec.settling_began = r.i("settling_began") != 0;
  rec.ke_peak = r.d("ke_peak");
  rec.z_limit = r.d("z_limit");
  const auto os = r.read<std::int64_t>("obs_step", H5T_NATIVE_INT64);
  const auto ot = r.read<double>("obs_time", H5T_NATIVE_DOUBLE);
  const auto ok = r.read<double>("obs_ke", H5T_NATIVE_DOUBLE);
  const auto oc = r.read<std::int64_t>("obs_contacts", H5T_NATIVE_INT64);
  const auto om = r.read<double>("obs_max_overlap", H5T_NATIVE_DOUBLE);
  const auto orr = r.read<double>("obs_residual", H5T_NATIVE_DOUBLE);
  if (ot.size() != os.size() || ok.size() != os.size() || oc.size() != os.size() || om.size() != os.size() ||
      orr.size() != os.size())
    r.corrupt("observables of different lengths");
  for (std::size_t k = 0; k < os.size(); ++k) rec.observations.push_back({os[k], ot[k], ok[k], oc[k], om[k], orr[k]});
  std::vector<hsize_t> dims;
  const auto fp = r.read<double>("frame_pos/value", H5T_NATIVE_DOUBLE, &dims);
  const auto fv = r.read<double>("frame_vel/value", H5T_NATIVE_DOUBLE);
  const auto fs = r.read<std::int64_t>("frame_pos/step", H5T_NATIVE_INT64);
  const auto ft = r.read<double>("frame_pos/time", H5T_NATIVE_DOUBLE);
  std::vector<double> fo;
  if (!s.omega.empty()) fo = r.read<double>("frame_omega/value", H5T_NATIVE_DOUBLE);
  if (dims.size() != 3 || dims[1] != n || fs.size() != dims[0] || fv.size() != fp.size() ||
      (!fo.empty() && fo.size() != fp.size()))
    r.corrupt("frames of inconsistent shape");
  for (std::size_t fi = 0; fi < fs.size(); ++fi) {
    Frame f{fs[fi], ft[fi], {}, {}, {}};
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t o = (fi * n + i) * 3;
      f.pos.push_back({fp[o], fp[o + 1], fp[o + 2]});
      f.vel.push_back({fv[o], fv[o + 1], fv[o + 2]});
      if (!fo.empty()) f.omega.push_back({fo[o], fo[o + 1], fo[o + 2]});
    }
    rec.frames.push_back(std::move(f));
  }
  return c;
}

}  // namespace dem
