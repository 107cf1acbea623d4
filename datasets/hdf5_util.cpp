// HDF5 helpers (see hdf5_util.h).
#include "datasets/hdf5_util.h"

#include <vector>

#include "core/error.h"
#include "core/files.h"

namespace skyear::hdf5 {

H5Id CreateInMemory(const std::string& name) {
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (fapl < 0 || H5Pset_fapl_core(fapl, 1 << 20, 0) < 0) throw OutputError(name + ": cannot set up an in-memory HDF5 file");
  H5Id file(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose);
  if (file < 0) throw OutputError(name + ": cannot create an HDF5 file");
  const hid_t id = file.id;
  file.id = -1;  // ownership moves to the returned handle
  return H5Id(id, H5Fclose);
}

void WriteImageAndClose(H5Id& file, const std::string& out, const std::string& shown) {
  if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) throw OutputError(shown + ": cannot finish the HDF5 image");
  const ssize_t size = H5Fget_file_image(file, nullptr, 0);
  if (size <= 0) throw OutputError(shown + ": cannot size the HDF5 image");
  std::vector<char> image(static_cast<size_t>(size));
  if (H5Fget_file_image(file, image.data(), image.size()) != size) throw OutputError(shown + ": cannot copy the HDF5 image");
  if (file.Close() < 0) throw OutputError(shown + ": cannot close the in-memory HDF5 file");
  WriteBytes(out, image.data(), image.size(), shown, "the HDF5 image of " + std::to_string(image.size()) + " bytes");
}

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
