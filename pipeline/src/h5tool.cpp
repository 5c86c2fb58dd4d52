// h5tool -- small reader of settle's HDF5 output (README "Output layout") for the pipeline.
//
//   h5tool info RUN.h5                       scalar attributes of /parameters (and the sizes) as one JSON object
//   h5tool observables RUN.h5                table: step time kinetic_energy contacts max_overlap
//   h5tool lammps RUN.h5 -o OUT [--frames last|all]
//                                            LAMMPS text dump (ITEM: ATOMS id type x y z vx vy vz radius);
//                                            type 1 = grain, type 2 = frozen bed sphere. OVITO opens it.
//   h5tool xdmf RUN.h5 -o OUT.xdmf           XDMF 3 file beside the HDF5 that points into it (ParaView):
//                                            grains of every stored frame as a temporal collection, plus the bed
//
// It reads the file only through the documented layout, never the simulator's code.
#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

struct H5File {
  hid_t id = -1;
  explicit H5File(const std::string& path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) throw std::runtime_error("cannot open " + path + " as HDF5");
  }
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
};

bool exists(hid_t f, const std::string& path) {
  // check every component so that a missing parent is not an error
  std::string cur;
  size_t pos = 1;
  while (pos <= path.size()) {
    size_t next = path.find('/', pos);
    if (next == std::string::npos) next = path.size();
    cur = path.substr(0, next);
    if (H5Lexists(f, cur.c_str(), H5P_DEFAULT) <= 0) return false;
    pos = next + 1;
  }
  return true;
}

std::vector<hsize_t> dims_of(hid_t f, const std::string& path) {
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("missing dataset " + path);
  hid_t s = H5Dget_space(d);
  int nd = H5Sget_simple_extent_ndims(s);
  std::vector<hsize_t> dims(static_cast<size_t>(nd > 0 ? nd : 0));
  if (nd > 0) H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  H5Sclose(s);
  H5Dclose(d);
  return dims;
}

template <class T>
std::vector<T> read_all(hid_t f, const std::string& path, hid_t memtype) {
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("missing dataset " + path);
  hid_t s = H5Dget_space(d);
  hssize_t n = H5Sget_simple_extent_npoints(s);
  std::vector<T> v(static_cast<size_t>(n));
  if (n > 0 && H5Dread(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    throw std::runtime_error("cannot read " + path);
  H5Sclose(s);
  H5Dclose(d);
  return v;
}

std::vector<double> read_d(hid_t f, const std::string& p) { return read_all<double>(f, p, H5T_NATIVE_DOUBLE); }
std::vector<long long> read_i(hid_t f, const std::string& p) { return read_all<long long>(f, p, H5T_NATIVE_LLONG); }

// one frame [N][3] of a [F][N][3] dataset
std::vector<double> read_frame(hid_t f, const std::string& path, hsize_t frame) {
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("missing dataset " + path);
  hid_t s = H5Dget_space(d);
  hsize_t dims[3];
  if (H5Sget_simple_extent_ndims(s) != 3) throw std::runtime_error(path + " is not [F][N][3]");
  H5Sget_simple_extent_dims(s, dims, nullptr);
  hsize_t start[3] = {frame, 0, 0}, count[3] = {1, dims[1], dims[2]};
  H5Sselect_hyperslab(s, H5S_SELECT_SET, start, nullptr, count, nullptr);
  hid_t m = H5Screate_simple(3, count, nullptr);
  std::vector<double> v(dims[1] * dims[2]);
  if (H5Dread(d, H5T_NATIVE_DOUBLE, m, s, H5P_DEFAULT, v.data()) < 0) throw std::runtime_error("cannot read " + path);
  H5Sclose(m);
  H5Sclose(s);
  H5Dclose(d);
  return v;
}

herr_t attr_cb(hid_t loc, const char* name, const H5A_info_t*, void* op) {
  auto& j = *static_cast<nlohmann::json*>(op);
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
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
  H5File f(path);
  nlohmann::json j = nlohmann::json::object();
  hid_t g = H5Gopen2(f.id, "/parameters", H5P_DEFAULT);
  if (g < 0) throw std::runtime_error(path + ": no /parameters group (not a settle file?)");
  hsize_t idx = 0;
  H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, attr_cb, &j);
  H5Gclose(g);
  j.erase("scene");  // the resolved scene is in runs/<sha>/scene.toml
  auto pd = dims_of(f.id, "/particles/grains/position/value");
  j["frames"] = pd.size() == 3 ? pd[0] : 0;
  j["n_grains"] = pd.size() == 3 ? pd[1] : 0;
  j["n_bed"] = exists(f.id, "/particles/bed/position") ? dims_of(f.id, "/particles/bed/position")[0] : 0;
  j["n_contacts"] = exists(f.id, "/contacts/pairs") ? dims_of(f.id, "/contacts/pairs")[0] : 0;
  j["file"] = path;
  std::cout << j.dump() << "\n";
  return 0;
}

int cmd_observables(const std::string& path) {
  H5File f(path);
  auto step = read_i(f.id, "/observables/kinetic_energy/step");
  auto time = read_d(f.id, "/observables/kinetic_energy/time");
  auto ke = read_d(f.id, "/observables/kinetic_energy/value");
  auto nc = read_i(f.id, "/observables/contacts/value");
  auto mo = read_d(f.id, "/observables/max_overlap/value");
  std::printf("# %s: step time kinetic_energy(mgd/grain) contacts(pairs) max_overlap(d)\n", path.c_str());
  for (size_t i = 0; i < step.size(); ++i)
    std::printf("%lld %.9g %.6e %lld %.6e\n", step[i], i < time.size() ? time[i] : 0.0, i < ke.size() ? ke[i] : 0.0,
                i < nc.size() ? nc[i] : 0LL, i < mo.size() ? mo[i] : 0.0);
  return 0;
}

int cmd_lammps(const std::string& path, const std::string& out, bool all) {
  H5File f(path);
  auto pd = dims_of(f.id, "/particles/grains/position/value");
  if (pd.size() != 3) throw std::runtime_error("bad /particles/grains/position/value");
  const hsize_t F = pd[0], N = pd[1];
  auto steps = read_i(f.id, "/particles/grains/position/step");
  auto edges = read_d(f.id, "/particles/grains/box/edges");
  auto diam = read_d(f.id, "/particles/grains/diameter");
  std::vector<double> bed, bdiam;
  if (exists(f.id, "/particles/bed/position")) {
    bed = read_d(f.id, "/particles/bed/position");
    bdiam = read_d(f.id, "/particles/bed/diameter");
  }
  const size_t Nb = bdiam.size();
  bool vel = exists(f.id, "/particles/grains/velocity/value");
  std::ofstream o(out);
  if (!o) throw std::runtime_error("cannot write " + out);
  o.precision(10);
  for (hsize_t fr = all ? 0 : F - 1; fr < F; ++fr) {
    auto x = read_frame(f.id, "/particles/grains/position/value", fr);
    std::vector<double> v(N * 3, 0.0);
    if (vel) v = read_frame(f.id, "/particles/grains/velocity/value", fr);
    double zlo = 0, zhi = edges.size() > 2 ? edges[2] : 1.0;
    for (hsize_t i = 0; i < N; ++i) {
      zlo = std::min(zlo, x[i * 3 + 2] - 0.5);
      zhi = std::max(zhi, x[i * 3 + 2] + 0.5);
    }
    for (size_t b = 0; b < Nb; ++b) zlo = std::min(zlo, bed[b * 3 + 2] - 0.5);
    o << "ITEM: TIMESTEP\n" << (fr < steps.size() ? steps[fr] : 0) << "\n";
    o << "ITEM: NUMBER OF ATOMS\n" << N + Nb << "\n";
    o << "ITEM: BOX BOUNDS pp pp ff\n0 " << edges[0] << "\n0 " << edges[1] << "\n" << zlo << " " << zhi << "\n";
    o << "ITEM: ATOMS id type x y z vx vy vz radius\n";
    for (hsize_t i = 0; i < N; ++i)
      o << i + 1 << " 1 " << x[i * 3] << " " << x[i * 3 + 1] << " " << x[i * 3 + 2] << " " << v[i * 3] << " "
        << v[i * 3 + 1] << " " << v[i * 3 + 2] << " " << 0.5 * (i < diam.size() ? diam[i] : 1.0) << "\n";
    for (size_t b = 0; b < Nb; ++b)
      o << N + b + 1 << " 2 " << bed[b * 3] << " " << bed[b * 3 + 1] << " " << bed[b * 3 + 2] << " 0 0 0 "
        << 0.5 * bdiam[b] << "\n";
  }
  return 0;
}

int cmd_xdmf(const std::string& path, const std::string& out) {
  H5File f(path);
  auto pd = dims_of(f.id, "/particles/grains/position/value");
  if (pd.size() != 3) throw std::runtime_error("bad /particles/grains/position/value");
  const hsize_t F = pd[0], N = pd[1];
  auto times = read_d(f.id, "/particles/grains/position/time");
  bool vel = exists(f.id, "/particles/grains/velocity/value");
  bool bed = exists(f.id, "/particles/bed/position");
  hsize_t Nb = bed ? dims_of(f.id, "/particles/bed/position")[0] : 0;
  // the XDMF refers to the HDF5 by its name relative to the XDMF file (they sit side by side)
  std::string h5 = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
  std::ofstream o(out);
  if (!o) throw std::runtime_error("cannot write " + out);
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
  for (hsize_t fr = 0; fr < F; ++fr) {
    o << "      <Grid Name=\"frame" << fr << "\" GridType=\"Uniform\">\n"
      << "        <Time Value=\"" << (fr < times.size() ? times[fr] : double(fr)) << "\"/>\n"
      << "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << N << "\"/>\n"
      << "        <Geometry GeometryType=\"XYZ\">\n"
      << "          <DataItem ItemType=\"HyperSlab\" Dimensions=\"" << N << " 3\" Type=\"HyperSlab\">\n"
      << "            <DataItem Dimensions=\"3 3\" Format=\"XML\">" << fr << " 0 0  1 1 1  1 " << N << " 3</DataItem>\n"
      << "            <DataItem Dimensions=\"" << F << " " << N
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
      << ":/particles/grains/position/value</DataItem>\n"
      << "          </DataItem>\n        </Geometry>\n";
    if (vel) slab("/particles/grains/velocity/value", fr, "velocity");
    o << "        <Attribute Name=\"diameter\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << "          <DataItem Dimensions=\"" << N << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
      << ":/particles/grains/diameter</DataItem>\n        </Attribute>\n      </Grid>\n";
  }
  o << "    </Grid>\n";
  if (bed) {
    o << "    <Grid Name=\"bed\" GridType=\"Uniform\">\n"
      << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << Nb << "\"/>\n"
      << "      <Geometry GeometryType=\"XYZ\">\n"
      << "        <DataItem Dimensions=\"" << Nb << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
      << ":/particles/bed/position</DataItem>\n      </Geometry>\n"
      << "      <Attribute Name=\"diameter\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << "        <DataItem Dimensions=\"" << Nb << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5
      << ":/particles/bed/diameter</DataItem>\n      </Attribute>\n    </Grid>\n";
  }
  o << "  </Domain>\n</Xdmf>\n";
  return 0;
}

int usage() {
  std::cerr << "usage: h5tool info RUN.h5 | observables RUN.h5 | lammps RUN.h5 -o OUT [--frames last|all] |"
               " xdmf RUN.h5 -o OUT.xdmf\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> a(argv + 1, argv + argc);
  if (a.size() < 2) return usage();
  std::string out, frames = "last";
  for (size_t i = 2; i < a.size(); ++i) {
    if (a[i] == "-o" && i + 1 < a.size()) out = a[++i];
    else if (a[i] == "--frames" && i + 1 < a.size()) frames = a[++i];
    else return usage();
  }
  try {
    if (a[0] == "info") return cmd_info(a[1]);
    if (a[0] == "observables") return cmd_observables(a[1]);
    if (a[0] == "lammps") {
      if (out.empty() || (frames != "last" && frames != "all")) return usage();
      return cmd_lammps(a[1], out, frames == "all");
    }
    if (a[0] == "xdmf") {
      if (out.empty()) return usage();
      return cmd_xdmf(a[1], out);
    }
  } catch (const std::exception& e) {
    std::cerr << "h5tool: " << e.what() << "\n";
    return 1;
  }
  return usage();
}
