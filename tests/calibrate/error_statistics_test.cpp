// Tests for calibrate/error_statistics: the fitted centre and scale, Ledoit-Wolf shrinkage at
// its two limits, Mahalanobis and z-score values on constructed cases, the JSON round trip,
// and bad input.
#include "calibrate/error_statistics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

// n draws of a p-dimensional Gaussian with component j's mean j, std 1 + j, and correlation
// rho between neighbours (x_j = a_j + rho-mixed with a_{j-1}).
std::vector<std::vector<double>> Draws(int n, int p, double rho, uint64_t seed) {
  Rng rng(seed);
  std::vector<std::vector<double>> out(n, std::vector<double>(p));
  for (auto& x : out) {
    double prev = rng.Normal();
    for (int j = 0; j < p; ++j) {
      const double e = rng.Normal();
      const double u = rho * prev + std::sqrt(1 - rho * rho) * e;
      prev = u;
      x[j] = j + (1.0 + j) * u;
    }
  }
  return out;
}

TEST(ErrorStatisticsTest, CentreAndScaleAreTheSampleMeanAndStd) {
  const auto x = Draws(20000, 4, 0.0, 1);
  const ErrorStatistics s = FitErrorStatistics(x);
  ASSERT_EQ(s.dims, 4);
  EXPECT_EQ(s.windows, 20000);
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(s.center[j], j, 0.05 * (1 + j)) << j;        // 3.5 standard errors
    EXPECT_NEAR(s.scale[j], 1.0 + j, 0.03 * (1 + j)) << j;
  }
}

TEST(ErrorStatisticsTest, MahalanobisOfFreshDrawsAveragesOnePerDimension) {
  // Under the fitted Gaussian, E[d^2] = p; a strongly correlated field tests the precision
  // (with the diagonal alone the mean would be far from 1 for the correlated pairs' outliers).
  const auto fit = Draws(5000, 16, 0.8, 2), fresh = Draws(5000, 16, 0.8, 3);
  const ErrorStatistics s = FitErrorStatistics(fit);
  EXPECT_LT(s.shrinkage, 0.05) << "n >> p: little shrinkage";
  double sum = 0;
  for (const auto& x : fresh) sum += MahalanobisPerDim(x, s);
  EXPECT_NEAR(sum / fresh.size(), 1.0, 0.05);
  EXPECT_NEAR(MahalanobisPerDim(s.center, s), 0.0, 1e-12) << "the centre is at distance 0";
}

TEST(ErrorStatisticsTest, FewWindowsShrinkTowardsTheDiagonal) {
  const auto x = Draws(10, 40, 0.8, 4);  // fewer windows than dimensions: the sample covariance is singular
  const ErrorStatistics s = FitErrorStatistics(x);
  EXPECT_GT(s.shrinkage, 0.3);
  EXPECT_LE(s.shrinkage, 1.0);
  for (double v : s.precision) EXPECT_TRUE(std::isfinite(v));
  // A point one scale above the centre in component 0 only: finite and positive.
  std::vector<double> probe = s.center;
  probe[0] += s.scale[0];
  const double d = MahalanobisPerDim(probe, s);
  EXPECT_GT(d, 0.0);
  EXPECT_TRUE(std::isfinite(d));
}

TEST(ErrorStatisticsTest, ZScoreTopKOnAConstructedCase) {
  ErrorStatistics s;
  s.dims = 4;
  s.center = {0, 1, 2, 3};
  s.scale = {1, 2, 4, 8};
  s.precision.assign(16, 0.0);
  const std::vector<double> x = {1, 5, 2, 11};  // z = 1, 2, 0, 1
  EXPECT_DOUBLE_EQ(ZScoreTopK(x, s, 1), 2.0);
  EXPECT_DOUBLE_EQ(ZScoreTopK(x, s, 2), 1.5);
  EXPECT_DOUBLE_EQ(ZScoreTopK(x, s, 4), 1.0);
  EXPECT_DOUBLE_EQ(ZScoreTopK(x, s, 9), 1.0) << "k is clamped to the dimension";
  EXPECT_DOUBLE_EQ(LogErrors({std::exp(2.0), 0.0, -1.0})[0], 2.0);
  EXPECT_DOUBLE_EQ(LogErrors({0.0})[0], std::log(1e-8)) << "errors are floored before the log";
}

TEST(ErrorStatisticsTest, JsonRoundTripAndMalformedRecords) {
  const ErrorStatistics s = FitErrorStatistics(Draws(200, 3, 0.5, 5));
  const ErrorStatistics back = ErrorStatistics::FromJson(s.ToJson(), "calib.json");
  EXPECT_EQ(back.center, s.center);
  EXPECT_EQ(back.precision, s.precision);
  nlohmann::json bad = s.ToJson();
  bad["precision"] = std::vector<double>{1, 2, 3};
  test::ExpectThrowNaming<InputError>([&] { ErrorStatistics::FromJson(bad, "calib.json"); },
                                      {"calib.json", "score_statistics", "dims x dims"});
  bad = s.ToJson();
  bad["scale"][1] = 0.0;
  test::ExpectThrowNaming<InputError>([&] { ErrorStatistics::FromJson(bad, "calib.json"); }, "score_statistics.scale");
  test::ExpectThrowNaming<InputError>([&] { FitErrorStatistics({{1.0, 2.0}}); }, "at least 2 victim-free windows");
  test::ExpectThrowNaming<InputError>([&] { FitErrorStatistics({{1.0, 2.0}, {1.0}}); }, "vector 1 has 1 values");
}

}  // namespace
}  // namespace skyear
