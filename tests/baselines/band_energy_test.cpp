// Tests for baselines/band_energy: a 1 kHz burst 20 dB above white noise raises the scores
// of the windows that contain it; a 6 kHz burst (outside 300-4000 Hz) does not; the
// running floor stays near the noise energy.
#include "baselines/band_energy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

std::vector<float> NoiseWithBurst(double burst_hz, double amplitude) {
  const int sr = 16000;
  Rng rng(11);
  std::vector<float> x(sr * 6);
  for (size_t i = 0; i < x.size(); ++i) {
    x[i] = static_cast<float>(0.01 * (rng.Uniform() - 0.5));
    if (i >= 3 * sr && i < 4 * sr) x[i] += static_cast<float>(amplitude * std::sin(2 * M_PI * burst_hz * i / sr));
  }
  return x;
}

TEST(BandEnergyTest, BurstInBandRaisesItsWindowsOnly) {
  const FrontendOptions frontend;
  BandEnergyDetector detector(frontend, BandEnergyOptions{});
  const WindowLayout layout{16000, frontend.ClipSamples(), 8000};
  const auto scores = detector.ScoreWindows(NoiseWithBurst(1000, 0.05), layout);
  ASSERT_EQ(static_cast<int64_t>(scores.size()), layout.Count(16000 * 6));
  // Windows 0-3 end before 3 s; window 6 covers [3, 3.96) s.
  for (int w = 0; w <= 3; ++w) EXPECT_LT(scores[w], 2.0) << w;
  EXPECT_GT(scores[6], 20.0);  // a tone ~20 dB over the in-band noise
  const auto outside = detector.ScoreWindows(NoiseWithBurst(6000, 0.05), layout);
  EXPECT_LT(outside[6], 2.0);
}

TEST(BandEnergyTest, FloorTracksTheNoise) {
  const FrontendOptions frontend;
  BandEnergyDetector detector(frontend, BandEnergyOptions{});
  std::vector<double> energy, floor;
  detector.EnergyAndFloor(NoiseWithBurst(1000, 0.0), &energy, &floor);
  double mean = 0;
  for (double e : energy) mean += e / energy.size();
  EXPECT_NEAR(floor[floor.size() / 2], mean, 3.0);  // dB
}

TEST(BandEnergyTest, BandWithoutMelBinsIsAConfigError) {
  BandEnergyOptions o;
  o.f_low_hz = 1000;
  o.f_high_hz = 1001;
  EXPECT_THROW(BandEnergyDetector(FrontendOptions{}, o), ConfigError);
  o.f_high_hz = 500;
  EXPECT_THROW(o.Validate(), ConfigError);
}

}  // namespace
}  // namespace skyear
