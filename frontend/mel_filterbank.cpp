// Mel filterbank (see mel_filterbank.h). The arithmetic follows torchaudio 0.13's
// melscale_fbanks step by step, in float32 as torchaudio does, so that weights agree to
// rounding.
#include "frontend/mel_filterbank.h"

#include <algorithm>
#include <cmath>

namespace skyear {

double HzToMel(double hz, const std::string& scale) {
  if (scale == "htk") return 2595.0 * std::log10(1.0 + hz / 700.0);
  const double f_sp = 200.0 / 3.0, min_log_hz = 1000.0, min_log_mel = min_log_hz / f_sp;
  const double logstep = std::log(6.4) / 27.0;
  return hz >= min_log_hz ? min_log_mel + std::log(hz / min_log_hz) / logstep : hz / f_sp;
}

double MelToHz(double mel, const std::string& scale) {
  if (scale == "htk") return 700.0 * (std::pow(10.0, mel / 2595.0) - 1.0);
  const double f_sp = 200.0 / 3.0, min_log_hz = 1000.0, min_log_mel = min_log_hz / f_sp;
  const double logstep = std::log(6.4) / 27.0;
  return mel >= min_log_mel ? min_log_hz * std::exp(logstep * (mel - min_log_mel)) : f_sp * mel;
}

namespace {
// torch.linspace in float32: start + i * step, with the second half computed from the end.
std::vector<float> Linspace(float start, float end, int steps) {
  std::vector<float> v(steps);
  if (steps == 1) {
    v[0] = start;
    return v;
  }
  const float step = (end - start) / static_cast<float>(steps - 1);
  const int half = steps / 2;
  for (int i = 0; i < steps; ++i)
    v[i] = i < half ? start + step * static_cast<float>(i) : end - step * static_cast<float>(steps - i - 1);
  return v;
}
}  // namespace

MelFilterbank::MelFilterbank(const MelOptions& mel, int sample_rate, int n_fft) : num_bins_(n_fft / 2 + 1) {
  const auto all_freqs = Linspace(0.0f, static_cast<float>(sample_rate / 2), num_bins_);
  const float m_min = static_cast<float>(HzToMel(mel.f_min, mel.mel_scale));
  const float m_max = static_cast<float>(HzToMel(mel.ResolvedFMax(sample_rate), mel.mel_scale));
  const auto m_pts = Linspace(m_min, m_max, mel.n_mels + 2);
  std::vector<float> f_pts(m_pts.size());
  for (size_t i = 0; i < m_pts.size(); ++i) f_pts[i] = static_cast<float>(MelToHz(m_pts[i], mel.mel_scale));
  filters_.resize(mel.n_mels);
  for (int m = 0; m < mel.n_mels; ++m) {
    const float f_diff_lo = f_pts[m + 1] - f_pts[m];
    const float f_diff_hi = f_pts[m + 2] - f_pts[m + 1];
    const float enorm = mel.norm == "slaney" ? 2.0f / (f_pts[m + 2] - f_pts[m]) : 1.0f;
    std::vector<float> dense(num_bins_);
    int first = -1, last = -1;
    for (int k = 0; k < num_bins_; ++k) {
      const float down = -(f_pts[m] - all_freqs[k]) / f_diff_lo;
      const float up = (f_pts[m + 2] - all_freqs[k]) / f_diff_hi;
      const float w = std::max(0.0f, std::min(down, up)) * enorm;
      dense[k] = w;
      if (w > 0) {
        if (first < 0) first = k;
        last = k;
      }
    }
    Filter& f = filters_[m];
    if (first >= 0) {
      f.first_bin = first;
      f.weights.assign(dense.begin() + first, dense.begin() + last + 1);
    }
  }
}

void MelFilterbank::Apply(const float* spectrum, float* out) const {
  for (size_t m = 0; m < filters_.size(); ++m) {
    const Filter& f = filters_[m];
    const float* s = spectrum + f.first_bin;
    float acc = 0.0f;
    for (size_t k = 0; k < f.weights.size(); ++k) acc += s[k] * f.weights[k];
    out[m] = acc;
  }
}

void MelFilterbank::ApplyFrames(const float* spectra, int64_t frames, float* out, int64_t out_stride) const {
  for (size_t m = 0; m < filters_.size(); ++m) {
    const Filter& f = filters_[m];
    float* row = out + static_cast<int64_t>(m) * out_stride;
    for (int64_t t = 0; t < frames; ++t) row[t] = 0.0f;
    for (size_t k = 0; k < f.weights.size(); ++k) {
      const float w = f.weights[k];
      const float* s = spectra + (f.first_bin + static_cast<int64_t>(k)) * frames;
      for (int64_t t = 0; t < frames; ++t) row[t] += w * s[t];
    }
  }
}

std::vector<float> MelFilterbank::Dense() const {
  std::vector<float> d(static_cast<size_t>(num_bins_) * filters_.size(), 0.0f);
  for (size_t m = 0; m < filters_.size(); ++m)
    for (size_t k = 0; k < filters_[m].weights.size(); ++k)
      d[(filters_[m].first_bin + k) * filters_.size() + m] = filters_[m].weights[k];
  return d;
}

}  // namespace skyear
