// Tests for datasets/mixer (and the audio pool under it) on the dev corpus, or the
// synthetic one where the dev recordings are absent (test::AnyCorpus): deterministic per
// sample index, sources at their calibrated levels, background switches in the asked share of
// clips at uniform points.
#include "datasets/mixer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "audio/level.h"
#include "core/error.h"
#include "datasets/data_config.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

class MixerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Corpus c = LoadManifest(test::AnyCorpus().manifest).ForScenario("desert");
    uav_ = std::make_unique<AudioPool>(c.OfRole(Role::kUav), 16000, options_);
    amb_ = std::make_unique<AudioPool>(c.OfRole(Role::kAmbience), 16000, options_);
    scenario_.name = "desert";
  }
  CorpusOptions options_;
  ScenarioConfig scenario_;
  std::unique_ptr<AudioPool> uav_, amb_;
};

TEST_F(MixerTest, SameIndexSameSampleInAnyOrder) {
  MixerOptions o;
  o.seed = 11;
  const TrainingMixer mixer(*uav_, *amb_, scenario_, 120.0, o, 15360);
  const auto a5 = mixer.Sample(5);
  const auto a9 = mixer.Sample(9);
  const TrainingMixer again(*uav_, *amb_, scenario_, 120.0, o, 15360);
  EXPECT_EQ(again.Sample(9), a9);
  EXPECT_EQ(again.Sample(5), a5);
  EXPECT_NE(a5, a9);
  o.seed = 12;
  EXPECT_NE(TrainingMixer(*uav_, *amb_, scenario_, 120.0, o, 15360).Sample(5), a5);
}

TEST_F(MixerTest, SegmentsSitAtTheirCalibratedLevel) {
  // Pool draws at a fixed target: the active level of whole-recording calibration means a
  // segment's level scatters around the target (recordings are not stationary), so the
  // median over many draws is within 2 dB of it.
  std::vector<double> uav_db, amb_db;
  for (uint64_t i = 0; i < 200; ++i) {
    Rng rng(i);
    const auto u = uav_->DrawSegment(rng, 15360, 75.0, 120.0);
    const auto a = amb_->DrawSegment(rng, 15360, 25.0, 120.0);
    uav_db.push_back(DbfsToDbSpl(ActiveLevelDbfs(u.data(), u.size(), 16000, options_.active_level), 120.0));
    amb_db.push_back(DbfsToDbSpl(ActiveLevelDbfs(a.data(), a.size(), 16000, options_.active_level), 120.0));
  }
  std::nth_element(uav_db.begin(), uav_db.begin() + 100, uav_db.end());
  std::nth_element(amb_db.begin(), amb_db.begin() + 100, amb_db.end());
  EXPECT_NEAR(uav_db[100], 75.0, 2.0);
  EXPECT_NEAR(amb_db[100], 25.0, 2.0);
}

TEST_F(MixerTest, JitterSpreadsMixLevelsWithinBounds) {
  MixerOptions o;
  o.level_jitter_db = 3.0;
  const TrainingMixer mixer(*uav_, *amb_, scenario_, 120.0, o, 15360);
  double lo = 1e9, hi = -1e9;
  for (uint64_t i = 0; i < 100; ++i) {
    const auto x = mixer.Sample(i);
    ASSERT_EQ(x.size(), 15360u);
    const double db = DbfsToDbSpl(RmsDbfs(x.data(), x.size()), 120.0);
    lo = std::min(lo, db);
    hi = std::max(hi, db);
  }
  // UAV dominates (75 vs 25 dB): mix levels span roughly 75 +- (3 + segment scatter).
  EXPECT_GT(lo, 60.0);
  EXPECT_LT(hi, 85.0);
  EXPECT_GT(hi - lo, 3.0) << "jitter and segment choice vary the level";
}

TEST_F(MixerTest, SwitchesInTheAskedShareOfClipsAtUniformPoints) {
  constexpr int64_t kClip = 15360;
  MixerOptions plain_options;
  plain_options.seed = 3;
  MixerOptions switching_options = plain_options;
  switching_options.switch_probability = 0.5;
  const TrainingMixer plain(*uav_, *amb_, scenario_, 120.0, plain_options, kClip);
  const TrainingMixer switching(*uav_, *amb_, scenario_, 120.0, switching_options, kClip);
  const int n = 400;
  int switched = 0;
  double first_change = 0;
  for (uint64_t i = 0; i < n; ++i) {
    const auto a = plain.Sample(i), b = switching.Sample(i);
    ASSERT_EQ(a.size(), b.size());
    int64_t k = 0;
    while (k < kClip && a[k] == b[k]) ++k;
    if (k == kClip) continue;  // not switched: the clip is the plain one, sample for sample
    ++switched;
    first_change += static_cast<double>(k) / kClip;
  }
  // Binomial(400, 0.5): sd 10; 4 sd.
  EXPECT_NEAR(switched, n / 2.0, 40);
  // The switch starts (crossfade included) at a uniform point: mean 1/2, sd of the mean 0.02.
  EXPECT_NEAR(first_change / switched, 0.5, 0.08);
  switching_options.switch_probability = 1.5;
  EXPECT_THROW(TrainingMixer(*uav_, *amb_, scenario_, 120.0, switching_options, kClip), ConfigError);
}

}  // namespace
}  // namespace skyear
