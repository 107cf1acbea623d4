// Tests for evaluation/snr_curve: SNR50/SNR90 read off a detection-vs-SNR curve by linear
// interpolation, on hand-computed cases.
#include "evaluation/snr_curve.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace skyear {
namespace {

TEST(SnrCurveTest, InterpolatesBetweenTheBracketingPoints) {
  // 0.2 at -10 dB, 0.6 at -5 dB: 50% lies 3/4 of the way, at -6.25 dB.
  // 0.6 at -5 dB, 1.0 at 0 dB: 90% lies 3/4 of the way, at -1.25 dB.
  const std::vector<std::pair<double, double>> curve = {{-15, 0.0}, {-10, 0.2}, {-5, 0.6}, {0, 1.0}, {5, 1.0}};
  const SnrCrossing c50 = SnrAtDetectionRate(curve, 0.5);
  ASSERT_TRUE(c50.snr_db);
  EXPECT_DOUBLE_EQ(*c50.snr_db, -6.25);
  EXPECT_EQ(c50.note, "");
  const SnrCrossing c90 = SnrAtDetectionRate(curve, 0.9);
  ASSERT_TRUE(c90.snr_db);
  EXPECT_DOUBLE_EQ(*c90.snr_db, -1.25);
}

TEST(SnrCurveTest, PointsInAnyOrderAreSortedBySnr) {
  const SnrCrossing c = SnrAtDetectionRate({{0, 1.0}, {-10, 0.2}, {5, 1.0}, {-5, 0.6}, {-15, 0.0}}, 0.5);
  ASSERT_TRUE(c.snr_db);
  EXPECT_DOUBLE_EQ(*c.snr_db, -6.25);
}

TEST(SnrCurveTest, ALevelMetExactlyAtAPointIsThatPoint) {
  // 0.5 first reached exactly at 0 dB (0.25 at -5 dB below it).
  const SnrCrossing c = SnrAtDetectionRate({{-5, 0.25}, {0, 0.5}, {5, 0.75}}, 0.5);
  ASSERT_TRUE(c.snr_db);
  EXPECT_DOUBLE_EQ(*c.snr_db, 0.0);
}

TEST(SnrCurveTest, NeverReachedIsNoneWithANote) {
  const SnrCrossing c = SnrAtDetectionRate({{-10, 0.1}, {0, 0.7}, {10, 0.8}}, 0.9);
  EXPECT_FALSE(c.snr_db);
  EXPECT_EQ(c.note, "not reached (highest detection rate 0.800 at 10 dB)");
}

TEST(SnrCurveTest, ReachedAtTheLowestPointIsNoneAtOrBelowIt) {
  const SnrCrossing c = SnrAtDetectionRate({{-15, 0.95}, {-10, 1.0}}, 0.9);
  EXPECT_FALSE(c.snr_db);
  EXPECT_EQ(c.note, "at or below -15 dB");
  // A single point: either reached there or not at all.
  EXPECT_EQ(SnrAtDetectionRate({{3, 0.5}}, 0.5).note, "at or below 3 dB");
  EXPECT_EQ(SnrAtDetectionRate({{3, 0.4}}, 0.5).note, "not reached (highest detection rate 0.400 at 3 dB)");
}

TEST(SnrCurveTest, NonMonotoneCurveGivesTheFirstCrossingFromBelow) {
  // Up through 0.5 between -10 and -5 dB (0.3 -> 0.7: halfway, -7.5 dB), down to 0.4 at
  // 0 dB and up again through 0.5 between 0 and 5 dB: the first crossing counts.
  const SnrCrossing c = SnrAtDetectionRate({{-10, 0.3}, {-5, 0.7}, {0, 0.4}, {5, 0.9}}, 0.5);
  ASSERT_TRUE(c.snr_db);
  EXPECT_DOUBLE_EQ(*c.snr_db, -7.5);
  // 90% only at 5 dB, after the dip: from 0.4 at 0 dB to 0.9 at 5 dB, reached at 5 dB.
  const SnrCrossing c90 = SnrAtDetectionRate({{-10, 0.3}, {-5, 0.7}, {0, 0.4}, {5, 0.9}}, 0.9);
  ASSERT_TRUE(c90.snr_db);
  EXPECT_DOUBLE_EQ(*c90.snr_db, 5.0);
}

TEST(SnrCurveTest, EmptyCurveAndRepeatedSnr) {
  EXPECT_FALSE(SnrAtDetectionRate({}, 0.5).snr_db);
  EXPECT_EQ(SnrAtDetectionRate({}, 0.5).note, "no SNR points");
  EXPECT_THROW(SnrAtDetectionRate({{0, 0.1}, {0, 0.6}}, 0.5), std::invalid_argument);
}

}  // namespace
}  // namespace skyear
