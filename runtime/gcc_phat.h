// GCC-PHAT time differences of arrival of every microphone against mic 0 (the Responder's
// first step, Theorem 1 of the paper): TDoA_m = t_m - t_0 = argmax over lag of the
// generalised cross-correlation of a_m and a_0, so a mic nearer the source (hearing it
// first) gets a negative TDoA. The lag search of pair m is limited to what the geometry
// allows, |r_m - r_0| / c plus a margin, and the peak is located below one sample.
// Compute() runs in two public steps, Transform() and Correlate(), so a caller can read
// the spectra in between, subtract an expected noise cross-spectrum and weight each bin of
// each pair (the Responder's noise-aware weighting, runtime/responder.h).
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "audio/array.h"
#include "frontend/real_fft.h"

namespace skyear {

struct GccPhatOptions {
  // Lags this many samples beyond the geometric limit |r_m - r_0| / c are still searched:
  // mic positions and the speed of sound are never exact, and a true peak at the limit
  // needs its neighbours for the sub-sample fit.
  double max_lag_margin_samples = 2.0;
  double f_lo = 0.0;  // Hz; bins below are ignored. DC never carries a delay and is always dropped.
  double f_hi = 0.0;  // Hz; 0 means the Nyquist frequency
  // Cross-spectrum weight |X_m X_0^*|^-beta: 1 is full PHAT (phase only), 0 plain
  // cross-correlation; in between trades robustness to reverberation for SNR weighting.
  double beta = 1.0;
  // The correlation is evaluated on a grid of 1/upsample samples within one sample of the
  // best integer lag, by band-limited (trigonometric) interpolation of the cross-spectrum:
  // the values a zero-padded inverse FFT upsample times longer would give there. 1: integer lags only.
  int upsample = 4;
  // Fits a parabola through the best grid point and its two neighbours. Without it the
  // delay is quantised to 1/upsample samples.
  bool parabolic = true;

  template <class V>
  void Visit(V& v) {
    v("max_lag_margin_samples", max_lag_margin_samples);
    v("f_lo", f_lo);
    v("f_hi", f_hi);
    v("beta", beta);
    v("upsample", upsample);
    v("parabolic", parabolic);
  }
  void Validate() const;
};

// The correlation peak of mic m against mic 0. Correlation values are normalised so that a
// pure (even fractional) delay between the channels peaks at 1 over the band used.
struct TdoaEstimate {
  double tdoa_s = 0.0;       // t_m - t_0, seconds
  double lag_samples = 0.0;  // the same in samples (sub-sample)
  double peak = 0.0;         // correlation at the peak, <= 1
  // Highest other local maximum within the searched lags (more than one sample away from
  // the peak), 0 if none: near `peak` means an ambiguous delay.
  double second_peak = 0.0;
  // Peak over the mean |correlation| across all lags (the floor): large for a clean delay.
  double peak_to_mean = 0.0;
};

// The tdoa_s of each estimate, in mic order: the input EstimateDoa (runtime/doa.h) takes.
inline std::vector<double> TdoaSeconds(const std::vector<TdoaEstimate>& estimates) {
  std::vector<double> out(estimates.size());
  for (size_t m = 0; m < estimates.size(); ++m) out[m] = estimates[m].tdoa_s;
  return out;
}

// One instance serves one window length; it owns its FFT plans and every buffer, so
// Compute() allocates nothing after the first call. Not thread-safe: use one per thread.
class GccPhat {
 public:
  // Throws ConfigError for an invalid array or options, a band beyond Nyquist or empty,
  // and a window_samples below twice the largest lag searched.
  GccPhat(const ArrayConfig& array, int window_samples, const GccPhatOptions& options = {});

  int num_mics() const { return num_mics_; }
  int window_samples() const { return window_; }
  // window + largest lag + 2, zero-padded up to a size FFTW transforms fast.
  int fft_size() const { return fft_.size(); }
  int sample_rate() const { return sample_rate_; }
  // Largest |lag| searched for mic m (m >= 1), in whole samples.
  int max_lag_samples(int mic) const { return max_lag_[mic]; }
  // Bins of the spectra: bin k is at k * sample_rate() / fft_size() Hz.
  int num_bins() const { return fft_.num_bins(); }
  // The bins the correlation uses (from f_lo and f_hi), inclusive.
  int first_bin() const { return bin_lo_; }
  int last_bin() const { return bin_hi_; }

  // channels: num_mics() pointers, each to window_samples() samples of one mic, all over
  // the same time span. out gets num_mics() entries; out[0] is mic 0 against itself
  // (tdoa 0, peak 1). Throws InputError naming the channel for a wrong channel count, a
  // null pointer or a non-finite sample.
  void Compute(const std::vector<const float*>& channels, std::vector<TdoaEstimate>& out);
  // The same for channels held as vectors (each must hold window_samples() samples).
  std::vector<TdoaEstimate> Compute(const std::vector<std::vector<float>>& channels);

  // Compute() = Transform(channels) + Correlate(out).
  // Transform: the spectrum of `length` samples of every channel (0: window_samples();
  // shorter stretches are zero-padded to fft_size(), e.g. to estimate a noise spectrum on
  // the same bins), kept until the next Transform. Throws as Compute() does, and
  // ConfigError for a length outside 0..window_samples().
  void Transform(const std::vector<const float*>& channels, int length = 0);
  // Mic m's spectrum from the last Transform(), num_bins() values, unnormalised:
  // X[k] = sum_t x[t] e^{-2 pi i k t / fft_size()}.
  const std::vector<std::complex<float>>& spectrum(int mic) const { return spectra_[mic]; }
  // TDoAs of the spectra from the last Transform(). Both options are per pair: num_mics()
  // vectors of num_bins() values (index 0, mic 0 against itself, is unused and may be empty).
  // cross_offsets[m][k] is subtracted from the cross-spectrum X_m conj(X_0) at bin k before
  // the beta weighting: e.g. the cross-spectrum that directional noise is expected to
  // contribute, estimated (on the same scale: windows of window_samples()) before the
  // source began. bin_weights[m][k] >= 0 then multiplies the weighted cross-spectrum on top
  // of beta. The normalisation follows both, so a pure delay still peaks at 1. Throws
  // InputError naming the entry for a wrong size or a negative or non-finite value.
  void Correlate(std::vector<TdoaEstimate>& out, const std::vector<std::vector<float>>* bin_weights = nullptr,
                 const std::vector<std::vector<std::complex<float>>>* cross_offsets = nullptr);

 private:
  void LoadChannel(int mic, const float* samples, int length);
  // Correlation at every integer lag of the pair whose weighted cross-spectrum is in
  // cross_, unnormalised (divide by cross_norm_).
  void CrossCorrelate();
  TdoaEstimate FindPeak(int mic);
  // fine[upsample + j] = correlation at lag + j/upsample, j = +-1..+-(upsample-1)
  // (unnormalised, as corr_).
  void EvaluateFineGrid(int lag, std::vector<double>& fine);

  GccPhatOptions options_;
  int num_mics_;
  int window_;
  int sample_rate_;
  std::vector<int> max_lag_;
  RealFft fft_;          // r2c: a zero-padded window to its spectrum
  InverseRealFft ifft_;  // c2r: a weighted cross-spectrum to the correlation at every lag
  int bin_lo_, bin_hi_;  // bins used, inclusive

  RealFft::AlignedBuffer time_;                 // fft_size() reals: a zero-padded window
  std::vector<std::vector<std::complex<float>>> spectra_;  // per mic, num_bins()
  std::vector<std::complex<float>> cross_;      // weighted cross-spectrum of one pair (0 outside the band)
  double cross_norm_ = 0.0;                     // sum of |cross_| over the full Hermitian spectrum
  RealFft::AlignedBuffer inverse_in_;           // num_bins() complex values: a copy of cross_ for c2r, which destroys it
  std::vector<float> corr_;                     // fft_size() lags, index (lag mod fft_size)
  std::vector<float> magnitude_;                // |weighted cross-spectrum|, per bin
  std::vector<std::complex<float>> unit_circle_;  // e^{+2 pi i n / fft_size}
  // cos and sin of 2 pi k j / (upsample fft_size), row j-1 over the bins used, j = 1..upsample-1
  std::vector<float> fine_cos_, fine_sin_;
  std::vector<float> shifted_re_, shifted_im_;  // the cross-spectrum turned to the best integer lag
  std::vector<double> fine_;                    // corr(best + j/upsample) at fine_[upsample + j]
};

}  // namespace skyear
