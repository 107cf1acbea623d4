// Sample-rate conversion with libsoxr (high quality, linear phase).
#pragma once

#include <vector>

namespace skyear {

// Resamples interleaved `input` (frames * channels) from in_rate to out_rate. Returns the
// input unchanged when the rates are equal. Output length is round(frames * out/in).
std::vector<float> Resample(const std::vector<float>& input, int channels, int in_rate, int out_rate);

}  // namespace skyear
