#include "analysis/packing.hpp"

#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <toml.hpp>

#include "analysis/util.hpp"

namespace silbert::analysis {
namespace {

// RAII for HDF5 identifiers: every early exit (exception) must close what was opened, or the library keeps the file.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) closer_(id_);
  }
  operator hid_t() const { return id_; }  // NOLINT: thin wrapper meant to pass straight into the C API
  [[nodiscard]] bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  Closer closer_;
};

struct Reader {
  std::string path;
  hid_t file = -1;

  [[noreturn]] void fail(const std::string& what) const { throw InputError(path + ": " + what); }

  bool exists(const std::string& obj) const {
    // H5Lexists must be walked component by component: it fails (not false) when an intermediate group is missing.
    std::string partial;
    std::istringstream ss(obj);
    std::string part;
    while (std::getline(ss, part, '/')) {
      if (part.empty()) continue;
      partial += "/" + part;
      if (H5Lexists(file, partial.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    return true;
  }

  std::vector<hsize_t> dims(hid_t dset, const std::string& name) const {
    Handle space(H5Dget_space(dset), H5Sclose);
    if (!space.ok()) fail("cannot read the shape of " + name);
    const int nd = H5Sget_simple_extent_ndims(space);
    if (nd < 0) fail("cannot read the shape of " + name);
    std::vector<hsize_t> d(static_cast<std::size_t>(nd));
    if (nd > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
    return d;
  }

  // Reads a whole numeric dataset (converted to `mem_type`) after checking its rank and trailing extents.
  template <class T>
  std::vector<T> read(const std::string& name, hid_t mem_type, const std::vector<long>& expect_shape,
                      std::vector<hsize_t>* shape_out = nullptr) const {
    if (!exists(name)) fail("missing dataset " + name);
    Handle d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) fail("cannot open dataset " + name);
    auto sh = dims(d, name);
    if (sh.size() != expect_shape.size())
      fail(name + " has rank " + std::to_string(sh.size()) + ", expected " + std::to_string(expect_shape.size()));
    std::size_t count = 1;
    for (std::size_t k = 0; k < sh.size(); ++k) {
      if (expect_shape[k] >= 0 && sh[k] != static_cast<hsize_t>(expect_shape[k]))
        fail(name + " has extent " + std::to_string(sh[k]) + " in dimension " + std::to_string(k) + ", expected " +
             std::to_string(expect_shape[k]));
      count *= sh[k];
    }
    std::vector<T> out(count);
    if (count > 0 && H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
      fail("cannot read dataset " + name + " (file truncated or corrupt?)");
    if (shape_out) *shape_out = sh;
    return out;
  }

  // Last frame of a [F][N][3] time series.
  std::vector<double> read_last_frame(const std::string& name, std::size_t& n_out) const {
    if (!exists(name)) fail("missing dataset " + name);
    Handle d(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.ok()) fail("cannot open dataset " + name);
    auto sh = dims(d, name);
    if (sh.size() != 3 || sh[2] != 3 || sh[0] == 0) fail(name + " must have shape [F][N][3] with F >= 1");
    n_out = static_cast<std::size_t>(sh[1]);
    std::vector<double> out(n_out * 3);
    if (n_out == 0) return out;
    Handle fspace(H5Dget_space(d), H5Sclose);
    const hsize_t start[3] = {sh[0] - 1, 0, 0};
    const hsize_t count[3] = {1, sh[1], 3};
    const hsize_t mdim[1] = {n_out * 3};
    Handle mspace(H5Screate_simple(1, mdim, nullptr), H5Sclose);
    if (H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr) < 0 ||
        H5Dread(d, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, out.data()) < 0)
      fail("cannot read the last frame of " + name + " (file truncated or corrupt?)");
    return out;
  }

  bool has_attr(const std::string& obj, const std::string& attr) const {
    return exists(obj) && H5Aexists_by_name(file, obj.c_str(), attr.c_str(), H5P_DEFAULT) > 0;
  }

  // String attributes may be stored fixed-length or variable-length; both are accepted.
  std::string string_attr(const std::string& obj, const std::string& attr) const {
    if (!has_attr(obj, attr)) fail("missing attribute " + attr + " of " + obj);
    Handle a(H5Aopen_by_name(file, obj.c_str(), attr.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!a.ok()) fail("cannot open attribute " + attr + " of " + obj);
    Handle t(H5Aget_type(a), H5Tclose);
    if (H5Tget_class(t) != H5T_STRING) fail("attribute " + attr + " of " + obj + " is not a string");
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    if (H5Tis_variable_str(t) > 0) {
      H5Tset_size(mem, H5T_VARIABLE);
      char* s = nullptr;
      if (H5Aread(a, mem, &s) < 0) fail("cannot read attribute " + attr + " of " + obj);
      std::string out = s ? s : "";
      if (s) H5free_memory(s);
      return out;
    }
    const std::size_t n = H5Tget_size(t);
    H5Tset_size(mem, n);
    std::string buf(n, '\0');
    if (H5Aread(a, mem, buf.data()) < 0) fail("cannot read attribute " + attr + " of " + obj);
    while (!buf.empty() && buf.back() == '\0') buf.pop_back();
    return buf;
  }

  template <class T>
  std::optional<T> scalar_attr(const std::string& obj, const std::string& attr, hid_t mem_type) const {
    if (!has_attr(obj, attr)) return std::nullopt;
    Handle a(H5Aopen_by_name(file, obj.c_str(), attr.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    Handle t(H5Aget_type(a), H5Tclose);
    const auto cls = H5Tget_class(t);
    if (cls != H5T_FLOAT && cls != H5T_INTEGER) fail("attribute " + attr + " of " + obj + " is not numeric");
    T v{};
    if (H5Aread(a, mem_type, &v) < 0) fail("cannot read attribute " + attr + " of " + obj);
    return v;
  }
};

double number_or(const toml::value& root, const char* section, const char* key, double def, const std::string& where,
                 bool* present = nullptr) {
  if (present) *present = false;
  if (!root.is_table() || !root.contains(section)) return def;
  const auto& sec = root.at(section);
  if (!sec.is_table() || !sec.contains(key)) return def;
  const auto& v = sec.at(key);
  if (present) *present = true;
  if (v.is_floating()) return v.as_floating();
  if (v.is_integer()) return static_cast<double>(v.as_integer());
  throw InputError(where + ": scene key " + std::string(section) + "." + key + " is not a number");
}

}  // namespace

SceneParams parse_scene(const std::string& toml_text, const std::string& where) {
  toml::value root;
  try {
    std::istringstream in(toml_text);
    root = toml::parse(in, where + ":/parameters/scene");
  } catch (const std::exception& e) {
    throw InputError(where + ": the /parameters attribute scene is not valid TOML");
  }
  SceneParams p;
  // Defaults are the simulator's documented ones (README "Scene file"); a resolved scene normally has them all.
  p.n = static_cast<std::int64_t>(number_or(root, "packing", "n", 2000, where));
  p.phi_initial = number_or(root, "packing", "phi_initial", 0.13, where);
  p.seed = static_cast<std::int64_t>(number_or(root, "packing", "seed", 1, where));
  p.kn = number_or(root, "contact", "kn", 2e5, where);
  p.mu = number_or(root, "contact", "mu", 0.5, where);
  bool has_gamma = false, has_eps = false;
  const double gamma = number_or(root, "contact", "gamma_n", 0, where, &has_gamma);
  const double eps = number_or(root, "contact", "restitution", 0.88, where, &has_eps);
  if (has_eps || !has_gamma) p.restitution = eps;
  if (has_gamma) {
    p.gamma_n = gamma;
  } else {
    // Eqs. 4-5 with m_eff = m/2, as the simulator documents; only used when the file lacks the gamma_n attribute.
    const double l = std::log(eps);
    p.gamma_n = -2.0 * l * std::sqrt(2.0 * p.kn) / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
  }
  p.cell = {20, 20};
  p.law = "hooke";
  if (root.is_table() && root.contains("packing") && root.at("packing").contains("cell")) {
    const auto& c = root.at("packing").at("cell");
    if (!c.is_array() || c.as_array().size() != 2) throw InputError(where + ": scene key packing.cell is not [Lx, Ly]");
    for (std::size_t k = 0; k < 2; ++k) {
      const auto& e = c.as_array()[k];
      if (e.is_floating()) p.cell[k] = e.as_floating();
      else if (e.is_integer()) p.cell[k] = static_cast<double>(e.as_integer());
      else throw InputError(where + ": scene key packing.cell is not numeric");
    }
  }
  if (root.is_table() && root.contains("contact") && root.at("contact").contains("law")) {
    const auto& l = root.at("contact").at("law");
    if (!l.is_string()) throw InputError(where + ": scene key contact.law is not a string");
    p.law = l.as_string().str;
  }
  return p;
}

Packing read_packing(const std::string& path, std::vector<Frame>* frames) {
  // HDF5 prints its own error stack by default; we report one sentence instead.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": not a regular file");
  Packing pk;
  pk.path = path;
  pk.sha256 = sha256_file(path);
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path + ": not an HDF5 file (corrupt or wrong format)");
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw InputError(path + ": HDF5 file cannot be opened (truncated or corrupt)");
  Reader r{path, file};

  if (!r.exists("/h5md")) r.fail("no /h5md group: not an H5MD file of the simulator");
  if (!r.exists("/parameters")) r.fail("no /parameters group: not an output of the simulator");
  const std::string schema = r.string_attr("/parameters", "schema");
  if (schema != "silbert-dem/1") r.fail("schema is '" + schema + "', expected 'silbert-dem/1'");

  pk.scene_text = r.string_attr("/parameters", "scene");
  if (r.has_attr("/parameters", "scene_sha256")) pk.scene_sha256 = r.string_attr("/parameters", "scene_sha256");
  pk.params = parse_scene(pk.scene_text, path);
  if (auto g = r.scalar_attr<double>("/parameters", "gamma_n", H5T_NATIVE_DOUBLE)) pk.params.gamma_n = *g;
  if (auto s = r.scalar_attr<long long>("/parameters", "seed", H5T_NATIVE_LLONG)) pk.params.seed = *s;

  const auto edges = r.read<double>("/particles/grains/box/edges", H5T_NATIVE_DOUBLE, {3});
  pk.lx = edges[0];
  pk.ly = edges[1];
  if (!(std::isfinite(pk.lx) && std::isfinite(pk.ly) && pk.lx > 0 && pk.ly > 0))
    r.fail("box edges L_x, L_y must be positive");

  std::size_t n = 0;
  const auto pos = r.read_last_frame("/particles/grains/position/value", n);
  if (n == 0) r.fail("the packing has no grains");
  pk.grains.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    pk.grains[k] = {pos[3 * k], pos[3 * k + 1], pos[3 * k + 2]};
    if (!(std::isfinite(pos[3 * k]) && std::isfinite(pos[3 * k + 1]) && std::isfinite(pos[3 * k + 2])))
      r.fail("grain " + std::to_string(k) + " has a non-finite position");
  }
  pk.grain_diameter = r.read<double>("/particles/grains/diameter", H5T_NATIVE_DOUBLE, {static_cast<long>(n)});
  if (frames) {
    std::vector<hsize_t> fsh;
    const auto all =
        r.read<double>("/particles/grains/position/value", H5T_NATIVE_DOUBLE, {-1, static_cast<long>(n), 3}, &fsh);
    const long nf = static_cast<long>(fsh[0]);
    const auto fstep = r.read<long long>("/particles/grains/position/step", H5T_NATIVE_LLONG, {nf});
    const auto ftime = r.read<double>("/particles/grains/position/time", H5T_NATIVE_DOUBLE, {nf});
    frames->assign(static_cast<std::size_t>(nf), Frame{});
    for (std::size_t f = 0; f < static_cast<std::size_t>(nf); ++f) {
      auto& fr = (*frames)[f];
      fr.step = fstep[f];
      fr.time = ftime[f];
      if (!std::isfinite(fr.time)) r.fail("frame " + std::to_string(f) + " has a non-finite time");
      fr.grains.resize(n);
      for (std::size_t k = 0; k < n; ++k) {
        const double* q = &all[3 * (f * n + k)];
        if (!(std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2])))
          r.fail("grain " + std::to_string(k) + " has a non-finite position in frame " + std::to_string(f));
        fr.grains[k] = {q[0], q[1], q[2]};
      }
    }
  }

  std::vector<hsize_t> bsh;
  const auto bed = r.read<double>("/particles/bed/position", H5T_NATIVE_DOUBLE, {-1, 3}, &bsh);
  const std::size_t nb = bsh[0];
  pk.bed.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) pk.bed[k] = {bed[3 * k], bed[3 * k + 1], bed[3 * k + 2]};
  pk.bed_diameter = r.read<double>("/particles/bed/diameter", H5T_NATIVE_DOUBLE, {static_cast<long>(nb)});
  for (double d : pk.grain_diameter)
    if (!(d > 0 && std::isfinite(d))) r.fail("a grain diameter is not positive");
  for (double d : pk.bed_diameter)
    if (!(d > 0 && std::isfinite(d))) r.fail("a bed diameter is not positive");

  std::vector<hsize_t> csh;
  const auto pairs = r.read<long long>("/contacts/pairs", H5T_NATIVE_LLONG, {-1, 2}, &csh);
  const long m = static_cast<long>(csh[0]);
  const auto overlap = r.read<double>("/contacts/overlap", H5T_NATIVE_DOUBLE, {m});
  const auto fn = r.read<double>("/contacts/normal_force", H5T_NATIVE_DOUBLE, {m});
  const auto ft = r.read<double>("/contacts/tangential_force", H5T_NATIVE_DOUBLE, {m, 3});
  const long long total = static_cast<long long>(n + nb);
  pk.contacts.resize(static_cast<std::size_t>(m));
  for (std::size_t k = 0; k < static_cast<std::size_t>(m); ++k) {
    auto& c = pk.contacts[k];
    c.i = pairs[2 * k];
    c.j = pairs[2 * k + 1];
    if (c.i < 0 || c.j < 0 || c.i >= total || c.j >= total || c.i == c.j)
      r.fail("/contacts/pairs row " + std::to_string(k) + " refers to a sphere that does not exist");
    c.overlap = overlap[k];
    c.normal_force = fn[k];
    c.tangential_force = {ft[3 * k], ft[3 * k + 1], ft[3 * k + 2]};
  }
  return pk;
}

}  // namespace silbert::analysis
