// Tests for audio/resample: libsoxr keeps a tone's frequency, amplitude and timing.
#include "audio/resample.h"

#include <gtest/gtest.h>

#include <cmath>

namespace skyear {
namespace {

// Amplitude of the f Hz component of x (single-bin DFT).
double ToneAmplitude(const std::vector<float>& x, double f, int sr, size_t begin, size_t end) {
  double re = 0, im = 0;
  for (size_t i = begin; i < end; ++i) {
    re += x[i] * std::cos(2 * M_PI * f * i / sr);
    im -= x[i] * std::sin(2 * M_PI * f * i / sr);
  }
  return 2 * std::hypot(re, im) / (end - begin);
}

TEST(ResampleTest, ToneSurvivesUpAndDownSampling) {
  for (auto [in_rate, out_rate] : {std::pair{8000, 16000}, std::pair{44100, 16000}, std::pair{16000, 48000}}) {
    const int n = in_rate;  // 1 s
    std::vector<float> x(n);
    for (int i = 0; i < n; ++i) x[i] = static_cast<float>(0.5 * std::sin(2 * M_PI * 1000.0 * i / in_rate));
    const auto y = Resample(x, 1, in_rate, out_rate);
    ASSERT_EQ(y.size(), static_cast<size_t>(out_rate)) << in_rate << "->" << out_rate;
    // Away from the edges the 1 kHz tone keeps its amplitude within 0.1 dB.
    const double a = ToneAmplitude(y, 1000.0, out_rate, out_rate / 10, out_rate * 9 / 10);
    EXPECT_NEAR(20 * std::log10(a / 0.5), 0.0, 0.1) << in_rate << "->" << out_rate;
    // and no energy appears at an unrelated frequency (below -60 dB).
    EXPECT_LT(ToneAmplitude(y, 2700.0, out_rate, out_rate / 10, out_rate * 9 / 10), 0.5e-3);
  }
}

TEST(ResampleTest, EqualRatesReturnInputAndMultichannelKeepsChannelsApart) {
  const std::vector<float> x = {1, 2, 3};
  EXPECT_EQ(Resample(x, 1, 16000, 16000), x);
  std::vector<float> st(2 * 8000);
  for (int i = 0; i < 8000; ++i) st[2 * i] = static_cast<float>(0.5 * std::sin(2 * M_PI * 500.0 * i / 8000));
  const auto y = Resample(st, 2, 8000, 16000);
  ASSERT_EQ(y.size(), 2u * 16000);
  double right = 0;
  for (int i = 0; i < 16000; ++i) right = std::max(right, std::fabs(static_cast<double>(y[2 * i + 1])));
  EXPECT_LT(right, 1e-5) << "silent right channel stays silent";
}

// Found by tests/fuzz/audio_fuzzer (regressions/audio_fuzzer/one_frame_48k_soxr_null_output.wav):
// one frame at 48 kHz is 0 frames at 16 kHz, and soxr wrote through the null output pointer.
TEST(ResampleTest, TooFewFramesForOneOutputFrameGiveNoneNotACrash) {
  EXPECT_TRUE(Resample({0.5f}, 1, 48000, 16000).empty());
  EXPECT_TRUE(Resample(std::vector<float>(7, 0.1f), 7, 48000, 16000).empty());
  EXPECT_TRUE(Resample({}, 1, 16000, 48000).empty());
  EXPECT_EQ(Resample({0.5f, 0.5f, 0.5f}, 1, 48000, 16000).size(), 1u);
}

}  // namespace
}  // namespace skyear
