// Recordings of one role decoded, made mono, resampled to the model rate and measured,
// held in memory; draws segments of any length at a random position, continuing into
// further random recordings (with a short crossfade) when one ends, each piece calibrated
// to a target level through its own recording's active RMS.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/rng.h"
#include "datasets/corpus.h"

namespace skyear {

struct PooledRecording {
  CorpusEntry entry;
  std::vector<float> samples;  // mono, at the pool's sample rate
  double active_dbfs = 0.0;    // ActiveLevelDbfs of the whole recording
};

class AudioPool {
 public:
  // Loads `entries` with up to `threads` threads. Silent recordings are dropped with a
  // warning. Throws InputError naming the first file that cannot be read.
  AudioPool(const std::vector<CorpusEntry>& entries, int sample_rate, const CorpusOptions& options, int threads = 0);

  int sample_rate() const { return sample_rate_; }
  size_t size() const { return recordings_.size(); }
  bool empty() const { return recordings_.empty(); }
  const PooledRecording& recording(size_t i) const { return recordings_[i]; }
  int64_t total_samples() const { return total_samples_; }
  double total_seconds() const { return static_cast<double>(total_samples_) / sample_rate_; }

  // A segment of `length` samples whose start is uniform over all samples of the pool
  // (so longer recordings are drawn more often), at `target_db_spl`.
  std::vector<float> DrawSegment(Rng& rng, int64_t length, double target_db_spl, double full_scale_db_spl) const;

  // A recording index drawn uniformly, excluding `exclude` (if any; -1 for none).
  size_t DrawRecording(Rng& rng, int64_t exclude = -1) const;

  double GainOf(size_t i, double target_db_spl, double full_scale_db_spl) const;

 private:
  int sample_rate_;
  int64_t crossfade_samples_;
  std::vector<PooledRecording> recordings_;
  std::vector<int64_t> cumulative_;  // cumulative sample counts, for duration-weighted draws
  int64_t total_samples_ = 0;
};

}  // namespace skyear
