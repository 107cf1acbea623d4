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
  // Closes now and returns HDF5's status: closing a file writes what is still buffered, so
  // a full disk shows here and the file must not be committed.
  herr_t Close() {
    const herr_t status = id >= 0 ? close(id) : 0;
    id = -1;
    return status;
  }
};

// A new HDF5 file held in memory (the core driver, no backing store). Files the toolkit
// writes are built there and written out by WriteImageAndClose, so a full disk or a file size
// limit is met by our own checked write, never inside libhdf5 (whose exit handler crashed
// on a file it could not finish).
H5Id CreateInMemory(const std::string& name);

// Takes the image of `file` (every object in it closed already), closes it, and writes the
// image to `out`; throws OutputError naming `shown` when any step fails. Call before
// AtomicFile::Commit().
void WriteImageAndClose(H5Id& file, const std::string& out, const std::string& shown);

// Throws OutputError("HDF5: what") when status < 0.
void Check(herr_t status, const std::string& what);

void WriteAttr(hid_t obj, const char* name, double v);
void WriteAttr(hid_t obj, const char* name, int64_t v);
void WriteAttr(hid_t obj, const char* name, const std::string& v);  // variable-length UTF-8

// 1-D datasets (little-endian on disk).
void WriteVector(hid_t file, const char* name, const std::vector<double>& values);
void WriteVector(hid_t file, const char* name, const std::vector<int64_t>& values);

}  // namespace skyear::hdf5
