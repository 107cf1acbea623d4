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

}  // namespace skyear
