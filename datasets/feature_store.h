// HDF5 feature store: /logmel float32 [clips, n_mels, n_frames] with the frontend
// parameters as attributes (sample_rate, n_fft, win_length, hop_length, n_mels, f_min,
// f_max, mel_scale, norm, power, center, pad_mode, amin), the normalisation statistics
// (norm_mean, norm_std) and a JSON provenance string, so h5py users can read everything.
// /clip_index int64 [clips] says where each clip came from (mixer sample index, or clip
// number within an input file).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "frontend/frontend_options.h"

namespace skyear {

// Running mean and standard deviation over log-Mel values (double accumulators).
struct NormStats {
  double sum = 0.0;
  double sum_sq = 0.0;
  int64_t count = 0;
  void Add(const float* values, size_t n);
  void Merge(const NormStats& other);
  double mean() const;
  double std() const;  // population standard deviation, floored at 1e-6
};

struct FeatureStore {
  FrontendOptions frontend;
  int64_t clips = 0;
  std::vector<float> logmel;          // clips * n_mels * n_frames
  std::vector<int64_t> clip_index;    // clips
  double norm_mean = 0.0;
  double norm_std = 1.0;
  std::string provenance_json = "{}";
  int64_t clip_values() const { return static_cast<int64_t>(frontend.mel.n_mels) * frontend.n_frames; }
};

// Writes a feature store as it is computed, so memory stays bounded whatever the number of
// clips: /logmel and /clip_index are extendable chunked datasets (chunk_clips() clips a chunk)
// appended to on disk, in a temporary file beside `path` that Finish() renames onto it. Disk
// space for what libhdf5 writes next is reserved first (posix_fallocate, up to 4 MiB ahead),
// so a full disk or a file size limit is an OutputError naming the file from that reservation,
// never a failed write inside libhdf5 (whose exit handler crashed on a file it could not
// finish); the cost: a store within that margin of the free space may be refused. Without
// Finish() (an exception) the temporary file is removed. Not thread-safe.
class FeatureStoreWriter {
 public:
  FeatureStoreWriter(const std::filesystem::path& path, const FrontendOptions& frontend);
  ~FeatureStoreWriter();
  FeatureStoreWriter(const FeatureStoreWriter&) = delete;
  FeatureStoreWriter& operator=(const FeatureStoreWriter&) = delete;

  // `clips` clips of n_mels * n_frames values each, and their clip_index entries.
  void Append(const float* logmel, const int64_t* clip_index, int64_t clips);
  // Writes what is pending, the attributes (those of the layout above), closes the file and
  // renames it into place. Throws OutputError naming the file.
  void Finish(double norm_mean, double norm_std, const std::string& provenance_json);

  int64_t clips() const;        // appended so far
  int64_t chunk_clips() const;  // clips per HDF5 chunk, also the most held before a write

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// Writes atomically (temporary file, then rename), through FeatureStoreWriter. Throws
// OutputError.
void WriteFeatureStore(const std::filesystem::path& path, const FeatureStore& store);

// Reads a store written by WriteFeatureStore (or by h5py with the same layout). Throws
// InputError naming the file and the missing or inconsistent dataset or attribute.
FeatureStore ReadFeatureStore(const std::filesystem::path& path);

}  // namespace skyear
