// Small helpers over the HDF5 C API shared by the files the toolkit writes for h5py users
// (feature stores, calibration scores): RAII identifiers, scalar attributes, 1-D datasets.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace skyear::hdf5 {

// RAII for HDF5 identifiers.
struct H5Id {
  hid_t id;
  herr_t (*close)(hid_t);
  H5Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~H5Id() {
    if (id >= 0) close(id);
  }
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  operator hid_t() const { return id; }
};

// Throws OutputError("HDF5: what") when status < 0.
void Check(herr_t status, const std::string& what);

void WriteAttr(hid_t obj, const char* name, double v);
void WriteAttr(hid_t obj, const char* name, int64_t v);
void WriteAttr(hid_t obj, const char* name, const std::string& v);  // variable-length UTF-8

// 1-D datasets (little-endian on disk).
void WriteVector(hid_t file, const char* name, const std::vector<double>& values);
void WriteVector(hid_t file, const char* name, const std::vector<int64_t>& values);

}  // namespace skyear::hdf5
