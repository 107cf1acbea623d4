// Tests for audio/crossfade: equal power through the fade, monotone gains, the ends.
#include "audio/crossfade.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"

namespace skyear {
namespace {

// The two gains at each sample: fading ones into zeros gives the outgoing gain, zeros into
// ones the incoming gain.
void Gains(int64_t n, std::vector<float>* out_gain, std::vector<float>* in_gain) {
  out_gain->assign(static_cast<size_t>(n), 1.0f);
  const std::vector<float> zeros(static_cast<size_t>(n), 0.0f), ones(static_cast<size_t>(n), 1.0f);
  EqualPowerCrossfade(out_gain->data(), zeros.data(), n);
  in_gain->assign(static_cast<size_t>(n), 0.0f);
  EqualPowerCrossfade(in_gain->data(), ones.data(), n);
}

TEST(CrossfadeTest, GainsKeepPowerAndMoveMonotonically) {
  std::vector<float> g_out, g_in;
  Gains(320, &g_out, &g_in);
  for (size_t i = 0; i < g_out.size(); ++i) {
    EXPECT_NEAR(g_out[i] * g_out[i] + g_in[i] * g_in[i], 1.0, 1e-6) << "sample " << i;
    if (i > 0) {
      EXPECT_LT(g_out[i], g_out[i - 1]);
      EXPECT_GT(g_in[i], g_in[i - 1]);
    }
  }
  // Sample centres: the first gain is cos(pi / 4n), not exactly 1; the middle is equal power.
  EXPECT_NEAR(g_out.front(), std::cos(M_PI / (4 * 320.0)), 1e-6);
  EXPECT_NEAR(g_in.back(), std::cos(M_PI / (4 * 320.0)), 1e-6);
  EXPECT_NEAR(g_out[159] + g_out[160], g_in[159] + g_in[160], 1e-6);
}

TEST(CrossfadeTest, UncorrelatedNoisesKeepTheirLevelThroughTheFade) {
  const int64_t n = 16000;
  Rng rng(7);
  std::vector<float> a(n), b(n);
  for (int64_t i = 0; i < n; ++i) a[i] = static_cast<float>(rng.Normal()), b[i] = static_cast<float>(rng.Normal());
  EqualPowerCrossfade(a.data(), b.data(), n);
  // Blocks of 1000 samples: the power of unit-variance noise within 0.5 dB (sampling error of
  // 1000 samples is about 0.2 dB rms); a linear crossfade would dip 3 dB in the middle.
  for (int64_t block = 0; block < n; block += 1000) {
    double power = 0;
    for (int64_t i = block; i < block + 1000; ++i) power += a[i] * a[i];
    EXPECT_NEAR(10 * std::log10(power / 1000), 0.0, 0.5) << "block at sample " << block;
  }
}

TEST(CrossfadeTest, EmptyFadeLeavesTheSamples) {
  float x = 0.25f;
  const float y = 1.0f;
  EqualPowerCrossfade(&x, &y, 0);
  EXPECT_EQ(x, 0.25f);
}

}  // namespace
}  // namespace skyear
