// Multi-channel ring buffer (see ring_buffer.h).
#include "runtime/ring_buffer.h"

#include <algorithm>

namespace skyear {

RingBuffer::RingBuffer(int channels, int64_t capacity_samples) : channels_(channels), capacity_(capacity_samples) {
  if (channels < 1) throw ConfigError("ring buffer: expected >= 1 channel, got " + std::to_string(channels));
  if (capacity_samples < 1)
    throw ConfigError("ring buffer: expected a capacity >= 1 sample, got " + std::to_string(capacity_samples));
  data_.assign(static_cast<size_t>(channels) * static_cast<size_t>(capacity_samples), 0.0f);
}

template <class Get>
void RingBuffer::Append(int64_t frames, Get get) {
  if (frames < 0) throw ConfigError("ring buffer: negative frame count");
  std::lock_guard<std::mutex> lock(mutex_);
  // Only the last `capacity_` frames of a long write can survive it.
  const int64_t skip = std::max<int64_t>(0, frames - capacity_);
  for (int c = 0; c < channels_; ++c) {
    float* ch = data_.data() + static_cast<size_t>(c) * capacity_;
    int64_t pos = (written_ + skip) % capacity_;
    for (int64_t f = skip; f < frames;) {
      const int64_t run = std::min(frames - f, capacity_ - pos);
      for (int64_t i = 0; i < run; ++i) ch[pos + i] = get(c, f + i);
      f += run;
      pos = 0;
    }
  }
  written_ += frames;
}

void RingBuffer::WriteInterleaved(const float* samples, int64_t frames) {
  const int n = channels_;
  Append(frames, [samples, n](int c, int64_t f) { return samples[f * n + c]; });
}

void RingBuffer::WritePlanar(const std::vector<const float*>& channels, int64_t frames) {
  if (static_cast<int>(channels.size()) != channels_)
    throw ConfigError("ring buffer: " + std::to_string(channels.size()) + " channels given, the buffer holds " +
                      std::to_string(channels_));
  Append(frames, [&channels](int c, int64_t f) { return channels[c][f]; });
}

int64_t RingBuffer::end_sample() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return written_;
}

int64_t RingBuffer::begin_sample() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::max<int64_t>(0, written_ - capacity_);
}

std::vector<std::vector<float>> RingBuffer::ReadWindow(int64_t end_sample, int64_t length) const {
  if (length < 1) throw ConfigError("ring buffer: window length must be >= 1, got " + std::to_string(length));
  std::lock_guard<std::mutex> lock(mutex_);
  const int64_t begin = end_sample - length, oldest = std::max<int64_t>(0, written_ - capacity_);
  if (end_sample > written_)
    throw WindowUnavailable("window [" + std::to_string(begin) + ", " + std::to_string(end_sample) +
                            ") is in the future: only " + std::to_string(written_) + " samples written");
  if (begin < oldest)
    throw WindowUnavailable("window [" + std::to_string(begin) + ", " + std::to_string(end_sample) +
                            ") starts before the oldest sample held (" + std::to_string(oldest) + ")");
  std::vector<std::vector<float>> out(channels_, std::vector<float>(length));
  for (int c = 0; c < channels_; ++c) {
    const float* ch = data_.data() + static_cast<size_t>(c) * capacity_;
    int64_t pos = begin % capacity_;
    for (int64_t i = 0; i < length;) {
      const int64_t run = std::min(length - i, capacity_ - pos);
      std::copy(ch + pos, ch + pos + run, out[c].begin() + i);
      i += run;
      pos = 0;
    }
  }
  return out;
}

void RingBuffer::Reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  written_ = 0;
  std::fill(data_.begin(), data_.end(), 0.0f);
}

}  // namespace skyear
