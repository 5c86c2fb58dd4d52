// Byte-level comparison of every dataset of two HDF5 files (tests only).
#pragma once
#include <hdf5.h>

#include <map>
#include <string>
#include <vector>

namespace dem::test {

inline std::map<std::string, std::vector<char>> dataset_bytes(const std::string& path) {
  std::map<std::string, std::vector<char>> out;
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  struct Ctx {
    hid_t f;
    std::map<std::string, std::vector<char>>* out;
  } ctx{f, &out};
  H5Ovisit(
      f, H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        if (info->type != H5O_TYPE_DATASET) return 0;
        auto* c = static_cast<Ctx*>(data);
        hid_t ds = H5Dopen2(c->f, name, H5P_DEFAULT);
        hid_t type = H5Dget_type(ds);
        hid_t space = H5Dget_space(ds);
        const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) * H5Tget_size(type);
        std::vector<char> buf(n);
        if (n) H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
        (*c->out)[name] = std::move(buf);
        H5Sclose(space);
        H5Tclose(type);
        H5Dclose(ds);
        return 0;
      },
      &ctx);
  H5Fclose(f);
  return out;
}

// The raw bytes of every attribute of the object at `object` (e.g. "/parameters"), read in its file type.
inline std::map<std::string, std::vector<char>> attribute_bytes(const std::string& path, const std::string& object) {
  std::map<std::string, std::vector<char>> out;
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  hid_t obj = H5Oopen(f, object.c_str(), H5P_DEFAULT);
  if (obj >= 0) {
    H5Aiterate2(
        obj, H5_INDEX_NAME, H5_ITER_INC, nullptr,
        [](hid_t loc, const char* name, const H5A_info_t*, void* data) -> herr_t {
          hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
          hid_t type = H5Aget_type(a);
          hid_t space = H5Aget_space(a);
          const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) * H5Tget_size(type);
          std::vector<char> buf(n);
          if (n) H5Aread(a, type, buf.data());
          (*static_cast<std::map<std::string, std::vector<char>>*>(data))[name] = std::move(buf);
          H5Sclose(space);
          H5Tclose(type);
          H5Aclose(a);
          return 0;
        },
        &out);
    H5Oclose(obj);
  }
  H5Fclose(f);
  return out;
}

}  // namespace dem::test
