// Tests for calibrate/set_metrics' choice between candidate scorings: MeasureCandidate gives
// the policy's threshold and its detections, and BetterCandidate prefers what works at that
// threshold over window AUC (hand-made sets whose AUCs and operating points are known).
#include "calibrate/set_metrics.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

const WindowLayout kLayout{1000, 1000, 500};
constexpr int kVictimFree = 20, kVictims = 20, kWindows = 22;

// 12 s audios, 22 windows each; a victim's span [2.0, 3.5) s holds windows 3-6 (at least half
// of each inside). Victim-free scores are uniform in [0, 0.9) with one planted at
// `tallest_negative`; victim audio i gets `lift(i)` added to its span's windows.
template <class Lift>
std::vector<ScoredAudio> MakeSet(double tallest_negative, Lift lift) {
  Rng rng(7);
  std::vector<ScoredAudio> set;
  for (int i = 0; i < kVictimFree + kVictims; ++i) {
    ScoredAudio a;
    a.has_victim = i >= kVictimFree;
    a.height_m = a.has_victim ? 5.0 : 0.0;
    a.victim_start_s = 2.0;
    a.victim_end_s = 3.5;
    a.duration_s = 12.0;
    for (int w = 0; w < kWindows; ++w) {
      double s = rng.Uniform(0, 0.9);
      if (a.has_victim && w >= 3 && w <= 6) s += lift(i - kVictimFree);
      a.window_scores.push_back(s);
    }
    if (i == 3) a.window_scores[10] = tallest_negative;
    set.push_back(a);
  }
  return set;
}

ThresholdPolicyOptions TargetFar() {  // 1 per hour of 4 min: none allowed; no tail fit
  ThresholdPolicyOptions o;
  o.tail = "empirical";
  return o;
}

TEST(SetMetricsTest, MeasureCandidateIsThePolicysThresholdAndItsDetections) {
  const auto set = MakeSet(1.0, [](int i) { return i < 10 ? 1.2 : 0.0; });
  const CandidateMeasure c = MeasureCandidate(set, kLayout, 0.5, TargetFar());
  EXPECT_DOUBLE_EQ(c.threshold, ChooseThreshold(set, kLayout, TargetFar()).threshold);
  EXPECT_EQ(c.counts.detected, 10);  // every lifted victim (>= 1.2) clears the tallest negative (1.0)
  EXPECT_EQ(c.counts.false_alarm_audios, 0);
  EXPECT_DOUBLE_EQ(c.balanced_accuracy(), 0.75);
  EXPECT_NEAR(OperatingPointJson(c)["detection_rate"].get<double>(), 0.5, 1e-12);
}

TEST(SetMetricsTest, OperatingPointPrefersALightTailOverAHigherAuc) {
  // Tall tail: every victim far above the bulk, but one victim-free window above them all,
  // so the threshold there detects nothing. AUC about 1 - 1/440.
  const auto tall_tail = MakeSet(10.0, [](int) { return 2.0; });
  // Light tail: half the victims found, the other half not lifted at all.
  const auto light_tail = MakeSet(1.0, [](int i) { return i < 10 ? 1.2 : 0.0; });
  const CandidateMeasure a = MeasureCandidate(tall_tail, kLayout, 0.5, TargetFar());
  const CandidateMeasure b = MeasureCandidate(light_tail, kLayout, 0.5, TargetFar());
  ASSERT_GT(a.auc, 0.99);
  ASSERT_LT(b.auc, 0.9);
  EXPECT_EQ(a.counts.detected, 0);
  EXPECT_EQ(b.counts.detected, 10);
  EXPECT_TRUE(BetterCandidate(b, a, "operating-point"));
  EXPECT_FALSE(BetterCandidate(a, b, "operating-point"));
  EXPECT_TRUE(BetterCandidate(a, b, "auc"));
  EXPECT_FALSE(BetterCandidate(b, a, "auc"));
}

TEST(SetMetricsTest, EqualOperatingPointsAreDecidedByAuc) {
  const auto base = MakeSet(1.0, [](int i) { return i < 10 ? 1.2 : 0.0; });
  // The same detections at the same threshold, but the undetected victims' windows rise to
  // just under it: a higher AUC at an equal balanced accuracy.
  const auto closer = MakeSet(1.0, [](int i) { return i < 10 ? 1.2 : 0.09; });
  const CandidateMeasure a = MeasureCandidate(base, kLayout, 0.5, TargetFar());
  const CandidateMeasure b = MeasureCandidate(closer, kLayout, 0.5, TargetFar());
  ASSERT_DOUBLE_EQ(a.threshold, b.threshold);
  ASSERT_DOUBLE_EQ(a.balanced_accuracy(), b.balanced_accuracy());
  ASSERT_GT(b.auc, a.auc);
  EXPECT_TRUE(BetterCandidate(b, a, "operating-point"));
  EXPECT_FALSE(BetterCandidate(a, b, "operating-point"));
  EXPECT_FALSE(BetterCandidate(a, a, "operating-point"));  // strict: the first of equals stays
}

// A measure with balanced accuracy (detected / 100 + 1) / 2 (no false alarms) and window AUC `auc`.
CandidateMeasure Measured(int detected, double auc) {
  CandidateMeasure c;
  c.auc = auc;
  c.counts.victim_audios = 100;
  c.counts.detected = detected;
  c.counts.victim_free_audios = 100;
  return c;
}

TEST(SetMetricsTest, CostAwareChoiceTakesTheCheapestWithinTheToleranceOfTheBest) {
  // balanced accuracy 0.80 / 0.795 / 0.70 / 0.80; GFLOP 1.7 / 0.2 / 0.01 / 1.7
  const std::vector<CandidateMeasure> m = {Measured(60, 0.90), Measured(59, 0.91), Measured(40, 0.95), Measured(60, 0.89)};
  const std::vector<double> cost = {1.7, 0.2, 0.01, 1.7};
  EXPECT_EQ(ChooseCandidate(m, cost, "operating-point", 0.0), 0u);    // the best, ties by AUC
  EXPECT_EQ(ChooseCandidate(m, cost, "operating-point", 0.01), 1u);   // 0.005 below the best, 8.5x cheaper
  EXPECT_EQ(ChooseCandidate(m, cost, "operating-point", 0.004), 0u);  // not within 0.004
  EXPECT_EQ(ChooseCandidate(m, cost, "operating-point", 0.2), 2u);    // the cheapest of all
  EXPECT_EQ(ChooseCandidate(m, cost, "auc", 0.0), 2u);
  EXPECT_EQ(ChooseCandidate(m, cost, "auc", 0.05), 2u);  // already the cheapest
  // Equal costs within the tolerance: the better criterion.
  EXPECT_EQ(ChooseCandidate({Measured(59, 0.9), Measured(60, 0.9)}, {1.0, 1.0}, "operating-point", 0.01), 1u);
  EXPECT_THROW(ChooseCandidate({}, {}, "auc", 0.0), ConfigError);
  EXPECT_THROW(ChooseCandidate(m, {1.0}, "auc", 0.0), ConfigError);
  EXPECT_THROW(ChooseCandidate(m, cost, "auc", -0.1), ConfigError);
}

TEST(SetMetricsTest, AnUnknownCriterionIsAConfigError) {
  const CandidateMeasure c;
  EXPECT_THROW(BetterCandidate(c, c, "accuracy"), ConfigError);
}

}  // namespace
}  // namespace skyear
