// HDF5 feature store: /logmel float32 [clips, n_mels, n_frames] with the frontend
// parameters as attributes (sample_rate, n_fft, win_length, hop_length, n_mels, f_min,
// f_max, mel_scale, norm, power, center, pad_mode, amin), the normalisation statistics
// (norm_mean, norm_std) and a JSON provenance string, so h5py users can read everything.
// /clip_index int64 [clips] says where each clip came from (mixer sample index, or clip
// number within an input file).
#pragma once

#include <cstdint>
#include <filesystem>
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

// Writes atomically (temporary file, then rename). Throws OutputError.
void WriteFeatureStore(const std::filesystem::path& path, const FeatureStore& store);

// Reads a store written by WriteFeatureStore (or by h5py with the same layout). Throws
// InputError naming the file and the missing or inconsistent dataset or attribute.
FeatureStore ReadFeatureStore(const std::filesystem::path& path);

}  // namespace skyear
