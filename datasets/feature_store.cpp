// HDF5 feature store through the HDF5 C API (see feature_store.h).
#include "datasets/feature_store.h"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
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

namespace {

// Reserved ahead of libhdf5's next write: room for its metadata (chunk B-tree nodes of ~3 KiB,
// object headers, 2 KiB aggregator blocks), and a step of an eighth of the file so far (at
// most 4 MiB), so that reservations stay rare without refusing small stores.
constexpr int64_t kMetadataMargin = 64 << 10;
constexpr int64_t kMaxReserveStep = 4 << 20;
constexpr hsize_t kIndexChunk = 4096;

}  // namespace

struct FeatureStoreWriter::State {
  fs::path path;
  FrontendOptions f;
  int64_t clip_values = 0, chunk = 1, written = 0;
  AtomicFile out;
  int fd = -1;  // the temporary file, for the reservations
  int64_t reserved = 0;
  H5Id file{-1, H5Fclose};
  H5Id logmel{-1, H5Dclose};
  H5Id index{-1, H5Dclose};
  std::vector<float> pending;
  std::vector<int64_t> pending_index;
  bool finished = false;

  explicit State(const fs::path& p) : path(p), out(p) {}
  ~State() {
    index.Close(), logmel.Close(), file.Close();  // within the reservation: no failing write
    if (fd >= 0) ::close(fd);
  }

  [[noreturn]] void Fail(const std::string& what) const { throw OutputError(path.string() + ": " + what); }

  // Makes sure the `more` bytes libhdf5 is about to write (plus its metadata) lie inside
  // space already given to the file.
  void Reserve(int64_t more) {
    hsize_t size = 0;
    if (H5Fget_filesize(file, &size) < 0) Fail("cannot size the HDF5 file");
    const int64_t need = static_cast<int64_t>(size) + more + kMetadataMargin;
    if (need <= reserved) return;
    const int64_t target = need + std::min<int64_t>(kMaxReserveStep, static_cast<int64_t>(size) / 8);
    const int err = posix_fallocate(fd, reserved, target - reserved);
    if (err != 0)
      Fail("cannot reserve " + std::to_string(target) + " bytes for the feature store (disk full or file size limit?): " +
           std::strerror(err));
    reserved = target;
  }

  void WritePending() {
    const int64_t n = static_cast<int64_t>(pending_index.size());
    if (n == 0) return;
    // libhdf5 allocates whole chunks, also for a last one that is partly filled.
    Reserve(chunk * clip_values * static_cast<int64_t>(sizeof(float)) + static_cast<int64_t>(kIndexChunk * sizeof(int64_t)));
    const hsize_t total = static_cast<hsize_t>(written + n);
    const hsize_t dims[3] = {total, static_cast<hsize_t>(f.mel.n_mels), static_cast<hsize_t>(f.n_frames)};
    Check(H5Dset_extent(logmel, dims), "extend /logmel");
    Check(H5Dset_extent(index, &total), "extend /clip_index");
    const hsize_t start[3] = {static_cast<hsize_t>(written), 0, 0};
    const hsize_t count[3] = {static_cast<hsize_t>(n), dims[1], dims[2]};
    {
      H5Id fspace(H5Dget_space(logmel), H5Sclose);
      Check(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr), "select in /logmel");
      H5Id mspace(H5Screate_simple(3, count, nullptr), H5Sclose);
      Check(H5Dwrite(logmel, H5T_NATIVE_FLOAT, mspace, fspace, H5P_DEFAULT, pending.data()), "write /logmel");
    }
    {
      H5Id fspace(H5Dget_space(index), H5Sclose);
      Check(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr), "select in /clip_index");
      H5Id mspace(H5Screate_simple(1, count, nullptr), H5Sclose);
      Check(H5Dwrite(index, H5T_NATIVE_INT64, mspace, fspace, H5P_DEFAULT, pending_index.data()), "write /clip_index");
    }
    written += n;
    pending.clear();
    pending_index.clear();
  }
};

FeatureStoreWriter::FeatureStoreWriter(const fs::path& path, const FrontendOptions& f) : s_(std::make_unique<State>(path)) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // failures are reported as OutputError naming the file
  State& s = *s_;
  s.f = f;
  s.clip_values = static_cast<int64_t>(f.mel.n_mels) * f.n_frames;
  if (s.clip_values <= 0) s.Fail("frontend gives empty clips");
  // Chunks of about 512 KiB: inside libhdf5's 1 MiB chunk cache, few B-tree entries.
  s.chunk = std::clamp<int64_t>((512 << 10) / (s.clip_values * static_cast<int64_t>(sizeof(float))), 1, 64);
  const std::string temp = s.out.temp_path().string();
  s.file.id = H5Fcreate(temp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (s.file < 0) s.Fail("cannot create an HDF5 file");
  s.fd = ::open(temp.c_str(), O_WRONLY | O_CLOEXEC);
  if (s.fd < 0) s.Fail(std::string("cannot open the temporary file ") + temp + ": " + std::strerror(errno));
  s.Reserve(0);
  try {
    const hsize_t dims[3] = {0, static_cast<hsize_t>(f.mel.n_mels), static_cast<hsize_t>(f.n_frames)};
    const hsize_t max[3] = {H5S_UNLIMITED, dims[1], dims[2]};
    const hsize_t chunk[3] = {static_cast<hsize_t>(s.chunk), dims[1], dims[2]};
    H5Id space(H5Screate_simple(3, dims, max), H5Sclose);
    H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    Check(H5Pset_chunk(dcpl, 3, chunk), "chunk /logmel");
    // No chunk cache: whole chunks are written as they come, so libhdf5 allocates their space
    // inside the reservation made for them (a cached chunk is allocated when it is evicted).
    H5Id dapl(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose);
    Check(H5Pset_chunk_cache(dapl, 0, 0, H5D_CHUNK_CACHE_W0_DEFAULT), "chunk cache of /logmel");
    s.logmel.id = H5Dcreate2(s.file, "/logmel", H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, dapl);
    if (s.logmel < 0) s.Fail("cannot create /logmel");
    const hsize_t idims = 0, imax = H5S_UNLIMITED, ichunk = kIndexChunk;
    H5Id ispace(H5Screate_simple(1, &idims, &imax), H5Sclose);
    H5Id icpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    Check(H5Pset_chunk(icpl, 1, &ichunk), "chunk /clip_index");
    s.index.id = H5Dcreate2(s.file, "/clip_index", H5T_STD_I64LE, ispace, H5P_DEFAULT, icpl, dapl);
    if (s.index < 0) s.Fail("cannot create /clip_index");
  } catch (const OutputError& e) {
    const std::string inner = StripErrorKind(e.what());
    if (inner.rfind(path.string(), 0) == 0) throw;
    s.Fail(inner);
  }
  s.pending.reserve(static_cast<size_t>(s.chunk * s.clip_values));
}

FeatureStoreWriter::~FeatureStoreWriter() = default;

int64_t FeatureStoreWriter::clips() const { return s_->written + static_cast<int64_t>(s_->pending_index.size()); }
int64_t FeatureStoreWriter::chunk_clips() const { return s_->chunk; }

void FeatureStoreWriter::Append(const float* logmel, const int64_t* clip_index, int64_t clips) {
  State& s = *s_;
  if (s.finished) s.Fail("Append after Finish");
  try {
    for (int64_t i = 0; i < clips; ++i) {
      s.pending.insert(s.pending.end(), logmel + i * s.clip_values, logmel + (i + 1) * s.clip_values);
      s.pending_index.push_back(clip_index[i]);
      if (static_cast<int64_t>(s.pending_index.size()) == s.chunk) s.WritePending();
    }
  } catch (const OutputError& e) {
    const std::string inner = StripErrorKind(e.what());
    if (inner.rfind(s.path.string(), 0) == 0) throw;
    s.Fail(inner);
  }
}

void FeatureStoreWriter::Finish(double norm_mean, double norm_std, const std::string& provenance_json) {
  State& s = *s_;
  if (s.finished) s.Fail("Finish called twice");
  const FrontendOptions& f = s.f;
  try {
    s.WritePending();
    s.Reserve(static_cast<int64_t>(provenance_json.size()) + (64 << 10));
    const hid_t dset = s.logmel;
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
    WriteAttr(dset, "norm_mean", norm_mean);
    WriteAttr(dset, "norm_std", norm_std);
    WriteAttr(dset, "provenance", provenance_json);
    if (H5Fflush(s.file, H5F_SCOPE_GLOBAL) < 0) s.Fail("cannot flush the HDF5 file");
    hsize_t size = 0;
    if (H5Fget_filesize(s.file, &size) < 0) s.Fail("cannot size the HDF5 file");
    if (static_cast<int64_t>(size) > s.reserved) s.Fail("HDF5 wrote past its reservation");  // cannot: Reserve's margin
    if (s.index.Close() < 0 || s.logmel.Close() < 0) s.Fail("cannot close the datasets");
    if (s.file.Close() < 0) s.Fail("cannot close the HDF5 file");
    // The reservation past the end of the HDF5 data goes; a file larger than libhdf5's end
    // of allocation would still be readable, but wasteful.
    struct stat st {};
    if (::fstat(s.fd, &st) != 0) s.Fail(std::string("cannot stat the temporary file: ") + std::strerror(errno));
    if (st.st_size > static_cast<off_t>(size) && ::ftruncate(s.fd, static_cast<off_t>(size)) != 0)
      s.Fail(std::string("cannot truncate the temporary file: ") + std::strerror(errno));
    const int fd = s.fd;
    s.fd = -1;
    if (::close(fd) != 0) s.Fail(std::string("cannot close the temporary file: ") + std::strerror(errno));
    // Opened back before it is put in place: a store libhdf5 cannot open is never committed.
    const std::string temp = s.out.temp_path().string();
    H5Id check(H5Fopen(temp.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (check < 0 || check.Close() < 0) s.Fail("the finished HDF5 file does not open");
  } catch (const OutputError& e) {
    const std::string inner = StripErrorKind(e.what());
    if (inner.rfind(s.path.string(), 0) == 0) throw;
    s.Fail(inner);
  }
  s.out.Commit();
  s.finished = true;
}

void WriteFeatureStore(const fs::path& path, const FeatureStore& store) {
  if (static_cast<int64_t>(store.logmel.size()) != store.clips * store.clip_values())
    throw OutputError(path.string() + ": logmel holds " + std::to_string(store.logmel.size()) + " values, expected " +
                      std::to_string(store.clips * store.clip_values()));
  if (static_cast<int64_t>(store.clip_index.size()) != store.clips)
    throw OutputError(path.string() + ": clip_index holds " + std::to_string(store.clip_index.size()) + " entries, expected " +
                      std::to_string(store.clips));
  FeatureStoreWriter writer(path, store.frontend);
  writer.Append(store.logmel.data(), store.clip_index.data(), store.clips);
  writer.Finish(store.norm_mean, store.norm_std, store.provenance_json);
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
