// The Responder's memory: the last tau_b seconds of all M channels, indexed by absolute
// sample number since the stream started, so a window [end - length, end) is exact.
// Writing overwrites the oldest samples. One producer thread (the audio callback) and one
// consumer thread (the Responder) may use it at once: a mutex guards the copy in and out,
// which at audio rates costs microseconds.
#pragma once

#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"

namespace skyear {

// A window that is no longer (overwritten) or not yet (in the future) in the buffer.
class WindowUnavailable : public Error {
 public:
  explicit WindowUnavailable(const std::string& what) : Error("ring buffer: " + what) {}
};

class RingBuffer {
 public:
  // channels >= 1, capacity_samples >= 1 per channel. Throws ConfigError otherwise.
  RingBuffer(int channels, int64_t capacity_samples);

  int channels() const { return channels_; }
  int64_t capacity() const { return capacity_; }

  // Appends `frames` frames of interleaved samples (frame-major: frames * channels values).
  void WriteInterleaved(const float* samples, int64_t frames);
  // Appends `frames` frames given one pointer per channel.
  void WritePlanar(const std::vector<const float*>& channels, int64_t frames);

  // Absolute index one past the newest sample (= samples written per channel so far).
  int64_t end_sample() const;
  // Absolute index of the oldest sample still held.
  int64_t begin_sample() const;

  // Copies samples [end_sample - length, end_sample) of every channel: out[c] gets `length`
  // values. Throws WindowUnavailable if any part is overwritten, not yet written or
  // before the stream's start; ConfigError for length < 1.
  std::vector<std::vector<float>> ReadWindow(int64_t end_sample, int64_t length) const;

  // Forgets everything; the next sample written is sample 0 again.
  void Reset();

 private:
  template <class Get>
  void Append(int64_t frames, Get get);

  const int channels_;
  const int64_t capacity_;
  std::vector<float> data_;  // channel-major: data_[c * capacity_ + (index % capacity_)]
  int64_t written_ = 0;
  mutable std::mutex mutex_;
};

}  // namespace skyear
