// Tests for calibrate/threshold_policy: each policy meets its definition on synthetic
// scored sets, and gives the threshold known by construction on hand-made ones (target-far
// on planted false-alarm runs, max-balanced-accuracy between two classes, gamma-quantile
// against SciPy's values for the committed fixture); the tail rules hold the false-alarm
// target on new synthetic audio (the recording shift on new recordings) where the highest
// calibration score does not.
#include "calibrate/threshold_policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numeric>

#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

const WindowLayout kLayout{1000, 1000, 500};

// A 12 s test audio without scores; with a victim at 5 m, its span [2.0, 3.5) s.
ScoredAudio TwelveSecondAudio(bool has_victim) {
  ScoredAudio a;
  a.has_victim = has_victim;
  a.height_m = has_victim ? 5.0 : 0.0;
  a.victim_start_s = 2.0;
  a.victim_end_s = 3.5;
  a.duration_s = 12.0;
  return a;
}

// Victim-free audio of `windows` windows with gamma-like scores; victim audio with a
// raised score in windows 4-6 (the span [2.0, 3.5) s).
std::vector<ScoredAudio> MakeSet(int victim_free, int victims, double lift, uint64_t seed) {
  Rng rng(seed);
  std::vector<ScoredAudio> set;
  auto noise = [&] { return 0.5 + rng.Uniform(0, 1) * rng.Uniform(0, 1); };
  for (int i = 0; i < victim_free + victims; ++i) {
    ScoredAudio a = TwelveSecondAudio(i >= victim_free);
    for (int w = 0; w < 22; ++w) a.window_scores.push_back(noise() + (a.has_victim && w >= 4 && w <= 6 ? lift : 0.0));
    set.push_back(a);
  }
  return set;
}

// The target-far rule on the calibration audio's own false alarms, without a tail fit.
ThresholdPolicyOptions Empirical() {
  ThresholdPolicyOptions o;
  o.tail = "empirical";
  return o;
}

TEST(ThresholdPolicyTest, TargetFarMeetsTheRateAtEveryHigherThreshold) {
  const auto set = MakeSet(600, 50, 0.4, 1);  // 2 h of victim-free audio
  ThresholdPolicyOptions o = Empirical();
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
  const ThresholdChoice c = ChooseThreshold(set, kLayout, Empirical());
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

// `victim_free` (>= 3) 12 s audios of 22 windows at a background score of 0.1 with planted
// peaks in the first three, and two victim audios whose span scores 0.3.
std::vector<ScoredAudio> PlantedSet(int victim_free) {
  std::vector<ScoredAudio> set;
  for (int i = 0; i < victim_free + 2; ++i) {
    ScoredAudio a = TwelveSecondAudio(i >= victim_free);
    a.window_scores.assign(22, 0.1);
    if (a.has_victim)
      for (int w = 4; w <= 6; ++w) a.window_scores[w] = 0.3;
    set.push_back(a);
  }
  // Audio 0: one window at 0.9. Audio 1: 0.8, 0.6, 0.8, two runs at thresholds in [0.6, 0.8)
  // and one below 0.6. Audio 2: two windows at 0.59, apart.
  set[0].window_scores[10] = 0.9;
  set[1].window_scores[3] = 0.8, set[1].window_scores[4] = 0.6, set[1].window_scores[5] = 0.8;
  set[2].window_scores[8] = 0.59, set[2].window_scores[12] = 0.59;
  return set;
}

TEST(ThresholdPolicyTest, TargetFarOnPlantedRunsGivesTheKnownThreshold) {
  // False-alarm events (runs of windows above the threshold) at each victim-free score, from
  // the top: 0.9 -> 0, 0.8 -> 1, 0.6 -> 3 (audio 1 splits), 0.59 -> 2 (it joins), 0.1 -> 4.
  // The policy walks down while the count is allowed and stops at the first excess: it
  // does not take the isolated pass at 0.59 when 2 are allowed.
  struct Case {
    int victim_free;  // audios of 12 s; the victim audios' 24 s do not count
    double per_hour;
    double expected;
  };
  const Case cases[] = {
      {150, 1.0, 0.9},   // 30 min at 1/h: 0.5 allowed, i.e. none: the highest victim-free score
      {149, 2.0, 0.9},   // 29.8 min at 2/h: 0.993 allowed, still none (1.007 with the victim audio)
      {150, 2.0, 0.8},   // exactly 1 allowed
      {300, 2.0, 0.8},   // 2 allowed, but 0.6 raises 3: stop; 0.59 (2) is not reached
      {900, 1.0, 0.59},  // 3 allowed: 0.6 and 0.59 pass, 0.1 raises 4
      {1200, 1.0, 0.1},  // 4 allowed: every victim-free score passes, the lowest is taken
  };
  for (const Case& c : cases) {
    ThresholdPolicyOptions o = Empirical();
    o.target_far_per_hour = c.per_hour;
    const ThresholdChoice choice = ChooseThreshold(PlantedSet(c.victim_free), kLayout, o);
    EXPECT_EQ(choice.threshold, c.expected) << c.victim_free << " audios at " << c.per_hour << " per hour";
    EXPECT_EQ(choice.policy, "target-far");
  }
}

TEST(ThresholdPolicyTest, MaxBalancedAccuracyIsTheMidpointBetweenTheClasses) {
  // Audio scores (the max over windows; over the victim span [2.0, 3.5) s for victim audio,
  // i.e. windows 3-6): victim-free 0.5 and 1.0, victims 2.0 and 3.0. A victim audio's 9.0
  // outside its span does not count. Balanced accuracy is 1 only between 1.0 and 2.0, and
  // the candidates are the midpoints of consecutive audio scores.
  std::vector<ScoredAudio> set(4);
  for (size_t i = 0; i < set.size(); ++i) {
    set[i].has_victim = i >= 2;
    set[i].height_m = set[i].has_victim ? 5.0 : 0.0;
    set[i].victim_start_s = 2.0, set[i].victim_end_s = 3.5, set[i].duration_s = 12.0;
    set[i].window_scores.assign(22, 0.1);
  }
  set[0].window_scores[7] = 0.5;
  set[1].window_scores[0] = 1.0;
  set[2].window_scores[5] = 2.0, set[2].window_scores[20] = 9.0;
  set[3].window_scores[4] = 3.0;
  ThresholdPolicyOptions o;
  o.policy = "max-balanced-accuracy";
  EXPECT_DOUBLE_EQ(ChooseThreshold(set, kLayout, o).threshold, 1.5);
}

TEST(ThresholdPolicyTest, GammaQuantileEqualsScipysOnTheFixtureScores) {
  // The fixture's victim-free scores spread over audios of 20 windows, with victim audio of
  // high scores that must not enter the fit: the threshold is SciPy's gamma.ppf of
  // gamma.fit(floc=0) (tests/fixtures/metrics/README.md), within 1e-6 relative.
  const auto fixture =
      nlohmann::json::parse(ReadTextFile(test::SourceDir() / "tests" / "fixtures" / "metrics" / "metrics_cases.json"));
  ASSERT_GE(fixture["gamma"].size(), 2u);
  for (const auto& g : fixture["gamma"]) {
    const auto values = g["values"].get<std::vector<double>>();
    std::vector<ScoredAudio> set;
    for (size_t i = 0; i < values.size(); i += 20) {
      ScoredAudio a;
      a.duration_s = 12.0;
      a.window_scores.assign(values.begin() + i, values.begin() + std::min(values.size(), i + 20));
      set.push_back(a);
    }
    ScoredAudio victim;
    victim.has_victim = true;
    victim.height_m = 5;
    victim.victim_start_s = 2.0, victim.victim_end_s = 3.5, victim.duration_s = 12.0;
    victim.window_scores.assign(22, 50.0);
    set.push_back(victim);
    for (const char* q : {"0.9", "0.99"}) {
      ThresholdPolicyOptions o;
      o.policy = "gamma-quantile";
      o.gamma_quantile = std::stod(q);
      EXPECT_NEAR(ChooseThreshold(set, kLayout, o).threshold / g["quantiles"][q].get<double>(), 1.0, 1e-6)
          << values.size() << " scores, q " << q;
    }
  }
}

// `audios` victim-free 12 s audios of 22 windows with independent exponential scores
// (rate 1), whose false-alarm rate at a threshold t is known: about 6600 windows per hour
// times exp(-t).
std::vector<ScoredAudio> ExponentialSet(int audios, uint64_t seed) {
  Rng rng(seed);
  std::vector<ScoredAudio> set;
  for (int i = 0; i < audios; ++i) {
    ScoredAudio a = TwelveSecondAudio(false);
    for (int w = 0; w < 22; ++w) a.window_scores.push_back(-std::log(1.0 - rng.Uniform()));
    set.push_back(a);
  }
  return set;
}
double ExponentialRatePerHour(double t) { return 22.0 * 3600.0 / 12.0 * std::exp(-t); }

TEST(ThresholdPolicyTest, TailFitRecoversAnExponentialTail) {
  // Above any level an exponential's excess is exponential again (shape 0, scale 1). Runs
  // of neighbouring exceedances are merged into one peak, which biases the scale up by about
  // the 10% chance that a neighbour is above too; 4000 peaks pin the rest to a few percent.
  const auto set = ExponentialSet(2000, 11);
  const TailFit fit = FitFalseAlarmTail(set, 0.1);
  EXPECT_NEAR(fit.base, std::log(10.0), 0.05);  // the top 10% of exp(1) lies above ln 10
  EXPECT_GT(fit.peaks, 3500);
  EXPECT_NEAR(fit.shape, 0.0, 0.08);
  EXPECT_NEAR(fit.scale, 1.05, 0.08);
  EXPECT_NEAR(fit.rate_per_hour, fit.peaks / (2000 * 12.0 / 3600.0), 1e-9);
  // The level at the fit's own rate is its base; lower rates lie above it, in log steps.
  EXPECT_DOUBLE_EQ(fit.LevelAtRate(fit.rate_per_hour), fit.base);
  EXPECT_NEAR(fit.LevelAtRate(fit.rate_per_hour / std::exp(1.0)) - fit.base, fit.scale, 0.05);
}

TEST(ThresholdPolicyTest, TailFitsHoldTheTargetOnNewAudioWhereTheHighestScoreDoesNot) {
  // 20 minutes of calibration audio at 1 false alarm per hour: the empirical policy can only
  // take the highest score, which new audio of the same kind crosses about 3 times per hour
  // (1 in n + 1 audios); the tail fits extrapolate to the target (the GPD, with its shape
  // fitted too, more loosely: the ~110 windows above the base stand for ~330 per hour, a
  // 330-fold extrapolation). The true rate at each threshold, averaged over 41 calibration
  // sets (measured: 2.95, 0.94 and 1.56 per hour).
  std::vector<double> empirical, exponential, gpd;
  for (uint64_t seed = 100; seed < 141; ++seed) {
    const auto set = ExponentialSet(100, seed);
    ThresholdPolicyOptions o = Empirical();
    empirical.push_back(ExponentialRatePerHour(ChooseThreshold(set, kLayout, o).threshold));
    o.tail = "exponential";
    ThresholdChoice c = ChooseThreshold(set, kLayout, o);
    exponential.push_back(ExponentialRatePerHour(c.threshold));
    EXPECT_NE(c.detail.find("exponential tail of"), std::string::npos) << c.detail;
    o.tail = "gpd";
    c = ChooseThreshold(set, kLayout, o);
    gpd.push_back(ExponentialRatePerHour(c.threshold));
    EXPECT_NE(c.detail.find("GPD tail of"), std::string::npos) << c.detail;
  }
  auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
  std::printf("mean false alarms per hour over %zu calibrations: empirical %.3f, exponential %.3f, gpd %.3f\n", gpd.size(),
              mean(empirical), mean(exponential), mean(gpd));
  EXPECT_GT(mean(empirical), 2.2);
  EXPECT_GT(mean(exponential), 0.6);
  EXPECT_LT(mean(exponential), 1.4);
  EXPECT_GT(mean(gpd), 0.5);
  EXPECT_LT(mean(gpd), 2.2);
}

TEST(ThresholdPolicyTest, TailFitWithTooFewPeaksLeavesTheEmpiricalThreshold) {
  const auto small = ExponentialSet(2, 5);  // 44 windows: 2 above the top 5%
  ThresholdPolicyOptions o = Empirical();
  const double empirical = ChooseThreshold(small, kLayout, o).threshold;
  for (const char* tail : {"exponential", "gpd"}) {
    o.tail = tail;
    const ThresholdChoice c = ChooseThreshold(small, kLayout, o);
    EXPECT_EQ(c.threshold, empirical) << tail;
    EXPECT_NE(c.detail.find("too few for a tail fit"), std::string::npos) << c.detail;
  }
  o.tail = "pareto";
  EXPECT_THROW(o.Validate(), ConfigError);
  o.tail = "gpd";
  o.tail_fraction = 1.0;
  EXPECT_THROW(o.Validate(), ConfigError);
}

// Recordings that shift the score: each victim-free audio is one recording of `recordings`,
// every window its offset (normal, sd kOffsetSd) plus a normal residual (sd kResidualSd),
// as the MAE's scores behave (offsets sd 0.32, residuals 0.34 on the desert calibration set).
constexpr double kOffsetSd = 0.35, kResidualSd = 0.3;
std::vector<ScoredAudio> ShiftedRecordingSet(int audios, int recordings, uint64_t seed) {
  Rng rng(seed);
  std::vector<double> offset(recordings);
  for (double& o : offset) o = kOffsetSd * rng.Normal();
  std::vector<ScoredAudio> set;
  for (int i = 0; i < audios; ++i) {
    ScoredAudio a = TwelveSecondAudio(false);
    const int64_t g = static_cast<int64_t>(rng.Below(static_cast<uint64_t>(recordings)));
    for (int w = 0; w < 22; ++w) {
      a.window_scores.push_back(offset[g] + kResidualSd * rng.Normal());
      a.window_recordings.push_back(g);
    }
    set.push_back(a);
  }
  return set;
}
// The true false-alarm rate at t of audio from new recordings: an audio of offset o raises
// p + 21 p (1 - p) runs on average (p: a window above t), averaged over the offsets' normal.
double NewRecordingRatePerHour(double t) {
  double rate = 0, weight = 0;
  for (int q = -400; q <= 400; ++q) {
    const double z = q / 50.0, w = std::exp(-0.5 * z * z);
    const double p = 0.5 * std::erfc((t - kOffsetSd * z) / (kResidualSd * std::sqrt(2.0)));
    rate += w * (p + 21.0 * p * (1.0 - p));
    weight += w;
  }
  return rate / weight * 3600.0 / 12.0;
}

TEST(ThresholdPolicyTest, RecordingShiftHoldsTheTargetOnNewRecordings) {
  // 100 victim-free audios from 11 recordings, as the desert calibration set has: the
  // highest score is that of the 11 recordings heard, and audio from new ones (a new offset
  // each) crosses it far more often than once per hour; the recording shift measures the
  // offsets' spread and asks new recordings for the target. The true rate on new recordings
  // at each threshold, averaged over 41 calibration sets (measured: empirical 18.5, exponential
  // 4.49, recording shift 1.05 per hour).
  std::vector<double> empirical, exponential, shift;
  for (uint64_t seed = 200; seed < 241; ++seed) {
    const auto set = ShiftedRecordingSet(100, 11, seed);
    ThresholdPolicyOptions o = Empirical();
    empirical.push_back(NewRecordingRatePerHour(ChooseThreshold(set, kLayout, o).threshold));
    o.tail = "exponential";
    exponential.push_back(NewRecordingRatePerHour(ChooseThreshold(set, kLayout, o).threshold));
    o.tail = "recording-shift";
    const ThresholdChoice c = ChooseThreshold(set, kLayout, o);
    shift.push_back(NewRecordingRatePerHour(c.threshold));
    EXPECT_NE(c.detail.find("recording shift over 11 background recordings"), std::string::npos) << c.detail;
  }
  auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); };
  std::printf("mean false alarms per hour on new recordings over %zu calibrations: empirical %.3f, exponential %.3f, "
              "recording shift %.3f\n", shift.size(), mean(empirical), mean(exponential), mean(shift));
  EXPECT_GT(mean(empirical), 8.0);
  EXPECT_GT(mean(exponential), 2.0);
  EXPECT_GT(mean(shift), 0.5);
  EXPECT_LT(mean(shift), 1.6);
}

TEST(ThresholdPolicyTest, RecordingShiftMeasuresTheOffsets) {
  // Two recordings far apart and one between: offsets 0, 1, 2 exactly (every window of a
  // recording at its offset but one, which peaks 0.5 above it).
  std::vector<ScoredAudio> set;
  for (int64_t g = 0; g < 3; ++g)
    for (int i = 0; i < 10; ++i) {
      ScoredAudio a = TwelveSecondAudio(false);
      a.window_scores.assign(22, static_cast<double>(g));
      a.window_recordings.assign(22, g);
      if (i == 0) a.window_scores[3] += 0.5;
      set.push_back(a);
    }
  const RecordingShiftFit fit = FitRecordingShift(set, 1.0);
  EXPECT_TRUE(fit.labelled);
  EXPECT_EQ(fit.recordings, 3);
  EXPECT_DOUBLE_EQ(fit.offset_mean, 1.0);
  EXPECT_DOUBLE_EQ(fit.offset_sd, 1.0);
  EXPECT_DOUBLE_EQ(fit.residual_max, 0.5);
  // 6 minutes of audio: 3 runs at residual 0.5 (30 per hour) and one run per audio at 0 (the
  // other 270 per hour); a new recording's offset is 1 + sqrt(4/3) t(2), so the level is
  // where 30 P(offset > T - 0.5) + 270 P(offset > T) = 1: far above the highest window (a
  // t with 2 degrees of freedom, from 3 recordings, says a new one may lie anywhere).
  const double s = std::sqrt(4.0 / 3.0);
  const double rate = 30.0 * StudentTSurvival((fit.level - 1.5) / s, 2) + 270.0 * StudentTSurvival((fit.level - 1.0) / s, 2);
  EXPECT_NEAR(rate, 1.0, 1e-6);
  EXPECT_GT(fit.level, 14.0);
  // A lower target asks for a higher level.
  EXPECT_GT(FitRecordingShift(set, 0.1).level, fit.level);
}

TEST(ThresholdPolicyTest, StudentTSurvivalMatchesTheTables) {
  // Cauchy (1): 1/4 at 1; 2: 1/2 (1 - t / sqrt(t^2 + 2)) in closed form; two-sided 5% points of
  // the t tables (3: 3.182, 10: 2.228, 30: 2.042, 2000: 1.961, near the normal's 1.960).
  EXPECT_NEAR(StudentTSurvival(1.0, 1), 0.25, 1e-12);
  EXPECT_NEAR(StudentTSurvival(2.0, 2), 0.5 * (1 - 2 / std::sqrt(6.0)), 1e-12);
  EXPECT_NEAR(StudentTSurvival(3.182446, 3), 0.025, 1e-6);
  EXPECT_NEAR(StudentTSurvival(2.228139, 10), 0.025, 1e-6);
  EXPECT_NEAR(StudentTSurvival(2.042272, 30), 0.025, 1e-6);
  EXPECT_NEAR(StudentTSurvival(1.961151, 2000), 0.025, 1e-6);
  EXPECT_DOUBLE_EQ(StudentTSurvival(0.0, 7), 0.5);
  EXPECT_NEAR(StudentTSurvival(-2.228139, 10), 0.975, 1e-6);
  EXPECT_THROW(StudentTSurvival(1.0, 0), ConfigError);
}

TEST(ThresholdPolicyTest, RecordingShiftWithoutRecordingsFallsBackToTheExponentialTail) {
  ThresholdPolicyOptions o = Empirical();
  o.tail = "exponential";
  auto unlabelled = ExponentialSet(100, 7);
  const double exponential = ChooseThreshold(unlabelled, kLayout, o).threshold;
  o.tail = "recording-shift";
  ThresholdChoice c = ChooseThreshold(unlabelled, kLayout, o);
  EXPECT_EQ(c.threshold, exponential);
  EXPECT_NE(c.detail.find("recordings are unknown: exponential tail instead"), std::string::npos) << c.detail;
  EXPECT_EQ(c.detail.find("heard only"), std::string::npos) << c.detail;  // unknown: no count to warn about
  for (auto& a : unlabelled) a.window_recordings.assign(a.window_scores.size(), 0);  // one recording
  c = ChooseThreshold(unlabelled, kLayout, o);
  EXPECT_EQ(c.threshold, exponential);
  EXPECT_NE(c.detail.find("too few to measure a shift"), std::string::npos) << c.detail;
  // Every tail rule warns that one recording cannot show how others move the scores.
  for (const char* tail : {"empirical", "exponential", "recording-shift"}) {
    o.tail = tail;
    EXPECT_NE(ChooseThreshold(unlabelled, kLayout, o).detail.find("heard only 1 background recording(s)"), std::string::npos)
        << tail;
  }
  EXPECT_EQ(ChooseThreshold(ShiftedRecordingSet(100, 11, 3), kLayout, o).detail.find("heard only"), std::string::npos);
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
