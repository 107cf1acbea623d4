// GCC-PHAT over a microphone array (see gcc_phat.h).
#include "runtime/gcc_phat.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void GccPhatOptions::Validate() const {
  if (!(max_lag_margin_samples >= 0) || !std::isfinite(max_lag_margin_samples))
    throw ConfigError("gcc_phat.max_lag_margin_samples: expected a number >= 0, got " +
                      std::to_string(max_lag_margin_samples));
  if (!(f_lo >= 0) || !std::isfinite(f_lo))
    throw ConfigError("gcc_phat.f_lo: expected a frequency >= 0 Hz, got " + std::to_string(f_lo));
  if (!(f_hi >= 0) || !std::isfinite(f_hi))
    throw ConfigError("gcc_phat.f_hi: expected a frequency >= 0 Hz (0: Nyquist), got " + std::to_string(f_hi));
  if (f_hi > 0 && f_hi <= f_lo)
    throw ConfigError("gcc_phat.f_hi: expected f_hi > f_lo (" + std::to_string(f_lo) + " Hz), got " +
                      std::to_string(f_hi));
  if (!(beta >= 0 && beta <= 1)) throw ConfigError("gcc_phat.beta: expected 0 <= beta <= 1, got " + std::to_string(beta));
  if (upsample < 1 || upsample > 64)
    throw ConfigError("gcc_phat.upsample: expected 1..64, got " + std::to_string(upsample));
}

namespace {

const GccPhatOptions& Validated(const GccPhatOptions& options) {
  options.Validate();
  return options;
}

// Per-pair lag limits; validates the array and the window length against them.
std::vector<int> MaxLags(const ArrayConfig& array, const GccPhatOptions& options, int window_samples) {
  array.Validate();
  std::vector<int> lags(array.mics.size(), 0);
  const auto& r0 = array.mics[0];
  for (size_t m = 1; m < array.mics.size(); ++m) {
    const auto& r = array.mics[m];
    const double distance = std::hypot(r[0] - r0[0], r[1] - r0[1], r[2] - r0[2]);
    lags[m] = static_cast<int>(
        std::ceil(distance / array.speed_of_sound * array.sample_rate + options.max_lag_margin_samples));
  }
  const int largest = *std::max_element(lags.begin(), lags.end());
  if (window_samples < 2 * largest || window_samples < 2)
    throw ConfigError("gcc_phat: window_samples: expected >= 2 x the largest lag searched (2 x " +
                      std::to_string(largest) + " samples for array '" + array.name + "'), got " +
                      std::to_string(window_samples));
  return lags;
}

// FFTW (planned with FFTW_ESTIMATE, as RealFft does) was measured here 2-4x faster for a
// half size 2^a x {1, 3, 5, 9, 15} than for other 5-smooth sizes nearby (e.g. 12288 against
// 12150 for a 0.5 s window at 48 kHz). That was for a half-size complex FFT; FFTW's r2c and
// c2r plans for these even sizes still split off a factor 2 and run a half-size complex FFT
// (rdft2-ct-dit/2), and r2c of 24576 points was measured about 1.5x faster than of 24300.
bool IsFastHalfSize(int n) {
  int threes = 0, fives = 0;
  while (n % 3 == 0) n /= 3, ++threes;
  while (n % 5 == 0) n /= 5, ++fives;
  while (n % 2 == 0) n /= 2;
  return n == 1 && threes <= 2 && fives <= 1;
}

// Linear (not circular) correlation at every lag searched, and one more on each side for
// the sub-sample fit, needs window + max_lag + 1 zero-padded samples. The size is even (RealFft
// needs it) and chosen by its half.
int FftSizeFor(int window_samples, const std::vector<int>& max_lags) {
  const int largest = *std::max_element(max_lags.begin(), max_lags.end());
  int half = (window_samples + largest + 2 + 1) / 2;
  while (!IsFastHalfSize(half)) ++half;
  return 2 * half;
}

}  // namespace

GccPhat::GccPhat(const ArrayConfig& array, int window_samples, const GccPhatOptions& options)
    : options_(Validated(options)),
      num_mics_(array.num_mics()),
      window_(window_samples),
      sample_rate_(array.sample_rate),
      max_lag_(MaxLags(array, options, window_samples)),
      fft_(FftSizeFor(window_samples, max_lag_)),
      ifft_(fft_.size()) {
  const int n = fft_.size(), bins = fft_.num_bins();
  const double nyquist = sample_rate_ / 2.0;
  if (options_.f_hi > nyquist + 1e-9)
    throw ConfigError("gcc_phat.f_hi: expected <= sample_rate/2 (" + std::to_string(nyquist) + " Hz), got " +
                      std::to_string(options_.f_hi));
  bin_lo_ = std::max(1, static_cast<int>(std::ceil(options_.f_lo * n / sample_rate_)));
  bin_hi_ = options_.f_hi > 0 ? std::min(bins - 1, static_cast<int>(std::floor(options_.f_hi * n / sample_rate_)))
                              : bins - 1;
  if (bin_lo_ > bin_hi_)
    throw ConfigError("gcc_phat.f_lo: the band [" + std::to_string(options_.f_lo) + ", " +
                      std::to_string(options_.f_hi > 0 ? options_.f_hi : nyquist) +
                      "] Hz holds no FFT bin of a " + std::to_string(n) + "-point FFT");

  time_ = RealFft::Allocate(n);
  spectra_.assign(num_mics_, std::vector<std::complex<float>>(bins));
  cross_.assign(bins, 0.0f);
  inverse_in_ = RealFft::Allocate(2 * static_cast<size_t>(bins));
  corr_.resize(n);
  unit_circle_.resize(n);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    unit_circle_[i] = {static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a))};
  }
  const int used = bin_hi_ - bin_lo_ + 1, offsets = options_.upsample - 1;
  magnitude_.assign(bins, 0.0f);
  shifted_re_.resize(used);
  shifted_im_.resize(used);
  fine_cos_.resize(static_cast<size_t>(offsets) * used);
  fine_sin_.resize(static_cast<size_t>(offsets) * used);
  for (int j = 1; j <= offsets; ++j)
    for (int k = bin_lo_; k <= bin_hi_; ++k) {
      const double a = 2.0 * M_PI * k * j / (static_cast<double>(n) * options_.upsample);
      const size_t at = static_cast<size_t>(j - 1) * used + (k - bin_lo_);
      fine_cos_[at] = static_cast<float>(std::cos(a));
      fine_sin_[at] = static_cast<float>(std::sin(a));
    }
  fine_.resize(2 * options_.upsample + 1);
}

void GccPhat::LoadChannel(int mic, const float* samples, int length) {
  // x * 0 is 0 for every finite x and NaN otherwise, so one (vectorised) sum checks the
  // whole window.
  const float poison = (Eigen::Map<const Eigen::ArrayXf>(samples, length) * 0.0f).sum();
  if (poison != 0.0f)
    throw InputError("gcc_phat: channels[" + std::to_string(mic) + "] holds a NaN or infinite sample");
  float* t = time_.get();
  std::copy(samples, samples + length, t);
  std::fill(t + length, t + fft_.size(), 0.0f);
  fft_.Forward(t, spectra_[mic].data());
}

void GccPhat::CrossCorrelate() {
  // corr(lag) = sum_k H[k] e^{+2 pi i k lag / n} over the full Hermitian spectrum (H[n-k] =
  // conj H[k]) is FFTW's unnormalised c2r of the num_bins() values of cross_, and it lands at
  // corr_[lag mod n]. c2r overwrites its input and EvaluateFineGrid() still needs cross_, so
  // it runs on a copy (one pass over num_bins() values): planning it with FFTW_PRESERVE_INPUT
  // instead was slightly slower in most runs here. The copy also restores the zeros outside the
  // band that the previous c2r clobbered. c2r reads only the real parts of DC and Nyquist.
  auto* h = reinterpret_cast<std::complex<float>*>(inverse_in_.get());
  std::copy(cross_.begin(), cross_.end(), h);
  ifft_.Backward(h, corr_.data());
}

void GccPhat::EvaluateFineGrid(int lag, std::vector<double>& fine) {
  const int n = fft_.size(), half = n / 2, u = options_.upsample, used = bin_hi_ - bin_lo_ + 1;
  // D_k = h_k C_k e^{i w_k lag}; h_k = 2 counts the conjugate bin, except at Nyquist.
  const int64_t step = ((lag % n) + n) % n;
  int64_t index = (static_cast<int64_t>(bin_lo_) * step) % n;
  for (int k = bin_lo_; k <= bin_hi_; ++k) {
    const float h = k == half ? 1.0f : 2.0f;
    const float cr = cross_[k].real(), ci = cross_[k].imag();
    const float er = unit_circle_[index].real(), ei = unit_circle_[index].imag();
    shifted_re_[k - bin_lo_] = h * (cr * er - ci * ei);
    shifted_im_[k - bin_lo_] = h * (cr * ei + ci * er);
    index += step;
    if (index >= n) index -= n;
  }
  // With T = e^{i w_k j/u}: Re(D T) = Dr Tr - Di Ti at lag + j/u and Re(D conj T) =
  // Dr Tr + Di Ti at lag - j/u, so each offset costs two dot products for both signs.
  const Eigen::Map<const Eigen::VectorXf> dr(shifted_re_.data(), used), di(shifted_im_.data(), used);
  for (int j = 1; j < u; ++j) {
    const size_t row = static_cast<size_t>(j - 1) * used;
    const double a = dr.dot(Eigen::Map<const Eigen::VectorXf>(fine_cos_.data() + row, used));
    const double b = di.dot(Eigen::Map<const Eigen::VectorXf>(fine_sin_.data() + row, used));
    fine[u + j] = a - b;
    fine[u - j] = a + b;
  }
}

TdoaEstimate GccPhat::FindPeak(int mic) {
  const int n = fft_.size(), limit = max_lag_[mic], u = options_.upsample;
  auto at = [&](int lag) { return static_cast<double>(corr_[(lag + n) % n]); };
  TdoaEstimate est;
  if (cross_norm_ <= 0) return est;  // silence in either channel: no delay to find
  int best = -limit;
  for (int lag = -limit + 1; lag <= limit; ++lag)
    if (at(lag) > at(best)) best = lag;
  double second = 0.0;
  for (int lag = -limit; lag <= limit; ++lag)
    if (std::abs(lag - best) > 1 && at(lag) >= at(lag - 1) && at(lag) >= at(lag + 1)) second = std::max(second, at(lag));
  const double mean_abs = Eigen::Map<const Eigen::ArrayXf>(corr_.data(), n).abs().sum() / n;

  fine_[0] = at(best - 1);
  fine_[u] = at(best);
  fine_[2 * u] = at(best + 1);
  if (u > 1) EvaluateFineGrid(best, fine_);
  int j_best = 0;
  for (int j = -u; j <= u; ++j)
    if (fine_[u + j] > fine_[u + j_best]) j_best = j;
  double offset = 0.0, peak = fine_[u + j_best];
  if (options_.parabolic && std::abs(j_best) < u) {
    const double y_minus = fine_[u + j_best - 1], y0 = fine_[u + j_best], y_plus = fine_[u + j_best + 1];
    const double curvature = y_minus - 2.0 * y0 + y_plus;
    if (curvature < 0) {
      offset = std::clamp(0.5 * (y_minus - y_plus) / curvature, -0.5, 0.5);
      peak = y0 - 0.25 * (y_minus - y_plus) * offset;
    }
  }
  est.lag_samples = best + (j_best + offset) / u;
  est.tdoa_s = est.lag_samples / sample_rate_;
  est.peak = peak / cross_norm_;
  est.second_peak = second / cross_norm_;
  est.peak_to_mean = mean_abs > 0 ? peak / mean_abs : 0.0;
  return est;
}

void GccPhat::Compute(const std::vector<const float*>& channels, std::vector<TdoaEstimate>& out) {
  Transform(channels);
  Correlate(out);
}

void GccPhat::Transform(const std::vector<const float*>& channels, int length) {
  if (static_cast<int>(channels.size()) != num_mics_)
    throw InputError("gcc_phat: channels: expected " + std::to_string(num_mics_) + " channels (one per mic), got " +
                     std::to_string(channels.size()));
  if (length < 0 || length > window_)
    throw ConfigError("gcc_phat: length: expected 0 (the window) .. " + std::to_string(window_) +
                      " samples, got " + std::to_string(length));
  for (int m = 0; m < num_mics_; ++m)
    if (!channels[m]) throw InputError("gcc_phat: channels[" + std::to_string(m) + "] is null");
  for (int m = 0; m < num_mics_; ++m) LoadChannel(m, channels[m], length == 0 ? window_ : length);
}

namespace {

// Checks one per-pair option of Correlate(): num_mics vectors of `bins` values, and `valid`
// for every value in the band (the sizes first, so the values can be read).
template <class T, class Valid>
void CheckPerPair(const std::vector<std::vector<T>>& option, const char* field, const char* expectation, int num_mics,
                  int bins, int lo, int hi, Valid valid) {
  if (static_cast<int>(option.size()) != num_mics)
    throw InputError(std::string("gcc_phat: ") + field + ": expected " + std::to_string(num_mics) +
                     " vectors (one per mic), got " + std::to_string(option.size()));
  for (int m = 1; m < num_mics; ++m) {
    const auto& v = option[m];
    auto name = [&] { return std::string("gcc_phat: ") + field + "[" + std::to_string(m) + "]"; };
    if (static_cast<int>(v.size()) != bins)
      throw InputError(name() + ": expected " + std::to_string(bins) + " values (num_bins), got " + std::to_string(v.size()));
    bool bad = false;
    for (int k = lo; k <= hi; ++k) bad |= !valid(v[k]);
    if (bad) throw InputError(name() + ": expected " + expectation);
  }
}

// NaN fails every comparison, so these refuse it too.
bool FiniteNonNegative(float w) { return w >= 0.0f && w <= std::numeric_limits<float>::max(); }
bool FiniteComplex(std::complex<float> c) {
  return std::abs(c.real()) <= std::numeric_limits<float>::max() && std::abs(c.imag()) <= std::numeric_limits<float>::max();
}

}  // namespace

void GccPhat::Correlate(std::vector<TdoaEstimate>& out, const std::vector<std::vector<float>>* bin_weights,
                        const std::vector<std::vector<std::complex<float>>>* cross_offsets) {
  const int bins = fft_.num_bins(), used = bin_hi_ - bin_lo_ + 1;
  if (bin_weights)
    CheckPerPair(*bin_weights, "bin_weights", "finite weights >= 0", num_mics_, bins, bin_lo_, bin_hi_, FiniteNonNegative);
  if (cross_offsets)
    CheckPerPair(*cross_offsets, "cross_offsets", "finite values", num_mics_, bins, bin_lo_, bin_hi_, FiniteComplex);

  out.assign(num_mics_, TdoaEstimate{});
  out[0].peak = 1.0;
  const int half = fft_.size() / 2;
  const bool full_phat = options_.beta == 1.0, plain = options_.beta == 0.0;
  const float exponent = static_cast<float>(-0.5 * options_.beta);
  const auto& x0 = spectra_[0];
  for (int m = 1; m < num_mics_; ++m) {
    const auto& xm = spectra_[m];
    const float* extra = bin_weights ? (*bin_weights)[m].data() : nullptr;
    const std::complex<float>* offset = cross_offsets ? (*cross_offsets)[m].data() : nullptr;
    // Written out, branch-free, so it vectorises: std::complex's operator* checks for NaN
    // through a library call.
    for (int k = bin_lo_; k <= bin_hi_; ++k) {
      const float ar = xm[k].real(), ai = xm[k].imag(), br = x0[k].real(), bi = x0[k].imag();
      float cr = ar * br + ai * bi, ci = ai * br - ar * bi;  // X_m conj(X_0)
      if (offset) cr -= offset[k].real(), ci -= offset[k].imag();
      const float power = cr * cr + ci * ci;
      const float weight = power > 0 ? (full_phat ? 1.0f / std::sqrt(power) : plain ? 1.0f : std::pow(power, exponent)) : 0.0f;
      cross_[k] = {cr * weight, ci * weight};
      magnitude_[k] = full_phat ? (power > 0 ? 1.0f : 0.0f) : std::sqrt(power) * weight;
    }
    if (extra)
      for (int k = bin_lo_; k <= bin_hi_; ++k) {
        cross_[k] *= extra[k];
        magnitude_[k] *= extra[k];
      }
    // Every bin but Nyquist stands for itself and its conjugate.
    const double in_band = Eigen::Map<const Eigen::ArrayXf>(magnitude_.data() + bin_lo_, used).sum();
    cross_norm_ = 2.0 * in_band - (bin_hi_ == half ? magnitude_[half] : 0.0f);
    CrossCorrelate();
    out[m] = FindPeak(m);
  }
}

std::vector<TdoaEstimate> GccPhat::Compute(const std::vector<std::vector<float>>& channels) {
  if (static_cast<int>(channels.size()) != num_mics_)
    throw InputError("gcc_phat: channels: expected " + std::to_string(num_mics_) + " channels (one per mic), got " +
                     std::to_string(channels.size()));
  std::vector<const float*> pointers(channels.size());
  for (size_t m = 0; m < channels.size(); ++m) {
    if (static_cast<int>(channels[m].size()) != window_)
      throw InputError("gcc_phat: channels[" + std::to_string(m) + "]: expected " + std::to_string(window_) +
                       " samples (window_samples), got " + std::to_string(channels[m].size()));
    pointers[m] = channels[m].data();
  }
  std::vector<TdoaEstimate> out;
  Compute(pointers, out);
  return out;
}

}  // namespace skyear
