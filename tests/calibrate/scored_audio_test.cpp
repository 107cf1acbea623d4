// Tests for calibrate/scored_audio: window geometry, victim overlap and labels, detection
// only inside the victim span, false alarms counted as runs of triggering windows.
#include "calibrate/scored_audio.h"

#include <gtest/gtest.h>

namespace skyear {
namespace {

// 1 s clips every 0.5 s at 1 kHz, so window w covers [0.5 w, 0.5 w + 1) s.
const WindowLayout kLayout{1000, 1000, 500};

ScoredAudio Audio(bool victim, std::vector<double> scores, double start = 0, double end = 0) {
  ScoredAudio a;
  a.has_victim = victim;
  a.height_m = victim ? 5.0 : 0.0;
  a.victim_start_s = start;
  a.victim_end_s = end;
  a.duration_s = 0.5 * (scores.size() + 1);
  a.window_scores = std::move(scores);
  return a;
}

TEST(ScoredAudioTest, WindowCountAndPositions) {
  EXPECT_EQ(kLayout.Count(999), 0);
  EXPECT_EQ(kLayout.Count(1000), 1);
  EXPECT_EQ(kLayout.Count(1499), 1);
  EXPECT_EQ(kLayout.Count(1500), 2);
  EXPECT_DOUBLE_EQ(kLayout.StartSeconds(3), 1.5);
  EXPECT_DOUBLE_EQ(kLayout.EndSeconds(3), 2.5);
}

TEST(ScoredAudioTest, OverlapLabelsAndAudioScore) {
  // Victim in [2.0, 3.0) s; windows 0..6 cover [0,1) .. [3,4).
  const ScoredAudio a = Audio(true, {9, 1, 1, 2, 3, 2, 1}, 2.0, 3.0);
  EXPECT_DOUBLE_EQ(VictimOverlapSeconds(a, kLayout, 2), 0.0);  // [1, 2)
  EXPECT_DOUBLE_EQ(VictimOverlapSeconds(a, kLayout, 3), 0.5);  // [1.5, 2.5)
  EXPECT_DOUBLE_EQ(VictimOverlapSeconds(a, kLayout, 4), 1.0);  // [2, 3)
  // The loud window 0 lies outside the span: it is not a detection.
  EXPECT_DOUBLE_EQ(AudioScore(a, kLayout), 3.0);
  std::vector<double> s;
  std::vector<int> l;
  WindowLabels({a, Audio(false, {0.5, 0.7})}, kLayout, 0.5, &s, &l);
  EXPECT_EQ(s, (std::vector<double>{2, 3, 2, 0.5, 0.7}));  // windows 3, 4, 5, then the victim-free ones
  EXPECT_EQ(l, (std::vector<int>{1, 1, 1, 0, 0}));
  WindowLabels({a}, kLayout, 1.0, &s, &l);
  EXPECT_EQ(s, (std::vector<double>{3}));
}

TEST(ScoredAudioTest, FalseAlarmEventsAreRunsOfTriggeringWindows) {
  const std::vector<ScoredAudio> set = {Audio(false, {5, 5, 1, 5, 1, 1}), Audio(false, {1, 1, 1}),
                                        Audio(true, {1, 4, 1}, 0.5, 1.5)};
  const DetectionCounts c = CountDetections(set, kLayout, 2.0);
  EXPECT_EQ(c.false_alarm_events, 2);
  EXPECT_EQ(c.false_alarm_audios, 1);
  EXPECT_EQ(c.victim_free_audios, 2);
  EXPECT_EQ(c.detected, 1);
  EXPECT_DOUBLE_EQ(c.false_alarm_rate(), 0.5);
  EXPECT_DOUBLE_EQ(c.false_alarms_per_hour(), 2 * 3600.0 / (3.5 + 2.0));
  EXPECT_DOUBLE_EQ(c.balanced_accuracy(), 0.75);
  EXPECT_EQ(CountDetections(set, kLayout, 5.0).false_alarm_events, 0);  // strictly greater fires
}

}  // namespace
}  // namespace skyear
