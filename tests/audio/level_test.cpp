// Tests for audio/level: active-part RMS, calibration to dB SPL, propagation laws.
#include "audio/level.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

TEST(LevelTest, SineRmsIsMinus3dBOfPeak) {
  std::vector<float> x(16000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(std::sin(2 * M_PI * 100.0 * i / 16000));
  EXPECT_NEAR(RmsDbfs(x.data(), x.size()), -3.0103, 1e-3);
}

TEST(LevelTest, ActiveLevelIgnoresPauses) {
  // 1 s of noise at -20 dBFS RMS followed by 3 s of near silence (-80 dBFS).
  Rng rng(3);
  std::vector<float> x(4 * 16000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>((i < 16000 ? 0.1 : 1e-4) * rng.Normal());
  const ActiveLevelOptions o;
  EXPECT_NEAR(ActiveLevelDbfs(x.data(), x.size(), 16000, o), -20.0, 0.2);
  EXPECT_NEAR(RmsDbfs(x.data(), x.size()), -26.0, 0.3) << "plain RMS is lowered by the pause";
}

TEST(LevelTest, GainReachesTargetSpl) {
  // A recording at -30 dBFS, full scale 120 dB SPL, target 75 dB SPL -> -45 dBFS: gain -15 dB.
  EXPECT_NEAR(20 * std::log10(GainToLevel(-30.0, 75.0, 120.0)), -15.0, 1e-12);
  EXPECT_DOUBLE_EQ(GainToLevel(-300.0, 75.0, 120.0), 0.0);
  EXPECT_DOUBLE_EQ(DbfsToDbSpl(-45.0, 120.0), 75.0);
}

TEST(LevelTest, AttenuationMatchesClosedFormOfEachLaw) {
  PropagationOptions amp;  // amplitude law, alpha 2: level falls 40 log10(d) dB
  amp.law = "amplitude";
  amp.alpha = 2.0;
  PropagationOptions inten;
  inten.law = "intensity";
  inten.alpha = 2.0;  // intensity law, alpha 2: free field, 20 log10(d) dB
  PropagationOptions forest;
  forest.law = "amplitude";
  forest.alpha = 2.5;
  for (double d : {1.0, 2.0, 5.0, 15.0, 50.0}) {
    EXPECT_NEAR(PropagationGain(amp, d), std::pow(d, -2.0), 1e-15) << d;
    EXPECT_NEAR(20 * std::log10(PropagationGain(amp, d)), -40 * std::log10(d), 1e-9) << d;
    EXPECT_NEAR(PropagationGain(inten, d), 1.0 / d, 1e-15) << d;
    EXPECT_NEAR(20 * std::log10(PropagationGain(forest, d)), -50 * std::log10(d), 1e-9) << d;
  }
  EXPECT_DOUBLE_EQ(PropagationGain(amp, 0.5), 1.0) << "no gain inside the reference distance";
}

TEST(LevelTest, PropagationValidation) {
  PropagationOptions p;
  p.law = "inverse-cube";
  try {
    p.Validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("propagation.law: expected amplitude|intensity"), std::string::npos);
  }
  EXPECT_NE(PropagationOptions{}.Describe().find("intensity law"), std::string::npos) << "the default law";
}

}  // namespace
}  // namespace skyear
