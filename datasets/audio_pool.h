// Recordings of one role decoded, made mono, resampled to the model rate and measured,
// held in memory; draws segments of any length at a random position, continuing into
// further random recordings (with a short crossfade) when one ends, each piece calibrated
// to a target level through its own recording's active RMS.
//
// With `corpus.join_groups` (the default) the numbered slices of one recording, i.e. the
// split's recording groups (GroupByRecording with `corpus.split.group_regex`), are joined in
// slice order into one pooled recording, levelled once as a whole: a segment then changes
// recording, level and crossfades only where a joined recording ends. Without it every file
// is a pooled recording of its own.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/rng.h"
#include "datasets/corpus.h"

namespace skyear {

struct PooledRecording {
  CorpusEntry entry;                   // the recording's first file (its first slice when joined)
  std::vector<CorpusEntry> members;    // every file in `samples`, in slice order; members[0] is `entry`
  std::vector<int64_t> member_starts;  // first sample of each member in `samples`
  std::vector<float> samples;          // mono, at the pool's sample rate
  double active_dbfs = 0.0;            // ActiveLevelDbfs of the whole (joined) recording

  // The member that holds sample `i` of `samples`.
  size_t MemberAt(int64_t i) const;
};

// One piece of a drawn segment: output samples [begin, begin + length) are recording
// `recording`'s samples from `offset` on, at `gain`; the first `fade` of them are an
// equal-power crossfade with the previous piece.
struct SegmentPiece {
  size_t recording = 0;
  int64_t offset = 0;
  int64_t begin = 0;
  int64_t length = 0;
  int64_t fade = 0;
  double gain = 0.0;
};

class AudioPool {
 public:
  // Loads `entries` with up to `threads` threads. Silent files are dropped with a warning.
  // Throws InputError naming the first file that cannot be read.
  AudioPool(const std::vector<CorpusEntry>& entries, int sample_rate, const CorpusOptions& options, int threads = 0);

  int sample_rate() const { return sample_rate_; }
  size_t size() const { return recordings_.size(); }
  bool empty() const { return recordings_.empty(); }
  const PooledRecording& recording(size_t i) const { return recordings_[i]; }
  int64_t total_samples() const { return total_samples_; }
  double total_seconds() const { return static_cast<double>(total_samples_) / sample_rate_; }
  int64_t crossfade_samples() const { return crossfade_samples_; }  // corpus.crossfade_seconds at the pool's rate
  size_t files() const { return files_; }  // corpus files in the pool, members of joined recordings included

  // A segment of `length` samples whose start is uniform over all samples of the pool
  // (so longer recordings are drawn more often), at `target_db_spl`. `pieces`, if given,
  // receives the pieces it was made of (the random draws are the same either way).
  std::vector<float> DrawSegment(Rng& rng, int64_t length, double target_db_spl, double full_scale_db_spl,
                                 std::vector<SegmentPiece>* pieces = nullptr) const;

  // A recording index drawn uniformly, excluding `exclude` (if any; -1 for none).
  size_t DrawRecording(Rng& rng, int64_t exclude = -1) const;

  double GainOf(size_t i, double target_db_spl, double full_scale_db_spl) const;

 private:
  int sample_rate_;
  int64_t crossfade_samples_;
  std::vector<PooledRecording> recordings_;
  std::vector<int64_t> cumulative_;  // cumulative sample counts, for duration-weighted draws
  int64_t total_samples_ = 0;
  size_t files_ = 0;
};

}  // namespace skyear
