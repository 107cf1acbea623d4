// Triangular mel filterbank with HTK or Slaney mel scale and optional Slaney area
// normalisation, numerically as torchaudio.functional.melscale_fbanks. Stored sparsely:
// each filter touches only the FFT bins between its neighbours' centres.
#pragma once

#include <cstdint>
#include <vector>

#include "frontend/frontend_options.h"

namespace skyear {

double HzToMel(double hz, const std::string& scale);
double MelToHz(double mel, const std::string& scale);

class MelFilterbank {
 public:
  MelFilterbank(const MelOptions& mel, int sample_rate, int n_fft);

  int num_mels() const { return static_cast<int>(filters_.size()); }
  int num_bins() const { return num_bins_; }
  // out[m] = sum_k spectrum[k] * W[m][k], spectrum of num_bins() values.
  void Apply(const float* spectrum, float* out) const;
  // The same for `frames` spectra at once, bin-major: spectra[k * frames + t] ->
  // out[m * out_stride + t]. Vectorises over frames.
  void ApplyFrames(const float* spectra, int64_t frames, float* out, int64_t out_stride) const;
  // Dense [num_bins x num_mels] weights, torchaudio's layout, for tests.
  std::vector<float> Dense() const;

 private:
  struct Filter {
    int first_bin = 0;
    std::vector<float> weights;
  };
  int num_bins_;
  std::vector<Filter> filters_;
};

}  // namespace skyear
