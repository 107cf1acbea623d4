// Log-Mel frontend (see log_mel.h). The FFT is FFTW's single-precision real transform,
// planned with FFTW_ESTIMATE so that the chosen algorithm, and therefore every bit of the
// output, is the same in every run.
#include "frontend/log_mel.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "core/error.h"

namespace skyear {

namespace {
std::mutex g_fftw_planner_mutex;  // FFTW's planner is not thread-safe; execution is.

struct FftwFree {
  void operator()(void* p) const { fftwf_free(p); }
};
}  // namespace

struct LogMel::Plan {
  fftwf_plan plan = nullptr;
  int n_fft = 0;
};

LogMel::LogMel(const FrontendOptions& options)
    : options_(options), filterbank_(options.mel, options.stft.sample_rate, options.stft.n_fft) {
  options_.Validate();
  const int n_fft = options_.stft.n_fft, win = options_.stft.win_length;
  window_.assign(n_fft, 0.0f);
  const int offset = (n_fft - win) / 2;
  for (int i = 0; i < win; ++i)  // periodic Hann, as torch.hann_window(win, periodic=True)
    window_[offset + i] = static_cast<float>(0.5 - 0.5 * std::cos(2.0 * M_PI * i / win));
  plan_ = std::make_unique<Plan>();
  plan_->n_fft = n_fft;
  std::unique_ptr<float, FftwFree> in(fftwf_alloc_real(n_fft));
  std::unique_ptr<fftwf_complex, FftwFree> out(fftwf_alloc_complex(n_fft / 2 + 1));
  std::lock_guard<std::mutex> lock(g_fftw_planner_mutex);
  plan_->plan = fftwf_plan_dft_r2c_1d(n_fft, in.get(), out.get(), FFTW_ESTIMATE);
  if (!plan_->plan) throw Error("FFTW: cannot plan a real FFT of size " + std::to_string(n_fft));
}

LogMel::~LogMel() {
  if (plan_ && plan_->plan) {
    std::lock_guard<std::mutex> lock(g_fftw_planner_mutex);
    fftwf_destroy_plan(plan_->plan);
  }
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

void LogMel::ComputeFrames(const float* wave, int64_t n, int64_t frames, float* out, int64_t out_stride) const {
  const StftOptions& s = options_.stft;
  const int n_fft = s.n_fft, bins = s.num_bins(), n_mels = options_.mel.n_mels;
  const int64_t pad = s.center ? n_fft / 2 : 0;
  const bool reflect = s.pad_mode == "reflect";
  std::unique_ptr<float, FftwFree> frame(fftwf_alloc_real(n_fft));
  std::unique_ptr<fftwf_complex, FftwFree> spec(fftwf_alloc_complex(bins));
  std::vector<float> power(bins), mel(n_mels);
  const float amin = static_cast<float>(options_.amin);
  const float scale = options_.mel.power == 2.0 ? 10.0f : 20.0f;
  const bool magnitude = options_.mel.power == 1.0;
  float* fr = frame.get();
  for (int64_t t = 0; t < frames; ++t) {
    const int64_t start = t * s.hop_length - pad;  // index into the unpadded waveform
    if (start >= 0 && start + n_fft <= n) {
      const float* w = wave + start;
      for (int i = 0; i < n_fft; ++i) fr[i] = w[i] * window_[i];
    } else {
      for (int i = 0; i < n_fft; ++i) {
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
    fftwf_execute_dft_r2c(plan_->plan, fr, spec.get());
    const fftwf_complex* c = spec.get();
    for (int k = 0; k < bins; ++k) power[k] = c[k][0] * c[k][0] + c[k][1] * c[k][1];
    if (magnitude)
      for (int k = 0; k < bins; ++k) power[k] = std::sqrt(power[k]);
    filterbank_.Apply(power.data(), mel.data());
    for (int m = 0; m < n_mels; ++m) out[m * out_stride + t] = scale * std::log10(std::max(mel[m], amin));
  }
}

}  // namespace skyear
