// Sample-rate conversion with libsoxr (high quality, linear phase).
#pragma once

#include <cstddef>
#include <vector>

namespace skyear {

// Resamples interleaved `input` (frames * channels) from in_rate to out_rate. Returns the
// input unchanged when the rates are equal. Output length is round(frames * out/in).
std::vector<float> Resample(const std::vector<float>& input, int channels, int in_rate, int out_rate);

// Streaming mono resampling with the same libsoxr quality: feed chunks of any size, get the
// output available so far; the output does not depend on how the input was chunked.
class StreamResampler {
 public:
  StreamResampler(int in_rate, int out_rate);
  ~StreamResampler();
  StreamResampler(const StreamResampler&) = delete;
  StreamResampler& operator=(const StreamResampler&) = delete;
  int in_rate() const { return in_rate_; }
  int out_rate() const { return out_rate_; }
  // Appends the resampled output of `n` more input samples to `out`.
  void Process(const float* in, size_t n, std::vector<float>* out);
  // Appends the output still held in the filter at the end of the input.
  void Flush(std::vector<float>* out);

 private:
  int in_rate_, out_rate_;
  void* soxr_ = nullptr;  // soxr_t
};

}  // namespace skyear
