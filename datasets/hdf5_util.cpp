// HDF5 helpers (see hdf5_util.h).
#include "datasets/hdf5_util.h"

#include "core/error.h"

namespace skyear::hdf5 {

void Check(herr_t status, const std::string& what) {
  if (status < 0) throw OutputError("HDF5: " + what);
}

void WriteAttr(hid_t obj, const char* name, double v) {
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id attr(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  Check(H5Awrite(attr, H5T_NATIVE_DOUBLE, &v), std::string("write attribute ") + name);
}

void WriteAttr(hid_t obj, const char* name, int64_t v) {
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id attr(H5Acreate2(obj, name, H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  Check(H5Awrite(attr, H5T_NATIVE_INT64, &v), std::string("write attribute ") + name);
}

void WriteAttr(hid_t obj, const char* name, const std::string& v) {
  // Variable-length UTF-8, so h5py returns str rather than bytes.
  H5Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id attr(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* data = v.c_str();
  Check(H5Awrite(attr, type, &data), std::string("write attribute ") + name);
}

namespace {

template <class T>
void Write(hid_t file, const char* name, const std::vector<T>& values, hid_t file_type, hid_t mem_type) {
  const hsize_t dims[1] = {static_cast<hsize_t>(values.size())};
  H5Id space(H5Screate_simple(1, dims, nullptr), H5Sclose);
  H5Id dset(H5Dcreate2(file, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (dset < 0) throw OutputError(std::string("HDF5: cannot create ") + name);
  if (!values.empty()) Check(H5Dwrite(dset, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), std::string("write ") + name);
}

}  // namespace

void WriteVector(hid_t file, const char* name, const std::vector<double>& values) {
  Write(file, name, values, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
}

void WriteVector(hid_t file, const char* name, const std::vector<int64_t>& values) {
  Write(file, name, values, H5T_STD_I64LE, H5T_NATIVE_INT64);
}

}  // namespace skyear::hdf5
