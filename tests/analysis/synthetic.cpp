#include "synthetic.hpp"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace synth {
namespace {

void check(herr_t rc, const char* what) {
  if (rc < 0) throw std::runtime_error(std::string("synthetic writer: ") + what);
}

hid_t group(hid_t parent, const char* name) {
  const hid_t g = H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) throw std::runtime_error(std::string("synthetic writer: group ") + name);
  return g;
}

void dataset(hid_t parent, const char* name, hid_t file_type, hid_t mem_type, std::vector<hsize_t> dims,
             const void* data) {
  const hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(parent, name, file_type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0) throw std::runtime_error(std::string("synthetic writer: dataset ") + name);
  hsize_t total = 1;
  for (auto e : dims) total *= e;
  if (total > 0) check(H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
  H5Dclose(d);
  H5Sclose(sp);
}

void doubles(hid_t parent, const char* name, std::vector<hsize_t> dims, const std::vector<double>& v) {
  dataset(parent, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(dims), v.data());
}
void int64s(hid_t parent, const char* name, std::vector<hsize_t> dims, const std::vector<long long>& v) {
  dataset(parent, name, H5T_STD_I64LE, H5T_NATIVE_LLONG, std::move(dims), v.data());
}

void string_attr(hid_t obj, const char* name, const std::string& value, bool fixed) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  if (fixed) H5Tset_size(t, std::max<std::size_t>(1, value.size()));
  else H5Tset_size(t, H5T_VARIABLE);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  if (fixed) {
    check(H5Awrite(a, t, value.c_str()), name);
  } else {
    const char* p = value.c_str();
    check(H5Awrite(a, t, &p), name);
  }
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

template <class T>
void scalar_attr(hid_t obj, const char* name, hid_t file_type, hid_t mem_type, T v) {
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, file_type, sp, H5P_DEFAULT, H5P_DEFAULT);
  check(H5Awrite(a, mem_type, &v), name);
  H5Aclose(a);
  H5Sclose(sp);
}

std::string scene_toml(const Spec& s, std::size_t n) {
  std::ostringstream t;
  t.precision(17);
  t << "[packing]\nn = " << n << "\ncell = [" << s.lx << ", " << s.ly << "]\nphi_initial = " << s.phi_initial
    << "\nseed = " << s.seed << "\ninitial_ke = 0.0\nbed_density = 1.1\n\n[contact]\nlaw = \"" << s.law
    << "\"\nkn = " << s.kn << "\nkt_over_kn = 0.2857142857142857\n";
  if (s.restitution) t << "restitution = " << *s.restitution << "\n";
  else t << "gamma_n = " << s.gamma_n << "\n";
  t << "gamma_t_over_gamma_n = 0.5\nmu = " << s.mu << "\n\n[run]\ndt_factor = 0.05\nke_stop = 1e-08\n";
  return t.str();
}

}  // namespace

std::vector<PairContact> brute_force_contacts(const Spec& s) {
  std::vector<Vec3> all = s.grains;
  all.insert(all.end(), s.bed.begin(), s.bed.end());
  const std::size_t n = s.grains.size();
  std::vector<PairContact> out;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      double dx = all[i].x - all[j].x, dy = all[i].y - all[j].y;
      const double dz = all[i].z - all[j].z;
      dx -= s.lx * std::round(dx / s.lx);
      dy -= s.ly * std::round(dy / s.ly);
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (r < s.diameter && r > 0)
        out.push_back(
            {static_cast<std::int64_t>(i), static_cast<std::int64_t>(j), s.diameter - r, {dx / r, dy / r, dz / r}});
    }
  return out;
}

std::vector<PairContact> write(const std::string& path, const Spec& s) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const auto contacts = brute_force_contacts(s);
  const std::size_t n = s.grains.size(), nb = s.bed.size(), m = contacts.size();
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("synthetic writer: cannot create " + path);

  if (s.h5md_group) {
    const hid_t h = group(f, "h5md");
    const hsize_t two = 2;
    const hid_t sp = H5Screate_simple(1, &two, nullptr);
    const hid_t a = H5Acreate2(h, "version", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    const int ver[2] = {1, 1};
    check(H5Awrite(a, H5T_NATIVE_INT, ver), "version");
    H5Aclose(a);
    H5Sclose(sp);
    const hid_t au = group(h, "author");
    string_attr(au, "name", "synthetic test packing", s.fixed_length_strings);
    H5Gclose(au);
    const hid_t cr = group(h, "creator");
    string_attr(cr, "name", "settle", s.fixed_length_strings);
    string_attr(cr, "version", "test", s.fixed_length_strings);
    H5Gclose(cr);
    H5Gclose(h);
  }

  const hid_t parts = group(f, "particles");
  const hid_t gr = group(parts, "grains");
  const hid_t box = group(gr, "box");
  scalar_attr<int>(box, "dimension", H5T_STD_I32LE, H5T_NATIVE_INT, 3);
  double top = 0;
  for (const auto& g : s.grains) top = std::max(top, g.z + 0.5 * s.diameter);
  doubles(box, "edges", {3}, {s.lx, s.ly, top});
  H5Gclose(box);

  // Frames: the earlier ones (default: a decoy shifted up by 100 d so that reading the wrong frame is caught), then
  // the packing itself.
  std::vector<std::vector<Vec3>> frames = s.earlier_frames;
  if (frames.empty()) {
    frames.push_back(s.grains);
    for (auto& g : frames.back()) g.z += 100.0;
  }
  frames.push_back(s.grains);
  const std::size_t nf = frames.size();
  std::vector<double> pos(nf * n * 3), zeros(nf * n * 3, 0.0);
  std::vector<long long> steps(nf);
  std::vector<double> times(nf);
  for (std::size_t fr = 0; fr < nf; ++fr) {
    if (frames[fr].size() != n) throw std::runtime_error("synthetic writer: a frame with the wrong number of grains");
    // Frame fr at step 1000 fr / (nf - 1), the last at step 1000 (the /contacts attrs), dt = 1.1e-4.
    steps[fr] = static_cast<long long>(1000 * fr / (nf - 1));
    times[fr] = 1.1e-4 * static_cast<double>(steps[fr]);
    for (std::size_t k = 0; k < n; ++k) {
      const auto& g = frames[fr][k];
      pos[3 * (fr * n + k)] = g.x - s.lx * std::floor(g.x / s.lx);
      pos[3 * (fr * n + k) + 1] = g.y - s.ly * std::floor(g.y / s.ly);
      pos[3 * (fr * n + k) + 2] = g.z;
    }
  }
  auto series = [&](const char* name, const std::vector<double>& v) {
    const hid_t g = group(gr, name);
    doubles(g, "value", {nf, n, 3}, v);
    int64s(g, "step", {nf}, steps);
    doubles(g, "time", {nf}, times);
    H5Gclose(g);
  };
  series("position", pos);
  series("velocity", zeros);
  if (s.mu > 0) series("angular_velocity", zeros);
  doubles(gr, "diameter", {n}, std::vector<double>(n, s.diameter));
  H5Gclose(gr);
  const hid_t bed = group(parts, "bed");
  std::vector<double> bp;
  for (const auto& b : s.bed)
    bp.insert(bp.end(), {b.x - s.lx * std::floor(b.x / s.lx), b.y - s.ly * std::floor(b.y / s.ly), b.z});
  doubles(bed, "position", {nb, 3}, bp);
  doubles(bed, "diameter", {nb}, std::vector<double>(nb, s.diameter));
  H5Gclose(bed);
  H5Gclose(parts);

  const hid_t c = group(f, "contacts");
  std::vector<long long> pairs;
  std::vector<double> ov, nv, fn, ft, ds;
  for (std::size_t k = 0; k < m; ++k) {
    const auto& p = contacts[k];
    pairs.push_back(p.i);
    pairs.push_back(p.j);
    ov.push_back(p.overlap);
    nv.insert(nv.end(), {p.n.x, p.n.y, p.n.z});
    const double f_n = s.kn * p.overlap;
    fn.push_back(f_n);
    // A tangential direction perpendicular to n: n × e, with e the axis least aligned with n.
    Vec3 e = std::abs(p.n.x) < 0.5 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    Vec3 t{p.n.y * e.z - p.n.z * e.y, p.n.z * e.x - p.n.x * e.z, p.n.x * e.y - p.n.y * e.x};
    const double tl = std::sqrt(t.x * t.x + t.y * t.y + t.z * t.z);
    const double mag = s.mu > 0 ? s.zeta(k) * s.mu * f_n : 0.0;
    ft.insert(ft.end(), {mag * t.x / tl, mag * t.y / tl, mag * t.z / tl});
    ds.insert(ds.end(), {0.0, 0.0, 0.0});
  }
  int64s(c, "pairs", {m, 2}, pairs);
  doubles(c, "overlap", {m}, ov);
  doubles(c, "normal_vector", {m, 3}, nv);
  doubles(c, "normal_force", {m}, fn);
  doubles(c, "tangential_force", {m, 3}, ft);
  if (s.mu > 0) doubles(c, "tangential_displacement", {m, 3}, ds);
  scalar_attr<long long>(c, "step", H5T_STD_I64LE, H5T_NATIVE_LLONG, 1000);
  scalar_attr<double>(c, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 0.11);
  H5Gclose(c);

  const hid_t obs = group(f, "observables");
  const hid_t ke = group(obs, "kinetic_energy");
  doubles(ke, "value", {2}, {1.0, 1e-9});
  int64s(ke, "step", {2}, {0, 1000});
  doubles(ke, "time", {2}, {0.0, 0.11});
  H5Gclose(ke);
  H5Gclose(obs);

  const hid_t par = group(f, "parameters");
  string_attr(par, "scene", scene_toml(s, n), s.fixed_length_strings);
  string_attr(par, "scene_sha256", "0000", s.fixed_length_strings);
  string_attr(par, "schema", s.schema, s.fixed_length_strings);
  string_attr(par, "git_commit", "synthetic", s.fixed_length_strings);
  string_attr(par, "stop_reason", "ke_stop", s.fixed_length_strings);
  string_attr(par, "unit_length", "d", s.fixed_length_strings);
  string_attr(par, "unit_mass", "m", s.fixed_length_strings);
  string_attr(par, "unit_time", "sqrt(d/g)", s.fixed_length_strings);
  scalar_attr<long long>(par, "seed", H5T_STD_I64LE, H5T_NATIVE_LLONG, s.seed);
  scalar_attr<long long>(par, "steps", H5T_STD_I64LE, H5T_NATIVE_LLONG, 1000);
  scalar_attr<int>(par, "threads", H5T_STD_I32LE, H5T_NATIVE_INT, 1);
  scalar_attr<int>(par, "git_dirty", H5T_STD_I32LE, H5T_NATIVE_INT, 0);
  scalar_attr<double>(par, "gamma_n", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.gamma_n);
  scalar_attr<double>(par, "wall_seconds", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 0.0);
  H5Gclose(par);
  check(H5Fclose(f), "close");
  return contacts;
}

Spec small_fcc(double mu, double kn) {
  Spec s;
  double lx = 0;
  auto all = fcc(4, 21, 0.999, 0.5, lx);
  s.bed.assign(all.begin(), all.begin() + 32);
  s.grains.assign(all.begin() + 32, all.end());
  s.lx = s.ly = lx;
  s.mu = mu;
  s.kn = kn;
  return s;
}

std::vector<Vec3> fcc(int m, int layers, double a, double z0, double& lx) {
  // Conventional cube side c = √2 a; layer L at height z0 + L c/2 holds (0,0),(c/2,c/2) per cube, shifted by
  // (c/2, 0) on odd layers.
  const double c = std::sqrt(2.0) * a;
  lx = m * c;
  std::vector<Vec3> out;
  for (int L = 0; L < layers; ++L)
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) {
        const double off = (L % 2) * 0.5 * c;
        out.push_back({i * c + off, j * c, z0 + L * 0.5 * c});
        out.push_back({i * c + 0.5 * c + off, j * c + 0.5 * c, z0 + L * 0.5 * c});
      }
  return out;
}

std::vector<Vec3> simple_cubic(int m, int layers, double a, double z0, double& lx) {
  lx = m * a;
  std::vector<Vec3> out;
  for (int L = 0; L < layers; ++L)
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) out.push_back({i * a, j * a, z0 + L * a});
  return out;
}

std::vector<Vec3> square_bed(double lx, double ly, double a, double z) {
  std::vector<Vec3> out;
  const int nx = static_cast<int>(std::floor(lx / a + 1e-9)), ny = static_cast<int>(std::floor(ly / a + 1e-9));
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) out.push_back({(i + 0.5) * lx / nx, (j + 0.5) * ly / ny, z});
  return out;
}

std::vector<Vec3> ideal_gas(std::size_t n, double lx, double ly, double z0, double z1, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> out(n);
  for (auto& p : out) p = {u(rng) * lx, u(rng) * ly, z0 + u(rng) * (z1 - z0)};
  return out;
}

namespace {
// The scratch directory of this test process, removed when the process exits.
struct ScratchDir {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("silbert_analysis_test_" + std::to_string(::getpid()));
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};
}  // namespace

std::string temp_path(const std::string& stem) {
  static std::atomic<int> counter{0};
  static ScratchDir scratch;
  const auto& dir = scratch.dir;
  std::filesystem::create_directories(dir);
  return (dir / (stem + "_" + std::to_string(counter++))).string();
}

double phi_by_quadrature(const std::vector<Vec3>& g, double area, double a, double b) {
  double v = 0;
  for (const auto& p : g) {
    const double lo = std::max(a, p.z - 0.5), hi = std::min(b, p.z + 0.5);
    if (hi <= lo) continue;
    const int n = 100;
    const double h = (hi - lo) / n;
    auto A = [&](double z) { return std::numbers::pi * std::max(0.0, 0.25 - (z - p.z) * (z - p.z)); };
    double s = A(lo) + A(hi);
    for (int k = 1; k < n; ++k) s += (k % 2 ? 4 : 2) * A(lo + k * h);
    v += s * h / 3;
  }
  return v / (area * (b - a));
}

}  // namespace synth
