// HDF5 feature store through the HDF5 C API (see feature_store.h).
#include "datasets/feature_store.h"

#include <hdf5.h>

#include <cmath>
#include <cstring>
#include <functional>

#include "core/error.h"
#include "core/files.h"
#include "datasets/hdf5_util.h"

namespace skyear {
namespace fs = std::filesystem;
using hdf5::Check;
using hdf5::H5Id;
using hdf5::WriteAttr;

void NormStats::Add(const float* values, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    sum += values[i];
    sum_sq += static_cast<double>(values[i]) * values[i];
  }
  count += static_cast<int64_t>(n);
}

void NormStats::Merge(const NormStats& o) {
  sum += o.sum;
  sum_sq += o.sum_sq;
  count += o.count;
}

double NormStats::mean() const { return count > 0 ? sum / count : 0.0; }

double NormStats::std() const {
  if (count == 0) return 1.0;
  const double m = mean();
  return std::max(1e-6, std::sqrt(std::max(0.0, sum_sq / count - m * m)));
}

namespace {

struct Reader {
  fs::path path;
  [[noreturn]] void Fail(const std::string& what) const { throw InputError(path.string() + ": " + what); }

  H5Id OpenAttr(hid_t obj, const char* name) const {
    if (H5Aexists(obj, name) <= 0) Fail(std::string("missing attribute '") + name + "' on /logmel");
    return H5Id(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  }
  double Double(hid_t obj, const char* name) const {
    H5Id a = OpenAttr(obj, name);
    double v = 0;
    if (H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0) Fail(std::string("attribute '") + name + "' is not a number");
    return v;
  }
  int64_t Int(hid_t obj, const char* name) const {
    H5Id a = OpenAttr(obj, name);
    int64_t v = 0;
    if (H5Aread(a, H5T_NATIVE_INT64, &v) < 0) Fail(std::string("attribute '") + name + "' is not an integer");
    return v;
  }
  std::string String(hid_t obj, const char* name) const {
    H5Id a = OpenAttr(obj, name);
    H5Id type(H5Aget_type(a), H5Tclose);
    if (H5Tget_class(type) != H5T_STRING) Fail(std::string("attribute '") + name + "' is not a string");
    if (H5Tis_variable_str(type) > 0) {
      char* s = nullptr;
      H5Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mem, H5T_VARIABLE);
      H5Tset_cset(mem, H5Tget_cset(type));
      if (H5Aread(a, mem, &s) < 0) Fail(std::string("cannot read attribute '") + name + "'");
      std::string out = s ? s : "";
      H5free_memory(s);
      return out;
    }
    const size_t n = H5Tget_size(type);
    std::string out(n, '\0');
    if (H5Aread(a, type, out.data()) < 0) Fail(std::string("cannot read attribute '") + name + "'");
    out.resize(std::strlen(out.c_str()));
    return out;
  }
};

}  // namespace

void WriteFeatureStore(const fs::path& path, const FeatureStore& store) {
  const FrontendOptions& f = store.frontend;
  if (static_cast<int64_t>(store.logmel.size()) != store.clips * store.clip_values())
    throw OutputError(path.string() + ": logmel holds " + std::to_string(store.logmel.size()) + " values, expected " +
                      std::to_string(store.clips * store.clip_values()));
  AtomicFile out(path);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // failures are reported as OutputError naming the file
  try {
    H5Id file = hdf5::CreateInMemory(out.temp_path().string());
    const hsize_t dims[3] = {static_cast<hsize_t>(store.clips), static_cast<hsize_t>(f.mel.n_mels),
                             static_cast<hsize_t>(f.n_frames)};
    H5Id space(H5Screate_simple(3, dims, nullptr), H5Sclose);
    H5Id dset(H5Dcreate2(file, "/logmel", H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
    if (dset < 0) throw OutputError(path.string() + ": cannot create /logmel");
    if (store.clips > 0) Check(H5Dwrite(dset, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, store.logmel.data()), "write /logmel");
    WriteAttr(dset, "sample_rate", static_cast<int64_t>(f.stft.sample_rate));
    WriteAttr(dset, "n_fft", static_cast<int64_t>(f.stft.n_fft));
    WriteAttr(dset, "win_length", static_cast<int64_t>(f.stft.win_length));
    WriteAttr(dset, "hop_length", static_cast<int64_t>(f.stft.hop_length));
    WriteAttr(dset, "n_mels", static_cast<int64_t>(f.mel.n_mels));
    WriteAttr(dset, "n_frames", static_cast<int64_t>(f.n_frames));
    WriteAttr(dset, "f_min", f.mel.f_min);
    WriteAttr(dset, "f_max", f.mel.ResolvedFMax(f.stft.sample_rate));
    WriteAttr(dset, "mel_scale", f.mel.mel_scale);
    WriteAttr(dset, "norm", f.mel.norm);
    WriteAttr(dset, "power", f.mel.power);
    WriteAttr(dset, "center", static_cast<int64_t>(f.stft.center ? 1 : 0));
    WriteAttr(dset, "pad_mode", f.stft.pad_mode);
    WriteAttr(dset, "amin", f.amin);
    WriteAttr(dset, "norm_mean", store.norm_mean);
    WriteAttr(dset, "norm_std", store.norm_std);
    WriteAttr(dset, "provenance", store.provenance_json);
    const hsize_t n = static_cast<hsize_t>(store.clips);
    H5Id ispace(H5Screate_simple(1, &n, nullptr), H5Sclose);
    H5Id idx(H5Dcreate2(file, "/clip_index", H5T_STD_I64LE, ispace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
    if (store.clips > 0) Check(H5Dwrite(idx, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, store.clip_index.data()), "write /clip_index");
    idx.Close(), ispace.Close(), dset.Close(), space.Close();
    hdf5::WriteImageAndClose(file, out.temp_path().string(), path.string());
  } catch (const OutputError& e) {
    const std::string inner = StripErrorKind(e.what());
    if (inner.rfind(path.string(), 0) == 0) throw;
    throw OutputError(path.string() + ": " + inner);
  }
  out.Commit();
}

FeatureStore ReadFeatureStore(const fs::path& path) {
  Reader r{path};
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported as InputError instead
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) r.Fail("no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0) r.Fail("not an HDF5 file");
  H5Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (file < 0) r.Fail("cannot open HDF5 file");
  if (H5Lexists(file, "/logmel", H5P_DEFAULT) <= 0) r.Fail("missing dataset /logmel");
  H5Id dset(H5Dopen2(file, "/logmel", H5P_DEFAULT), H5Dclose);
  H5Id space(H5Dget_space(dset), H5Sclose);
  if (H5Sget_simple_extent_ndims(space) != 3) r.Fail("/logmel: expected 3 dimensions [clips, n_mels, n_frames]");
  hsize_t dims[3];
  H5Sget_simple_extent_dims(space, dims, nullptr);
  FeatureStore s;
  FrontendOptions& f = s.frontend;
  f.stft.sample_rate = static_cast<int>(r.Int(dset, "sample_rate"));
  f.stft.n_fft = static_cast<int>(r.Int(dset, "n_fft"));
  f.stft.win_length = static_cast<int>(r.Int(dset, "win_length"));
  f.stft.hop_length = static_cast<int>(r.Int(dset, "hop_length"));
  f.mel.n_mels = static_cast<int>(r.Int(dset, "n_mels"));
  f.n_frames = static_cast<int>(r.Int(dset, "n_frames"));
  f.mel.f_min = r.Double(dset, "f_min");
  f.mel.f_max = r.Double(dset, "f_max");
  f.mel.mel_scale = r.String(dset, "mel_scale");
  f.mel.norm = r.String(dset, "norm");
  f.mel.power = r.Double(dset, "power");
  f.stft.center = r.Int(dset, "center") != 0;
  f.stft.pad_mode = r.String(dset, "pad_mode");
  f.amin = r.Double(dset, "amin");
  s.norm_mean = r.Double(dset, "norm_mean");
  s.norm_std = r.Double(dset, "norm_std");
  s.provenance_json = r.String(dset, "provenance");
  if (dims[1] != static_cast<hsize_t>(f.mel.n_mels) || dims[2] != static_cast<hsize_t>(f.n_frames))
    r.Fail("/logmel shape [" + std::to_string(dims[0]) + ", " + std::to_string(dims[1]) + ", " + std::to_string(dims[2]) +
           "] disagrees with attributes n_mels=" + std::to_string(f.mel.n_mels) + ", n_frames=" + std::to_string(f.n_frames));
  try {
    f.Validate();
  } catch (const ConfigError& e) {
    r.Fail(std::string("frontend attributes are invalid: ") + e.what());
  }
  s.clips = static_cast<int64_t>(dims[0]);
  s.logmel.resize(static_cast<size_t>(s.clips) * s.clip_values());
  if (s.clips > 0 && H5Dread(dset, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.logmel.data()) < 0)
    r.Fail("cannot read /logmel");
  s.clip_index.resize(s.clips);
  if (H5Lexists(file, "/clip_index", H5P_DEFAULT) > 0 && s.clips > 0) {
    H5Id idx(H5Dopen2(file, "/clip_index", H5P_DEFAULT), H5Dclose);
    if (H5Dread(idx, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.clip_index.data()) < 0)
      r.Fail("cannot read /clip_index");
  } else {
    for (int64_t i = 0; i < s.clips; ++i) s.clip_index[i] = i;
  }
  return s;
}

}  // namespace skyear
