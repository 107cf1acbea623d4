// libsoxr resampling (see resample.h).
#include "audio/resample.h"

#include <soxr.h>

#include <cmath>
#include <string>

#include "core/error.h"

namespace skyear {

std::vector<float> Resample(const std::vector<float>& input, int channels, int in_rate, int out_rate) {
  if (in_rate <= 0 || out_rate <= 0 || channels <= 0)
    throw Error("Resample: invalid rates " + std::to_string(in_rate) + " -> " + std::to_string(out_rate) +
                " or channels " + std::to_string(channels));
  if (in_rate == out_rate) return input;
  const size_t in_frames = input.size() / channels;
  const size_t out_frames =
      static_cast<size_t>(std::llround(static_cast<double>(in_frames) * out_rate / in_rate));
  // soxr writes through a null output pointer when asked for 0 frames (a 1-frame file at
  // 48 kHz, found by tests/fuzz/audio_fuzzer): nothing to resample, nothing to ask.
  if (in_frames == 0 || out_frames == 0) return {};
  std::vector<float> output(out_frames * channels);
  const soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT32_I);
  const soxr_quality_spec_t quality = soxr_quality_spec(SOXR_HQ, 0);
  size_t done = 0;
  const soxr_error_t err = soxr_oneshot(in_rate, out_rate, channels, input.data(), in_frames, nullptr,
                                        output.data(), out_frames, &done, &io, &quality, nullptr);
  if (err) throw Error(std::string("libsoxr: ") + err);
  output.resize(done * channels);
  output.resize(out_frames * channels, 0.0f);  // soxr may deliver a few frames short at the tail
  return output;
}

StreamResampler::StreamResampler(int in_rate, int out_rate) : in_rate_(in_rate), out_rate_(out_rate) {
  if (in_rate <= 0 || out_rate <= 0)
    throw Error("StreamResampler: invalid rates " + std::to_string(in_rate) + " -> " + std::to_string(out_rate));
  const soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT32_I);
  const soxr_quality_spec_t quality = soxr_quality_spec(SOXR_HQ, 0);
  soxr_error_t err = nullptr;
  soxr_ = soxr_create(in_rate, out_rate, 1, &err, &io, &quality, nullptr);
  if (err) throw Error(std::string("libsoxr: ") + err);
}

StreamResampler::~StreamResampler() {
  if (soxr_) soxr_delete(static_cast<soxr_t>(soxr_));
}

void StreamResampler::Process(const float* in, size_t n, std::vector<float>* out) {
  const size_t capacity = static_cast<size_t>(std::ceil(static_cast<double>(n) * out_rate_ / in_rate_)) + 64;
  const size_t old = out->size();
  out->resize(old + capacity);
  size_t used = 0, done = 0;
  const soxr_error_t err = soxr_process(static_cast<soxr_t>(soxr_), in, n, &used, out->data() + old, capacity, &done);
  if (err) throw Error(std::string("libsoxr: ") + err);
  out->resize(old + done);
  if (used < n) Process(in + used, n - used, out);  // output space ran out: continue with the rest
}

void StreamResampler::Flush(std::vector<float>* out) {
  for (;;) {
    const size_t old = out->size();
    out->resize(old + 4096);
    size_t done = 0;
    const soxr_error_t err = soxr_process(static_cast<soxr_t>(soxr_), nullptr, 0, nullptr, out->data() + old, 4096, &done);
    if (err) throw Error(std::string("libsoxr: ") + err);
    out->resize(old + done);
    if (done == 0) return;
  }
}

}  // namespace skyear
