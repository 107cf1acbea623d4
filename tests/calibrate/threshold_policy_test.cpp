// Tests for calibrate/threshold_policy: each policy meets its definition on synthetic
// scored sets.
#include "calibrate/threshold_policy.h"

#include <gtest/gtest.h>

#include "calibrate/gamma_fit.h"
#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

const WindowLayout kLayout{1000, 1000, 500};

// Victim-free audio of `windows` windows with gamma-like scores; victim audio with a
// raised score in windows 4-6 (the span [2.0, 3.5) s).
std::vector<ScoredAudio> MakeSet(int victim_free, int victims, double lift, uint64_t seed) {
  Rng rng(seed);
  std::vector<ScoredAudio> set;
  auto noise = [&] { return 0.5 + rng.Uniform(0, 1) * rng.Uniform(0, 1); };
  for (int i = 0; i < victim_free + victims; ++i) {
    ScoredAudio a;
    a.has_victim = i >= victim_free;
    a.height_m = a.has_victim ? 5.0 : 0.0;
    a.victim_start_s = 2.0;
    a.victim_end_s = 3.5;
    a.duration_s = 12.0;
    for (int w = 0; w < 22; ++w) a.window_scores.push_back(noise() + (a.has_victim && w >= 4 && w <= 6 ? lift : 0.0));
    set.push_back(a);
  }
  return set;
}

TEST(ThresholdPolicyTest, TargetFarMeetsTheRateAtEveryHigherThreshold) {
  const auto set = MakeSet(600, 50, 0.4, 1);  // 2 h of victim-free audio
  ThresholdPolicyOptions o;
  o.target_far_per_hour = 5.0;
  const ThresholdChoice c = ChooseThreshold(set, kLayout, o);
  const DetectionCounts at = CountDetections(set, kLayout, c.threshold);
  EXPECT_LE(at.false_alarms_per_hour(), 5.0 + 1e-9);
  EXPECT_GT(at.false_alarm_events, 0);  // the budget is used, not wasted
  for (double t = c.threshold; t < c.threshold + 0.5; t += 0.001)
    EXPECT_LE(CountDetections(set, kLayout, t).false_alarms_per_hour(), 5.0 + 1e-9) << t;
  // Any lower victim-free score would break the target (the threshold is the lowest stable one).
  double next_lower = -1;
  for (const auto& a : set)
    if (!a.has_victim)
      for (double s : a.window_scores)
        if (s < c.threshold) next_lower = std::max(next_lower, s);
  EXPECT_GT(CountDetections(set, kLayout, next_lower).false_alarms_per_hour(), 5.0);
}

TEST(ThresholdPolicyTest, TargetFarWithTooLittleAudioAllowsNoFalseAlarm) {
  const auto set = MakeSet(10, 10, 1.0, 2);  // 2 min: 1 per hour allows none
  const ThresholdChoice c = ChooseThreshold(set, kLayout, ThresholdPolicyOptions{});
  EXPECT_EQ(CountDetections(set, kLayout, c.threshold).false_alarm_events, 0);
  EXPECT_NE(c.detail.find("no victim-free window may fire"), std::string::npos);
}

TEST(ThresholdPolicyTest, MaxBalancedAccuracySeparatesSeparableSets) {
  const auto set = MakeSet(50, 50, 2.0, 3);  // victim windows above every background one
  ThresholdPolicyOptions o;
  o.policy = "max-balanced-accuracy";
  const ThresholdChoice c = ChooseThreshold(set, kLayout, o);
  EXPECT_DOUBLE_EQ(CountDetections(set, kLayout, c.threshold).balanced_accuracy(), 1.0);
  auto no_victims = MakeSet(20, 0, 0, 4);
  EXPECT_THROW(ChooseThreshold(no_victims, kLayout, o), InputError);
}

TEST(ThresholdPolicyTest, GammaQuantileIsTheQuantileOfTheFit) {
  const auto set = MakeSet(100, 10, 1.0, 5);
  ThresholdPolicyOptions o;
  o.policy = "gamma-quantile";
  o.gamma_quantile = 0.99;
  std::vector<double> background;
  for (const auto& a : set)
    if (!a.has_victim) background.insert(background.end(), a.window_scores.begin(), a.window_scores.end());
  EXPECT_DOUBLE_EQ(ChooseThreshold(set, kLayout, o).threshold, GammaQuantile(FitGamma(background), 0.99));
}

TEST(ThresholdPolicyTest, BadOptionsAndSetsThrow) {
  ThresholdPolicyOptions o;
  o.policy = "zero";
  EXPECT_THROW(o.Validate(), ConfigError);
  o = {};
  o.gamma_quantile = 1.0;
  EXPECT_THROW(o.Validate(), ConfigError);
  EXPECT_THROW(ChooseThreshold(MakeSet(0, 5, 1, 6), kLayout, ThresholdPolicyOptions{}), InputError);
}

}  // namespace
}  // namespace skyear
