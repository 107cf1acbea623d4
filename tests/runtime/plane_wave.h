// Test helper: M microphone signals of a far-field broadband source, each mic's delay
// applied exactly in the frequency domain (a circular shift of a periodic band-limited
// signal, so a window away from the period's ends sees an exact fractional delay), plus
// independent white noise per mic. Uses FFTW directly, not the code under test.
#pragma once

#include <fftw3.h>

#include <Eigen/Core>
#include <cmath>
#include <complex>
#include <cstdint>
#include <vector>

#include "audio/array.h"
#include "core/rng.h"

namespace skyear::test {

enum class SourceSpectrum { kWhite, kPink };

// Signals with a delay of delays[m] samples on channel m (positive: later), `window`
// samples each, at `snr_db` (signal over noise power, per mic; +inf: noiseless).
// Only bins in [band_lo, band_hi] (fractions of the sample rate, 0..0.5) carry the source.
inline std::vector<std::vector<float>> DelayedSignals(const std::vector<double>& delays, int window, double snr_db,
                                                      uint64_t seed, SourceSpectrum spectrum = SourceSpectrum::kWhite,
                                                      double band_lo = 0.0, double band_hi = 0.5) {
  const int period = 1 << 16;  // longer than any window used plus the delays
  const int bins = period / 2 + 1;
  Rng rng(seed);
  std::vector<std::complex<double>> source(bins, 0.0);
  for (int k = 1; k < bins - 1; ++k) {
    const double f = static_cast<double>(k) / period;
    if (f < band_lo || f > band_hi) continue;
    const double amplitude = spectrum == SourceSpectrum::kPink ? 1.0 / std::sqrt(f * period) : 1.0;
    source[k] = amplitude * std::complex<double>(rng.Normal(), rng.Normal());
  }
  float* time = fftwf_alloc_real(period);
  fftwf_complex* freq = fftwf_alloc_complex(bins);
  const fftwf_plan plan = fftwf_plan_dft_c2r_1d(period, freq, time, FFTW_ESTIMATE);
  const int begin = (period - window) / 2;
  std::vector<std::vector<float>> out(delays.size(), std::vector<float>(window));
  double signal_power = 0.0;
  for (size_t m = 0; m < delays.size(); ++m) {
    for (int k = 0; k < bins; ++k) {
      // x(t - d) has spectrum X e^{-i w d}.
      const std::complex<double> v = source[k] * std::polar(1.0, -2.0 * M_PI * k * delays[m] / period);
      freq[k][0] = static_cast<float>(v.real());
      freq[k][1] = static_cast<float>(v.imag());
    }
    fftwf_execute(plan);
    for (int i = 0; i < window; ++i) out[m][i] = time[begin + i];
    if (m == 0)
      for (float v : out[0]) signal_power += static_cast<double>(v) * v / window;
  }
  fftwf_destroy_plan(plan);
  fftwf_free(freq);
  fftwf_free(time);
  if (std::isfinite(snr_db)) {
    const double noise_sd = std::sqrt(signal_power / std::pow(10.0, snr_db / 10.0));
    for (auto& channel : out)
      for (auto& v : channel) v += static_cast<float>(noise_sd * rng.Normal());
  }
  return out;
}

// Per-mic delays (samples) of a plane wave from unit direction u (array to source):
// t_m = -r_m . u / c, so the mic nearest the source hears it first.
inline std::vector<double> PlaneWaveDelays(const ArrayConfig& array, const Eigen::Vector3d& u) {
  std::vector<double> delays(array.mics.size());
  for (size_t m = 0; m < array.mics.size(); ++m) {
    const Eigen::Vector3d r(array.mics[m][0], array.mics[m][1], array.mics[m][2]);
    delays[m] = -r.dot(u) / array.speed_of_sound * array.sample_rate;
  }
  return delays;
}

// The circular7 ring (R = 0.1 m, 60 degree steps) with mic 0 at the centre, `centre_height`
// above the ring.
inline ArrayConfig Circular7(double centre_height) {
  ArrayConfig a;
  a.name = "circular7_h" + std::to_string(centre_height);
  a.mics.push_back({0.0, 0.0, centre_height});
  for (int i = 0; i < 6; ++i) a.mics.push_back({0.1 * std::cos(i * M_PI / 3), 0.1 * std::sin(i * M_PI / 3), 0.0});
  return a;
}

}  // namespace skyear::test
