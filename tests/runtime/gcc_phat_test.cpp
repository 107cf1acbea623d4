// Tests for runtime/gcc_phat: fractional delays are recovered below a twentieth of a
// sample, the sign is t_m - t_0, peaks beyond the geometric lag limit are ignored, the
// band limits are honoured, repeated calls agree, and bad input is refused by name.
#include "runtime/gcc_phat.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <new>

#include "core/options.h"
#include "core/rng.h"
#include "tests/runtime/plane_wave.h"
#include "tests/test_util.h"

// Counts every allocation of the test binary, to check the hot path makes none.
std::atomic<long> g_allocations{0};
void* operator new(size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
// Not inlined, so the compiler does not pair free() with operator new at the call sites.
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, size_t) noexcept { std::free(p); }

namespace skyear {
namespace {

using test::ExpectThrowNaming;

constexpr double kNoiseless = std::numeric_limits<double>::infinity();
constexpr int kWindow = 24000;  // 0.5 s at 48 kHz

// Random per-mic delays within 80% of each pair's geometric limit.
std::vector<double> RandomDelays(const ArrayConfig& array, Rng& rng) {
  std::vector<double> d(array.mics.size(), 0.0);
  for (size_t m = 1; m < d.size(); ++m) {
    const auto& r = array.mics[m];
    const auto& r0 = array.mics[0];
    const double limit = std::hypot(r[0] - r0[0], r[1] - r0[1], r[2] - r0[2]) / array.speed_of_sound * array.sample_rate;
    d[m] = rng.Uniform(-0.8, 0.8) * limit;
  }
  return d;
}

double MaxLagError(GccPhat& gcc, const std::vector<double>& delays, const std::vector<std::vector<float>>& x) {
  const auto est = gcc.Compute(x);
  double worst = 0.0;
  for (size_t m = 1; m < delays.size(); ++m) worst = std::max(worst, std::abs(est[m].lag_samples - delays[m]));
  return worst;
}

TEST(GccPhatTest, NoiselessFractionalDelaysAreRecoveredWithinATwentiethOfASample) {
  const ArrayConfig array = test::Circular7(0.02);
  GccPhat gcc(array, kWindow);
  GccPhatOptions integer_only;
  integer_only.upsample = 1;
  GccPhat gcc_parabolic(array, kWindow, integer_only);
  Rng rng(11);
  double worst = 0.0, worst_parabolic = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const auto delays = RandomDelays(array, rng);
    const auto x = test::DelayedSignals(delays, kWindow, kNoiseless, 100 + trial);
    worst = std::max(worst, MaxLagError(gcc, delays, x));
    worst_parabolic = std::max(worst_parabolic, MaxLagError(gcc_parabolic, delays, x));
  }
  std::printf("max |lag error| over 60 fractional delays: %.4f samples (upsample 4 + parabola), %.4f (parabola "
              "on integer lags)\n",
              worst, worst_parabolic);
  EXPECT_LT(worst, 0.05);
  // The fine grid is what buys the accuracy: a parabola through integer lags is biased.
  EXPECT_GT(worst_parabolic, worst);
}

TEST(GccPhatTest, PinkNoiseDelaysAreRecoveredToo) {
  const ArrayConfig array = test::Circular7(0.02);
  GccPhat gcc(array, kWindow);
  Rng rng(12);
  const auto delays = RandomDelays(array, rng);
  const auto x = test::DelayedSignals(delays, kWindow, kNoiseless, 7, test::SourceSpectrum::kPink);
  EXPECT_LT(MaxLagError(gcc, delays, x), 0.05);
}

TEST(GccPhatTest, TdoaIsArrivalAtMicMinusArrivalAtMicZero) {
  // Integer delays applied in the time domain, independent of any FFT convention:
  // mic 1 hears the source 5 samples after mic 0, mic 2 three samples before it.
  const ArrayConfig array = test::Circular7(0.02);
  Rng rng(3);
  std::vector<float> source(kWindow + 100);
  for (auto& v : source) v = static_cast<float>(rng.Normal());
  const int shift[7] = {0, 5, -3, 0, 1, -1, 2};
  std::vector<std::vector<float>> x(7, std::vector<float>(kWindow));
  for (int m = 0; m < 7; ++m)
    for (int i = 0; i < kWindow; ++i) x[m][i] = source[50 + i - shift[m]];
  GccPhat gcc(array, kWindow);
  const auto est = gcc.Compute(x);
  for (int m = 1; m < 7; ++m) {
    EXPECT_NEAR(est[m].lag_samples, shift[m], 0.01) << "mic " << m;
    EXPECT_NEAR(est[m].tdoa_s, shift[m] / 48000.0, 0.01 / 48000.0) << "mic " << m;
    EXPECT_GT(est[m].peak, 0.95) << "a pure delay peaks at 1";
    EXPECT_LT(est[m].second_peak, 0.2);
  }
  EXPECT_LT(est[2].tdoa_s, 0) << "a mic that hears the source first has a negative TDoA";
  EXPECT_EQ(est[0].tdoa_s, 0.0);
}

TEST(GccPhatTest, PeaksBeyondTheGeometricLagLimitAreIgnored) {
  // Mic 1 also carries a twice-as-strong independent interferer that reaches it 20
  // samples after mic 0: a delay the geometry (0.1 m, ~14 samples) cannot produce.
  ArrayConfig array = test::Circular7(0.0);
  array.mics.resize(2);
  GccPhat gcc(array, kWindow);
  const int beyond = gcc.max_lag_samples(1) + 6;
  const auto source = test::DelayedSignals({0.0, 4.3}, kWindow, kNoiseless, 21);
  const auto interferer = test::DelayedSignals({0.0, static_cast<double>(beyond)}, kWindow, kNoiseless, 22);
  std::vector<std::vector<float>> x = source;
  for (int m = 0; m < 2; ++m)
    for (int i = 0; i < kWindow; ++i) x[m][i] += 2.0f * interferer[m][i];

  EXPECT_NEAR(gcc.Compute(x)[1].lag_samples, 4.3, 0.1);
  // The premise: with the limit widened the interferer is the stronger peak.
  GccPhatOptions wide;
  wide.max_lag_margin_samples = 30;
  GccPhat unlimited(array, kWindow, wide);
  EXPECT_NEAR(unlimited.Compute(x)[1].lag_samples, beyond, 0.1);
}

TEST(GccPhatTest, BandLimitsSelectTheBandThatCarriesTheSource) {
  // Below 1 kHz a strong coherent rumble arrives with one delay, above it the source with
  // another; f_lo = 1 kHz must see only the source.
  ArrayConfig array = test::Circular7(0.0);
  array.mics.resize(2);
  const double f = 1.0 / 48000.0;
  const auto rumble = test::DelayedSignals({0.0, -6.0}, kWindow, kNoiseless, 31, test::SourceSpectrum::kWhite, 0.0, 900 * f);
  const auto source = test::DelayedSignals({0.0, 3.6}, kWindow, kNoiseless, 32, test::SourceSpectrum::kWhite, 1100 * f, 0.5);
  std::vector<std::vector<float>> x = source;
  for (int m = 0; m < 2; ++m)
    for (int i = 0; i < kWindow; ++i) x[m][i] += 30.0f * rumble[m][i];
  GccPhatOptions band;
  band.f_lo = 1000;
  band.beta = 0.0;  // plain correlation: the rumble's power would dominate everywhere
  GccPhat banded(array, kWindow, band);
  EXPECT_NEAR(banded.Compute(x)[1].lag_samples, 3.6, 0.05);
  band.f_lo = 0;
  band.f_hi = 800;
  GccPhat low(array, kWindow, band);
  EXPECT_NEAR(low.Compute(x)[1].lag_samples, -6.0, 0.1);
}

TEST(GccPhatTest, NoisyChannelsGiveLowerPeaksAndRepeatedCallsAgree) {
  const ArrayConfig array = test::Circular7(0.02);
  GccPhat gcc(array, kWindow);
  const std::vector<double> delays = {0, 1.5, -2.25, 3.1, -4.4, 0.7, -0.2};
  const auto clean = test::DelayedSignals(delays, kWindow, kNoiseless, 41);
  const auto noisy = test::DelayedSignals(delays, kWindow, -10.0, 41);
  const auto a = gcc.Compute(clean);
  const auto b = gcc.Compute(noisy);
  const auto c = gcc.Compute(clean);
  for (int m = 1; m < 7; ++m) {
    EXPECT_EQ(a[m].lag_samples, c[m].lag_samples) << "buffers carry nothing between calls";
    EXPECT_EQ(a[m].peak, c[m].peak);
    EXPECT_LT(b[m].peak, 0.5 * a[m].peak);
    EXPECT_LT(b[m].peak_to_mean, a[m].peak_to_mean);
    EXPECT_NEAR(b[m].lag_samples, delays[m], 0.3) << "-10 dB is still enough at 0.5 s";
  }
  // Silence has no delay to find and must not produce NaN.
  const std::vector<std::vector<float>> silence(7, std::vector<float>(kWindow, 0.0f));
  for (const auto& e : gcc.Compute(silence)) EXPECT_TRUE(std::isfinite(e.tdoa_s) && std::isfinite(e.peak));
}

TEST(GccPhatTest, RepeatedCallsAllocateNothing) {
  const ArrayConfig array = test::Circular7(0.02);
  GccPhat gcc(array, kWindow);
  const auto x = test::DelayedSignals({0, 1.5, -2.25, 3.1, -4.4, 0.7, -0.2}, kWindow, 0.0, 51);
  std::vector<const float*> channels;
  for (const auto& c : x) channels.push_back(c.data());
  std::vector<TdoaEstimate> out;
  const long first = g_allocations;
  gcc.Compute(channels, out);  // sizes `out` once
  EXPECT_GT(g_allocations - first, 0) << "the counter sees that allocation";
  const long before = g_allocations;
  for (int i = 0; i < 3; ++i) gcc.Compute(channels, out);
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_NEAR(out[4].lag_samples, -4.4, 0.2);
}

TEST(GccPhatTest, BadInputIsRefusedNamingTheField) {
  const ArrayConfig array = test::Circular7(0.02);
  GccPhat gcc(array, 4800);
  std::vector<std::vector<float>> x(7, std::vector<float>(4800, 0.1f));
  ExpectThrowNaming<InputError>([&] { gcc.Compute(std::vector<std::vector<float>>(6, x[0])); }, "channels: expected 7");
  x[3][100] = std::numeric_limits<float>::quiet_NaN();
  ExpectThrowNaming<InputError>([&] { gcc.Compute(x); }, "channels[3]");
  x[3][100] = std::numeric_limits<float>::infinity();
  ExpectThrowNaming<InputError>([&] { gcc.Compute(x); }, "channels[3]");
  x[3][100] = 0.0f;
  x[2].resize(100);
  ExpectThrowNaming<InputError>([&] { gcc.Compute(x); }, "channels[2]");
  std::vector<TdoaEstimate> out;
  ExpectThrowNaming<InputError>([&] { gcc.Compute(std::vector<const float*>(7, nullptr), out); }, "channels[0]");

  // On the flat ring the largest lag searched is ceil(0.1 m / 343 m/s x 48 kHz + 2) = 16
  // samples; the window must hold twice that.
  const ArrayConfig flat = test::Circular7(0.0);
  EXPECT_EQ(GccPhat(flat, 4800).max_lag_samples(1), 16);
  ExpectThrowNaming<ConfigError>([&] { GccPhat(flat, 10); }, "window_samples");
  ExpectThrowNaming<ConfigError>([&] { GccPhat(flat, 31); }, "window_samples");
  EXPECT_NO_THROW(GccPhat(flat, 32));

  GccPhatOptions o;
  o.beta = 1.5;
  ExpectThrowNaming<ConfigError>([&] { GccPhat(array, 4800, o); }, "gcc_phat.beta");
  o = {};
  o.f_hi = 30000;
  ExpectThrowNaming<ConfigError>([&] { GccPhat(array, 4800, o); }, "gcc_phat.f_hi");
  o = {};
  o.f_lo = 5000;
  o.f_hi = 4000;
  ExpectThrowNaming<ConfigError>([&] { GccPhat(array, 4800, o); }, "gcc_phat.f_hi");
  o = {};
  o.upsample = 0;
  ExpectThrowNaming<ConfigError>([&] { GccPhat(array, 4800, o); }, "gcc_phat.upsample");
  o = {};
  o.max_lag_margin_samples = -1;
  ExpectThrowNaming<ConfigError>([&] { GccPhat(array, 4800, o); }, "gcc_phat.max_lag_margin_samples");
  ArrayConfig one_mic = array;
  one_mic.mics.resize(1);
  ExpectThrowNaming<ConfigError>([&] { GccPhat(one_mic, 4800); }, "array.mics");
}

TEST(GccPhatTest, OptionsRoundTripThroughYaml) {
  GccPhatOptions o;
  o.f_lo = 200;
  o.beta = 0.7;
  o.upsample = 8;
  o.parabolic = false;
  GccPhatOptions back;
  ReadOptions(YAML::Load(OptionsToString(o)), "test", back);
  EXPECT_EQ(back.f_lo, 200);
  EXPECT_EQ(back.beta, 0.7);
  EXPECT_EQ(back.upsample, 8);
  EXPECT_FALSE(back.parabolic);
  EXPECT_THROW(ReadOptions(YAML::Load("{phat: 1}"), "test", back), ConfigError);
}

}  // namespace
}  // namespace skyear
