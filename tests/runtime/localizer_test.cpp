// Tests for runtime/localizer: noiseless rays meet exactly, angular weights keep far rays
// from pulling the fix, the error with 5 degrees of ray noise shrinks as observations
// accumulate, Huber IRLS resists outlier rays, the 95%
// ellipsoid covers the truth about 95% of the time, near-parallel or too few rays are
// refused with a reason, the ground prior pulls z to the ground, and bad input throws.
#include "runtime/localizer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "core/options.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

using test::ExpectThrowNaming;

Eigen::Vector3d RandomUnit(Rng& rng) {
  Eigen::Vector3d v(rng.Normal(), rng.Normal(), rng.Normal());
  return v.normalized();
}

// d turned by an isotropic Gaussian angle error of sigma radians per axis.
Eigen::Vector3d Perturb(const Eigen::Vector3d& d, double sigma, Rng& rng) {
  const Eigen::Vector3d e1 = d.unitOrthogonal(), e2 = d.cross(e1);
  return (d + sigma * (rng.Normal() * e1 + rng.Normal() * e2)).normalized();
}

// A UAV 15 m up, anywhere within 20..60 m of a victim on the ground at `victim`.
Eigen::Vector3d RandomObserver(const Eigen::Vector3d& victim, Rng& rng) {
  const double r = rng.Uniform(20, 60), a = rng.Uniform(-M_PI, M_PI);
  return victim + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 15.0);
}

std::vector<Ray> NoisyRays(const Eigen::Vector3d& victim, int count, double sigma_rad, Rng& rng) {
  std::vector<Ray> rays(count);
  for (auto& ray : rays) {
    ray.origin = RandomObserver(victim, rng);
    ray.direction = Perturb((victim - ray.origin).normalized(), sigma_rad, rng);
  }
  return rays;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

const double kDeg = M_PI / 180.0;

TEST(LocalizerTest, NoiselessRaysMeetExactly) {
  Rng rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d victim(rng.Uniform(-100, 100), rng.Uniform(-100, 100), rng.Uniform(-5, 5));
    std::vector<Ray> rays = NoisyRays(victim, 2 + trial, 0.0, rng);
    for (auto& ray : rays) ray.weight = rng.Uniform(0.1, 3.0);
    const LocalizationResult r = IntersectRays(rays);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT((r.position - victim).norm(), 1e-9);
    EXPECT_LT(r.rms_distance, 1e-9);
    EXPECT_EQ(r.rays_used, 2 + trial);
    EXPECT_EQ(r.rays_behind, 0);
    EXPECT_EQ(r.downweighted, 0);
    EXPECT_LT(r.ellipsoid_semi_axes.maxCoeff(), 1e-6);
    LocalizerOptions prior;
    prior.use_ground_prior = true;
    prior.ground_z = victim.z();
    EXPECT_LT((IntersectRays(rays, prior).position - victim).norm(), 1e-9) << "a true prior changes nothing";
  }
}

TEST(LocalizerTest, ErrorShrinksAsObservationsAccumulate) {
  const int counts[3] = {5, 20, 80};
  double medians[3];
  for (int c = 0; c < 3; ++c) {
    Rng rng(DeriveSeed(2, {static_cast<uint64_t>(counts[c])}));
    std::vector<double> errors;
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::Vector3d victim(rng.Uniform(-50, 50), rng.Uniform(-50, 50), 0.0);
      const LocalizationResult r = IntersectRays(NoisyRays(victim, counts[c], 5 * kDeg, rng));
      ASSERT_TRUE(r.ok) << r.reason;
      errors.push_back((r.position - victim).norm());
    }
    medians[c] = Median(errors);
  }
  std::printf("5 deg ray noise, observers 20-60 m away at 15 m height, 200 trials: median error %.3f m (5 rays), "
              "%.3f m (20), %.3f m (80)\n",
              medians[0], medians[1], medians[2]);
  EXPECT_LT(medians[1], medians[0]);
  EXPECT_LT(medians[2], medians[1]);
  // Averaging: four times the rays should roughly halve the error.
  EXPECT_LT(medians[2], 0.7 * medians[1]);
  EXPECT_LT(medians[1], 0.7 * medians[0]);
}

TEST(LocalizerTest, HuberIrlsBeatsPlainLeastSquaresWithOutlierRays) {
  Rng rng(3);
  LocalizerOptions plain;
  plain.irls_iterations = 0;
  std::vector<double> robust_errors, plain_errors;
  int outliers_flagged = 0, inliers_kept = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d victim(rng.Uniform(-50, 50), rng.Uniform(-50, 50), 0.0);
    std::vector<Ray> rays = NoisyRays(victim, 20, 1 * kDeg, rng);
    for (int k = 0; k < 3; ++k) {  // echoes: 25 degrees off, about a random axis
      const Eigen::Vector3d axis = rays[k].direction.cross(RandomUnit(rng)).normalized();
      rays[k].direction = Eigen::AngleAxisd(25 * kDeg, axis) * rays[k].direction;
    }
    const LocalizationResult robust = IntersectRays(rays);
    const LocalizationResult ls = IntersectRays(rays, plain);
    ASSERT_TRUE(robust.ok && ls.ok);
    robust_errors.push_back((robust.position - victim).norm());
    plain_errors.push_back((ls.position - victim).norm());
    for (int k = 0; k < 3; ++k) outliers_flagged += robust.huber_weights[k] < 0.5;
    for (int k = 3; k < 20; ++k) inliers_kept += robust.huber_weights[k] == 1.0;
  }
  std::printf("20 rays (1 deg noise) + 3 outliers: median error %.3f m with Huber IRLS, %.3f m plain least squares\n",
              Median(robust_errors), Median(plain_errors));
  EXPECT_LT(Median(robust_errors), 0.5 * Median(plain_errors));
  EXPECT_EQ(outliers_flagged, 3 * 50) << "every outlier ends with less than half its weight";
  EXPECT_GT(inliers_kept, 0.9 * 17 * 50) << "nearly every inlier keeps its full weight";
}

TEST(LocalizerTest, AngularWeightsKeepFarRaysFromPullingTheFix) {
  // A DoA's error is an angle: 6 rays from 6-10 m and 14 from 50-90 m, all with 2 degrees of
  // error, as a pass over a victim gives when rays from far along the route agree with it.
  // Weighing by (nearest range / range)^2 fits the angles; the plain miss distances let the
  // far rays, whose misses are ten times larger, decide.
  Rng rng(8);
  LocalizerOptions by_distance;
  by_distance.angular_weights = false;
  std::vector<double> angular_errors, distance_errors;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d victim(rng.Uniform(-20, 20), rng.Uniform(-20, 20), 0.0);
    std::vector<Ray> rays;
    for (int k = 0; k < 20; ++k) {
      const double r = k < 6 ? rng.Uniform(6, 10) : rng.Uniform(50, 90), a = rng.Uniform(-M_PI, M_PI);
      const double horizontal = std::sqrt(std::max(0.0, r * r - 25.0));
      Ray ray;
      ray.origin = victim + Eigen::Vector3d(horizontal * std::cos(a), horizontal * std::sin(a), 5.0);
      ray.direction = Perturb((victim - ray.origin).normalized(), 2 * kDeg, rng);
      rays.push_back(ray);
    }
    const LocalizationResult angular = IntersectRays(rays), distance = IntersectRays(rays, by_distance);
    ASSERT_TRUE(angular.ok && distance.ok) << angular.reason << distance.reason;
    angular_errors.push_back((angular.position - victim).norm());
    distance_errors.push_back((distance.position - victim).norm());
  }
  std::printf("6 near + 14 far rays, 2 deg: median error %.3f m with angular weights, %.3f m by distance\n",
              Median(angular_errors), Median(distance_errors));
  EXPECT_LT(Median(angular_errors), 0.7 * Median(distance_errors));
  EXPECT_LT(Median(angular_errors), 0.5);
}

TEST(LocalizerTest, EllipsoidCoversTheTruthAboutNinetyFivePercentOfTheTime) {
  // Exactly the estimator's model: each ray misses the victim by an isotropic Gaussian
  // perpendicular offset of 1 m; plain least squares (IRLS would reweight the tails).
  Rng rng(4);
  LocalizerOptions plain;
  plain.irls_iterations = 0;
  int covered = 0;
  const int trials = 400;
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::Vector3d victim(rng.Uniform(-50, 50), rng.Uniform(-50, 50), 0.0);
    std::vector<Ray> rays = NoisyRays(victim, 20, 0.0, rng);
    for (auto& ray : rays) {
      const Eigen::Vector3d e1 = ray.direction.unitOrthogonal(), e2 = ray.direction.cross(e1);
      ray.origin += rng.Normal() * e1 + rng.Normal() * e2;
    }
    const LocalizationResult r = IntersectRays(rays, plain);
    ASSERT_TRUE(r.ok);
    const Eigen::Vector3d e = r.position - victim;
    covered += e.dot(r.covariance.ldlt().solve(e)) <= kChiSquare3Dof95;
    // Axes: orthonormal, largest first, and the semi-axes are the covariance's.
    EXPECT_LT((r.ellipsoid_axes.transpose() * r.ellipsoid_axes - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_GE(r.ellipsoid_semi_axes(0), r.ellipsoid_semi_axes(1));
    EXPECT_GE(r.ellipsoid_semi_axes(1), r.ellipsoid_semi_axes(2));
    const Eigen::Vector3d a0 = r.ellipsoid_axes.col(0);
    EXPECT_NEAR(a0.dot(r.covariance * a0) * kChiSquare3Dof95, r.ellipsoid_semi_axes(0) * r.ellipsoid_semi_axes(0), 1e-9);
  }
  const double coverage = static_cast<double>(covered) / trials;
  std::printf("95%% ellipsoid coverage over %d trials: %.3f\n", trials, coverage);
  EXPECT_GT(coverage, 0.90);
  EXPECT_LT(coverage, 0.99);
}

TEST(LocalizerTest, TooFewOrNearParallelRaysAreRefusedWithAReason) {
  Ray a;
  a.origin = {0, 0, 10};
  a.direction = {1, 0, -1};
  EXPECT_FALSE(IntersectRays({}).ok);
  const LocalizationResult one = IntersectRays({a});
  EXPECT_FALSE(one.ok);
  EXPECT_NE(one.reason.find("at least 2 rays"), std::string::npos) << one.reason;
  Ray unused = a;
  unused.origin = {10, 0, 10};
  unused.direction = {-1, 0, -1};
  unused.weight = 0.0;
  EXPECT_FALSE(IntersectRays({a, unused}).ok) << "a zero-weight ray does not count";
  unused.weight = 1.0;
  EXPECT_TRUE(IntersectRays({a, unused}).ok);

  // Two rays 0.1 degrees apart: condition ~ 4 / theta^2 = 1.3e6.
  Ray b = a;
  b.origin = {0, 1, 10};
  b.direction = Eigen::AngleAxisd(0.1 * kDeg, Eigen::Vector3d::UnitZ()) * a.direction;
  const LocalizationResult parallel = IntersectRays({a, b});
  EXPECT_FALSE(parallel.ok);
  EXPECT_NE(parallel.reason.find("near-parallel"), std::string::npos) << parallel.reason;
  EXPECT_GT(parallel.condition, 1e5);
  // Exactly parallel rays from many places along a flight line.
  std::vector<Ray> line;
  for (int k = 0; k < 10; ++k) {
    Ray r = a;
    r.origin = {5.0 * k, 0, 10};
    line.push_back(r);
  }
  EXPECT_FALSE(IntersectRays(line).ok);
  // The limit is configurable: 1 degree apart passes the default, not a stricter limit
  // (the range test, below, off here: these two skew rays leave the range unknown).
  b.direction = Eigen::AngleAxisd(1.0 * kDeg, Eigen::Vector3d::UnitZ()) * a.direction;
  LocalizerOptions no_range_test;
  no_range_test.max_relative_uncertainty = 0;
  EXPECT_TRUE(IntersectRays({a, b}, no_range_test).ok);
  LocalizerOptions strict = no_range_test;
  strict.max_condition = 1e3;
  EXPECT_FALSE(IntersectRays({a, b}, strict).ok);
}

TEST(LocalizerTest, FixLessCertainThanItsRangeIsRefused) {
  // As on a simulated flyover: two observations 0.9 degrees apart from about one place
  // (the UAV moved 0.5 m), both pointing 45 degrees down at a victim 7 m away, missing
  // each other by 5 cm. The condition number (~1.6e4) passes; the rays "meet" hundreds of
  // metres away with an ellipsoid longer than that range.
  Ray a, b;
  a.origin = {0, 5, 5};
  a.direction = Eigen::Vector3d(0, -1, -1).normalized();
  b.origin = {0.5, 5, 5.05};
  b.direction = Eigen::AngleAxisd(0.9 * kDeg, Eigen::Vector3d::UnitZ()) * a.direction;
  LocalizerOptions off;
  off.max_relative_uncertainty = 0;
  const LocalizationResult accepted = IntersectRays({a, b}, off);
  ASSERT_TRUE(accepted.ok) << accepted.reason;
  EXPECT_LT(accepted.condition, 1e5);
  EXPECT_LT(accepted.ellipsoid_semi_axes(0), accepted.range) << "the misses alone look fine";
  EXPECT_GT(accepted.angular_semi_axis, accepted.range) << "2 degrees per ray do not";
  const LocalizationResult refused = IntersectRays({a, b});
  EXPECT_FALSE(refused.ok);
  EXPECT_NE(refused.reason.find("range is not determined"), std::string::npos) << refused.reason;
  EXPECT_NEAR(refused.range, accepted.range, 1e-9);
  // Rays from places 10 m apart, each within a degree of the victim: a good fix, kept.
  const Eigen::Vector3d victim(0, 0, 0);
  std::vector<Ray> spread;
  for (int k = 0; k < 3; ++k) {
    Ray r;
    r.origin = {-5.0 + 5.0 * k, 5, 5};
    r.direction = Eigen::AngleAxisd((k - 1) * 0.8 * kDeg, Eigen::Vector3d::UnitZ()) * (victim - r.origin).normalized();
    spread.push_back(r);
  }
  const LocalizationResult good = IntersectRays(spread);
  ASSERT_TRUE(good.ok) << good.reason;
  EXPECT_LT(std::max(good.ellipsoid_semi_axes(0), good.angular_semi_axis), good.range);
  EXPECT_LT((good.position - victim).norm(), 0.5);
}

TEST(LocalizerTest, GroundPriorPullsHeightToTheGround) {
  // Observations along one straight flight line at 15 m constrain height poorly.
  Rng rng(6);
  LocalizerOptions prior;
  prior.use_ground_prior = true;
  prior.ground_z = 0.0;
  prior.ground_sigma = 0.05;
  std::vector<double> z_free, z_prior, xy_free, xy_prior;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d victim(rng.Uniform(-20, 20), rng.Uniform(10, 30), 0.0);
    std::vector<Ray> rays(10);
    for (int k = 0; k < 10; ++k) {
      rays[k].origin = {-40.0 + 8.0 * k, 0.0, 15.0};
      rays[k].direction = Perturb((victim - rays[k].origin).normalized(), 3 * kDeg, rng);
      rays[k].weight = 1.0;  // 1 m perpendicular error, the same scale as ground_sigma
    }
    const LocalizationResult free = IntersectRays(rays), pulled = IntersectRays(rays, prior);
    ASSERT_TRUE(free.ok && pulled.ok);
    z_free.push_back(std::abs(free.position.z()));
    z_prior.push_back(std::abs(pulled.position.z()));
    xy_free.push_back((free.position - victim).head<2>().norm());
    xy_prior.push_back((pulled.position - victim).head<2>().norm());
    EXPECT_LT(pulled.covariance(2, 2), free.covariance(2, 2));
  }
  std::printf("ground prior (sigma 0.05 m): median |z| %.3f m -> %.3f m, median horizontal error %.3f m -> %.3f m\n",
              Median(z_free), Median(z_prior), Median(xy_free), Median(xy_prior));
  EXPECT_LT(Median(z_prior), 0.1);
  EXPECT_LT(Median(z_prior), 0.25 * Median(z_free));
  EXPECT_LE(Median(xy_prior), Median(xy_free));
}

TEST(LocalizerTest, BadInputIsRefusedNamingTheField) {
  Ray a, b;
  a.origin = {0, 0, 10};
  b.origin = {10, 0, 10};
  b.direction = {-1, 0, -1};
  std::vector<Ray> rays = {a, b};
  rays[1].origin.x() = std::numeric_limits<double>::quiet_NaN();
  ExpectThrowNaming<InputError>([&] { IntersectRays(rays); }, "rays[1].origin");
  rays = {a, b};
  rays[0].direction = Eigen::Vector3d::Zero();
  ExpectThrowNaming<InputError>([&] { IntersectRays(rays); }, "rays[0].direction");
  rays[0].direction = {std::numeric_limits<double>::infinity(), 0, 0};
  ExpectThrowNaming<InputError>([&] { IntersectRays(rays); }, "rays[0].direction");
  rays = {a, b};
  rays[1].weight = -1;
  ExpectThrowNaming<InputError>([&] { IntersectRays(rays); }, "rays[1].weight");
  LocalizerOptions o;
  o.huber_delta = 0;
  ExpectThrowNaming<ConfigError>([&] { IntersectRays({a, b}, o); }, "localizer.huber_delta");
  o = {};
  o.max_condition = 0.5;
  ExpectThrowNaming<ConfigError>([&] { IntersectRays({a, b}, o); }, "localizer.max_condition");
  o = {};
  o.max_relative_uncertainty = -1;
  ExpectThrowNaming<ConfigError>([&] { IntersectRays({a, b}, o); }, "localizer.max_relative_uncertainty");
  o = {};
  o.doa_sigma_deg = 0;
  ExpectThrowNaming<ConfigError>([&] { IntersectRays({a, b}, o); }, "localizer.doa_sigma_deg");
  o = {};
  o.ground_sigma = -1;
  ExpectThrowNaming<ConfigError>([&] { IntersectRays({a, b}, o); }, "localizer.ground_sigma");
  o = {};
  o.irls_iterations = -1;
  ExpectThrowNaming<ConfigError>([&] { IntersectRays({a, b}, o); }, "localizer.irls_iterations");
}

TEST(LocalizerTest, OptionsRoundTripThroughYaml) {
  LocalizerOptions o;
  o.huber_delta = 3.5;
  o.use_ground_prior = true;
  o.ground_z = -2;
  LocalizerOptions back;
  ReadOptions(YAML::Load(OptionsToString(o)), "test", back);
  EXPECT_EQ(back.huber_delta, 3.5);
  EXPECT_TRUE(back.use_ground_prior);
  EXPECT_EQ(back.ground_z, -2);
}

}  // namespace
}  // namespace skyear
