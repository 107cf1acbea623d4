// Tests for runtime/adaptive_score: the CFAR score is the z-score of a window against the
// median and MAD of the windows before the guard (the median mode its difference from the
// median), it is blind to a shift and a scaling of
// the whole score stream (the reason it exists), a short burst does not move the background
// it is measured against, and the offline form equals the streaming one on any split.
#include "runtime/adaptive_score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

AdaptiveScoreOptions Cfar(int history, int guard) {
  AdaptiveScoreOptions o;
  o.mode = "cfar";
  o.cfar.history_windows = history;
  o.cfar.guard_windows = guard;
  return o;
}

std::vector<double> Noise(uint64_t seed, int n, double mean, double sd) {
  Rng rng(seed);
  std::vector<double> v(n);
  for (auto& x : v) x = mean + sd * rng.Normal();
  return v;
}

TEST(AdaptiveScoreTest, NoneIsTheRawScore) {
  AdaptiveScore a(AdaptiveScoreOptions{});
  EXPECT_TRUE(a.armed());
  EXPECT_DOUBLE_EQ(a.Accept(3.25), 3.25);
  EXPECT_DOUBLE_EQ(a.Accept(-1.5), -1.5);
}

TEST(AdaptiveScoreTest, HandComputedMedianAndMadBeforeTheGuard) {
  AdaptiveScore a(Cfar(5, 1));
  // History 1, 2, 3, 4, 100 (median 3, |x - 3| = 2, 1, 0, 1, 97: MAD 1), guard 50.
  for (double x : {1.0, 2.0, 3.0, 4.0, 100.0, 50.0}) EXPECT_EQ(a.Accept(x), -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(a.armed());
  EXPECT_NEAR(a.Accept(6.0), (6.0 - 3.0) / 1.4826, 1e-12);
  // Now the history is 2, 3, 4, 100, 50 (median 4; deviations 2, 1, 0, 96, 46: MAD 2), guard 6.
  EXPECT_NEAR(a.Accept(8.0), (8.0 - 4.0) / (1.4826 * 2.0), 1e-12);
  // An even history takes the mean of the middle two.
  AdaptiveScore even(Cfar(4, 0));
  for (double x : {1.0, 2.0, 4.0, 10.0}) even.Accept(x);  // median 3, deviations 2, 1, 1, 7: MAD 1.5
  EXPECT_NEAR(even.Accept(6.0), 3.0 / (1.4826 * 1.5), 1e-12);
}

TEST(AdaptiveScoreTest, MedianModeSubtractsTheHistorysMedianAndCancelsAShift) {
  AdaptiveScoreOptions o = Cfar(5, 1);
  o.mode = "median";
  AdaptiveScore a(o);
  for (double x : {1.0, 2.0, 3.0, 4.0, 100.0, 50.0}) a.Accept(x);
  EXPECT_DOUBLE_EQ(a.Accept(6.0), 3.0);  // median of 1, 2, 3, 4, 100
  const auto base = Noise(6, 100, 0.6, 0.05);
  std::vector<double> shifted = base;
  for (auto& x : shifted) x += 4.25;
  const auto p = AdaptScores({}, base, o), q = AdaptScores({}, shifted, o);
  for (size_t i = o.warmup_windows(); i < p.size(); ++i) EXPECT_NEAR(p[i], q[i], 1e-12) << i;
}

TEST(AdaptiveScoreTest, BlindToAShiftAndAScalingOfTheWholeStream) {
  // Another airframe moves every score; the adaptive scores stay the same (to rounding).
  const auto base = Noise(1, 200, 0.6, 0.05);
  std::vector<double> shifted(base.size());
  for (size_t i = 0; i < base.size(); ++i) shifted[i] = 3.0 * base[i] + 7.5;
  const auto a = AdaptScores({}, base, Cfar(16, 2)), b = AdaptScores({}, shifted, Cfar(16, 2));
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::isinf(a[i])) {
      EXPECT_TRUE(std::isinf(b[i]));
      continue;
    }
    EXPECT_NEAR(a[i], b[i], 1e-9 * (1 + std::abs(a[i]))) << i;
  }
  EXPECT_EQ(std::count_if(a.begin(), a.end(), [](double x) { return std::isinf(x); }), 18);
}

TEST(AdaptiveScoreTest, GaussianBackgroundGivesUnitScaleAndABurstStandsOut) {
  // Victim-free Gaussian scores: the adaptive scores have a median near 0 and a spread near 1.
  const auto bg = Noise(2, 5000, 10.0, 2.0);
  auto z = AdaptScores({}, bg, Cfar(16, 2));
  z.erase(z.begin(), z.begin() + 18);
  std::vector<double> sorted = z;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double iqr = sorted[sorted.size() * 3 / 4] - sorted[sorted.size() / 4];
  EXPECT_NEAR(median, 0.0, 0.05);
  // A 16-window MAD is a noisy spread, so the z-scores are a little wider than N(0, 1)'s
  // IQR of 1.349; within 20 %.
  EXPECT_NEAR(iqr, 1.349, 0.27);
  // A burst of 5 windows at +8 sd: every one of them scores far above the background, the
  // first no less than the last (the burst barely moves the median of 16).
  std::vector<double> stream = Noise(3, 40, 10.0, 2.0);
  for (int i = 20; i < 25; ++i) stream[i] += 16.0;
  const auto s = AdaptScores({}, stream, Cfar(16, 2));
  for (int i = 20; i < 25; ++i) EXPECT_GT(s[i], 4.0) << i;
  EXPECT_GT(s[24], 0.5 * s[20]);
}

TEST(AdaptiveScoreTest, OfflineEqualsStreamingOnRandomSplits) {
  const auto stream = Noise(4, 300, 1.0, 0.3);
  const AdaptiveScoreOptions o = Cfar(12, 3);
  AdaptiveScore a(o);
  std::vector<double> streamed;
  for (double x : stream) streamed.push_back(a.Accept(x));
  Rng rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const size_t cut = rng.Below(stream.size() + 1);
    const std::vector<double> lead(stream.begin(), stream.begin() + cut), rest(stream.begin() + cut, stream.end());
    const auto offline = AdaptScores(lead, rest, o);
    ASSERT_EQ(offline.size(), rest.size());
    for (size_t i = 0; i < rest.size(); ++i) EXPECT_EQ(offline[i], streamed[cut + i]);
  }
  a.Reset();
  EXPECT_FALSE(a.armed());
  EXPECT_EQ(a.Accept(stream[0]), -std::numeric_limits<double>::infinity());
}

TEST(AdaptiveScoreTest, KOfNIsTheKthLargestOfTheLastN) {
  AdaptiveScoreOptions o;
  o.confirm_k = 2;
  o.confirm_n = 3;
  EXPECT_EQ(o.warmup_windows(), 2);
  EXPECT_EQ(o.Suffix(), "+2of3");
  const auto out = AdaptScores({}, {5, 1, 4, 2, 9, 3}, o);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(out, (std::vector<double>{-inf, -inf, 4, 2, 4, 3}));
  // Above a threshold exactly when k of the last n raw scores are (the Sentinel's rule).
  const auto raw = Noise(8, 400, 0.0, 1.0);
  const auto kofn = AdaptScores({}, raw, o);
  for (double th : {-0.5, 0.0, 0.7, 1.5})
    for (size_t w = 2; w < raw.size(); ++w) {
      const int above = (raw[w] > th) + (raw[w - 1] > th) + (raw[w - 2] > th);
      EXPECT_EQ(kofn[w] > th, above >= 2) << w << " at " << th;
    }
  // After an adaptive score: its warm-up plus n - 1, and the same on any split.
  AdaptiveScoreOptions c = Cfar(8, 1);
  c.confirm_k = 2;
  c.confirm_n = 4;
  EXPECT_EQ(c.warmup_windows(), 12);
  EXPECT_EQ(c.Suffix(), "+cfar+2of4");
  // warmup_windows() bounds the lead-in; the first score comes once k of the last n windows
  // have a CFAR score (window 9 + k - 1): the unscored ones count as below any threshold.
  const auto whole = AdaptScores({}, raw, c);
  for (int w = 0; w < 10; ++w) EXPECT_TRUE(std::isinf(whole[w])) << w;
  EXPECT_TRUE(std::isfinite(whole[10]));
  const std::vector<double> lead(raw.begin(), raw.begin() + 137), rest(raw.begin() + 137, raw.end());
  const auto split = AdaptScores(lead, rest, c);
  for (size_t i = 0; i < rest.size(); ++i) EXPECT_EQ(split[i], whole[137 + i]);
  int k = 0, n = 0;
  ParseConfirm("2/3", "calibrate.confirm", &k, &n);
  EXPECT_EQ(k, 2);
  EXPECT_EQ(n, 3);
  for (const char* bad : {"3/2", "0/1", "2", "a/b", "2/3/4", "-1/2", "1/1000"})
    EXPECT_THROW(ParseConfirm(bad, "calibrate.confirm", &k, &n), ConfigError) << bad;
}

TEST(AdaptiveScoreTest, AConstantHistoryDoesNotDivideByZero) {
  AdaptiveScore a(Cfar(4, 0));
  for (int i = 0; i < 4; ++i) a.Accept(2.0);
  const double z = a.Accept(2.0 + 1e-3);
  EXPECT_TRUE(std::isfinite(z));
  EXPECT_GT(z, 100.0);
  EXPECT_EQ(a.Accept(2.0), 0.0);
}

TEST(AdaptiveScoreTest, OptionsAreValidated) {
  AdaptiveScoreOptions o;
  o.mode = "mean";
  EXPECT_THROW(o.Validate(), ConfigError);
  EXPECT_THROW(AdaptiveScore{Cfar(2, 0)}, ConfigError);
  EXPECT_THROW(AdaptiveScore{Cfar(16, -1)}, ConfigError);
  try {
    Cfar(16, -1).Validate("calibrate");
    ADD_FAILURE() << "a negative guard was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("calibrate.cfar.guard_windows"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Cfar(16, 2).warmup_windows(), 18);
  EXPECT_EQ(AdaptiveScoreOptions{}.warmup_windows(), 0);
}

}  // namespace
}  // namespace skyear
