// The log-Mel frontend: STFT (periodic Hann, optional centring with reflect padding),
// power or magnitude spectrum, mel filterbank, 10*log10(max(x, amin)) (20*log10 for
// magnitude). Matches torchaudio.transforms.MelSpectrogram followed by AmplitudeToDB
// (top_db=None) for the same parameters. Thread-safe after construction.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "frontend/frontend_options.h"
#include "frontend/mel_filterbank.h"
#include "frontend/real_fft.h"

namespace skyear {

class LogMel {
 public:
  explicit LogMel(const FrontendOptions& options);
  LogMel(const LogMel&) = delete;
  LogMel& operator=(const LogMel&) = delete;

  const FrontendOptions& options() const { return options_; }
  // The analysis window (n_fft values: periodic Hann of win_length, centred) and the mel
  // filterbank, for exporting the same frontend to TorchScript.
  const std::vector<float>& window() const { return window_; }
  const MelFilterbank& filterbank() const { return filterbank_; }

  // Log-Mel of a whole waveform: returns [n_mels x frames] row-major (torchaudio's
  // (n_mels, time) layout); `frames` receives options().NumFrames(n).
  std::vector<float> Compute(const float* wave, int64_t n, int64_t* frames) const;

  // Features of one clip: the first n_frames frames of the centred STFT of exactly
  // ClipSamples() samples, [n_mels x n_frames] written to `out`.
  void ComputeClip(const float* wave, float* out) const;
  std::vector<float> ComputeClip(const float* wave) const;

 private:
  // Frames [0, frames) of the STFT of `wave` into out[m * out_stride + t].
  void ComputeFrames(const float* wave, int64_t n, int64_t frames, float* out, int64_t out_stride) const;

  FrontendOptions options_;
  MelFilterbank filterbank_;
  std::vector<float> window_;  // n_fft values, Hann of win_length centred
  RealFft fft_;
};

}  // namespace skyear
