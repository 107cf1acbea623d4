// Log-Mel frontend (see log_mel.h). Per frame: window, real FFT, power; then the mel
// filterbank and the logarithm over all frames at once, so both loops vectorise.
#include "frontend/log_mel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "core/error.h"

namespace skyear {

LogMel::LogMel(const FrontendOptions& options)
    : options_(options),
      filterbank_(options.mel, options.stft.sample_rate, options.stft.n_fft),
      fft_(options.stft.n_fft) {
  options_.Validate();
  const int n_fft = options_.stft.n_fft, win = options_.stft.win_length;
  window_.assign(n_fft, 0.0f);
  const int offset = (n_fft - win) / 2;
  for (int i = 0; i < win; ++i)  // periodic Hann, as torch.hann_window(win, periodic=True)
    window_[offset + i] = static_cast<float>(0.5 - 0.5 * std::cos(2.0 * M_PI * i / win));
}

std::vector<float> LogMel::Compute(const float* wave, int64_t n, int64_t* frames) const {
  const int64_t t = options_.NumFrames(n);
  if (t <= 0)
    throw InputError("waveform of " + std::to_string(n) + " samples is shorter than one STFT frame (n_fft " +
                     std::to_string(options_.stft.n_fft) + ")");
  if (options_.stft.center && options_.stft.pad_mode == "reflect" && n <= options_.stft.n_fft / 2)
    throw InputError("waveform of " + std::to_string(n) + " samples is too short for reflect padding of " +
                     std::to_string(options_.stft.n_fft / 2));
  std::vector<float> out(static_cast<size_t>(options_.mel.n_mels) * t);
  ComputeFrames(wave, n, t, out.data(), t);
  if (frames) *frames = t;
  return out;
}

void LogMel::ComputeClip(const float* wave, float* out) const {
  ComputeFrames(wave, options_.ClipSamples(), options_.n_frames, out, options_.n_frames);
}

std::vector<float> LogMel::ComputeClip(const float* wave) const {
  std::vector<float> out(static_cast<size_t>(options_.mel.n_mels) * options_.n_frames);
  ComputeClip(wave, out.data());
  return out;
}

namespace {

// Scratch buffers per thread, reused across calls (no allocation on the hot path).
struct Scratch {
  RealFft::AlignedBuffer frame;
  std::vector<std::complex<float>> spec;  // 16-byte aligned, as operator new's storage is
  std::vector<float> power;  // bins x frames, bin-major, for the filterbank
  int n_fft = 0;
};

Scratch& ThreadScratch(int n_fft, int64_t bins, int64_t frames) {
  thread_local Scratch s;
  if (s.n_fft != n_fft) {
    s.frame = RealFft::Allocate(n_fft);
    s.spec.resize(n_fft / 2 + 1);
    s.n_fft = n_fft;
  }
  if (s.power.size() < static_cast<size_t>(bins * frames)) s.power.resize(bins * frames);
  return s;
}

// log10 of a positive normal float to ~1e-7 relative: x = 2^e * m with m in [1, 2),
// log(m) = 2 atanh(t), t = (m - 1) / (m + 1) in [0, 1/3), odd series to t^15 (next term
// below 1e-9). Branch-free plain arithmetic, so the loop over a row vectorises.
inline float FastLog10(float x) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const int32_t e = static_cast<int32_t>(bits >> 23) - 127;  // x > 0: the sign bit is clear
  bits = (bits & 0x007fffffu) | 0x3f800000u;
  float m;
  std::memcpy(&m, &bits, sizeof m);
  const float t = (m - 1.0f) / (m + 1.0f);
  const float t2 = t * t;
  const float series =
      t * (2.0f + t2 * (2.0f / 3 + t2 * (2.0f / 5 + t2 * (2.0f / 7 + t2 * (2.0f / 9 + t2 * (2.0f / 11 + t2 * (2.0f / 13 + t2 * (2.0f / 15))))))));
  return (static_cast<float>(e) * 0.693147181f + series) * 0.434294482f;
}

}  // namespace

void LogMel::ComputeFrames(const float* wave, int64_t n, int64_t frames, float* out, int64_t out_stride) const {
  const StftOptions& s = options_.stft;
  const int n_fft = s.n_fft, bins = s.num_bins(), n_mels = options_.mel.n_mels;
  const int64_t pad = s.center ? n_fft / 2 : 0;
  const bool reflect = s.pad_mode == "reflect";
  Scratch& scratch = ThreadScratch(n_fft, bins, frames);
  float* fr = scratch.frame.get();
  float* power = scratch.power.data();
  // The Hann window is zero outside [w0, w0 + win_length): those samples stay 0.
  const int w0 = (n_fft - s.win_length) / 2, w1 = w0 + s.win_length;
  std::fill(fr, fr + w0, 0.0f);
  std::fill(fr + w1, fr + n_fft, 0.0f);
  const bool magnitude = options_.mel.power == 1.0;
  for (int64_t t = 0; t < frames; ++t) {
    const int64_t start = t * s.hop_length - pad;  // index into the unpadded waveform
    if (start >= 0 && start + n_fft <= n) {
      const float* w = wave + start;
      for (int i = w0; i < w1; ++i) fr[i] = w[i] * window_[i];
    } else {
      for (int i = w0; i < w1; ++i) {
        int64_t j = start + i;
        float v;
        if (j >= 0 && j < n) {
          v = wave[j];
        } else if (reflect) {
          if (j < 0) j = -j;
          if (j >= n) j = 2 * (n - 1) - j;
          v = wave[j];
        } else {
          v = 0.0f;
        }
        fr[i] = v * window_[i];
      }
    }
    fft_.Forward(fr, scratch.spec.data());  // r2c leaves fr, and so its zero padding, as it was
    const std::complex<float>* c = scratch.spec.data();
    for (int k = 0; k < bins; ++k) {
      const float p = c[k].real() * c[k].real() + c[k].imag() * c[k].imag();
      power[k * frames + t] = magnitude ? std::sqrt(p) : p;
    }
  }
  filterbank_.ApplyFrames(power, frames, out, out_stride);
  const float amin = static_cast<float>(options_.amin);
  const float scale = magnitude ? 20.0f : 10.0f;
  for (int m = 0; m < n_mels; ++m) {
    float* row = out + m * out_stride;
    for (int64_t t = 0; t < frames; ++t) row[t] = scale * FastLog10(std::max(row[t], amin));
  }
}

}  // namespace skyear
