// Tests for runtime/ray_consensus: rays from a victim and from a rotor-noise false alarm give
// the better-supported position, not their average; false-alarm rays from one stretch of the
// route that meet far away, or too few agreeing rays, give no position, with the reason;
// random outlier rays do not move the fix; sky-side rays are refused with a reason; the
// incremental result equals the batch one; the disabled mode is plain IntersectRays; bad
// options and rays throw naming the field.
#include "runtime/ray_consensus.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

using test::ExpectThrowNaming;

const double kDeg = M_PI / 180.0;

// d turned by an isotropic Gaussian angle error of sigma radians per axis.
Eigen::Vector3d Perturb(const Eigen::Vector3d& d, double sigma, Rng& rng) {
  const Eigen::Vector3d e1 = d.unitOrthogonal(), e2 = d.cross(e1);
  return (d + sigma * (rng.Normal() * e1 + rng.Normal() * e2)).normalized();
}

// A straight route along x at y = -5, h = 10 m, one observation every `step` metres.
std::vector<Ray> RaysAt(const Eigen::Vector3d& target, double x0, double x1, double step, double sigma_deg, Rng& rng) {
  std::vector<Ray> rays;
  for (double x = x0; x <= x1 + 1e-9; x += step) {
    Ray r;
    r.origin = {x, -5.0, 10.0};
    r.direction = Perturb((target - r.origin).normalized(), sigma_deg * kDeg, rng);
    r.weight = 0.5;
    rays.push_back(r);
  }
  return rays;
}

TEST(RayConsensusTest, VictimAndFalseAlarmGiveTheBetterSupportedPositionNotTheirAverage) {
  Rng rng(7);
  const Eigen::Vector3d victim(0, 0, 0);
  // 13 rays at the victim while passing it, 2 degrees of DoA error each...
  std::vector<Ray> rays = RaysAt(victim, -30, 30, 5, 2.0, rng);
  // ...and, further along the route, 7 rays of a false alarm: the Sentinel fired on rotor
  // noise, whose direction is fixed in the body frame (ahead, slightly down, 1.5 m away),
  // so in the world the rays are parallel; and 6 at a second ground point 40 m off the route
  // (1 degree each: seen over 34 degrees from 41 m, its range is good to ~3 m).
  for (double x = 40; x <= 70; x += 5) {
    Ray r;
    r.origin = {x, -5.0, 10.0};
    r.direction = Perturb(Eigen::Vector3d(1.5, 0.2, -0.3).normalized(), 2.0 * kDeg, rng);
    rays.push_back(r);
  }
  const Eigen::Vector3d elsewhere(60, 35, 0);
  for (const Ray& r : RaysAt(elsewhere, 45, 70, 5, 1.0, rng)) rays.push_back(r);

  const ConsensusFix c = LocateByConsensus(rays, {});
  ASSERT_TRUE(c.fix.ok) << c.fix.reason;
  EXPECT_LT((c.fix.position - victim).norm(), 1.0) << c.fix.position.transpose();
  EXPECT_EQ(c.support, 13);
  EXPECT_EQ(c.outliers, 13);
  EXPECT_EQ(c.fix.rays_used, 13);
  EXPECT_GE(c.spread_deg, 60.0);
  EXPECT_NEAR(c.baseline_m, 60.0, 1e-6);
  // The runner-up is one of the others (the 7 parallel rotor rays agree with points far
  // along them, the 6 with the second ground point), far from the victim.
  EXPECT_GE(c.runner_up_support, 6);
  EXPECT_GT((c.runner_up - victim).norm(), 20.0) << c.runner_up.transpose();
  // Every ray into one least squares (Huber IRLS and all) lands metres away: the average
  // this test is about.
  const LocalizationResult all = IntersectRays(rays, {});
  EXPECT_GT((all.position - victim).norm(), 5.0) << all.position.transpose();

  // Without the victim's rays, the rotor rays' proposal is better supported (7) but seen over
  // too narrow an angle to give a range, so the next one, the second ground point, is reported.
  const std::vector<Ray> others(rays.begin() + 13, rays.end());
  const ConsensusFix o = LocateByConsensus(others, {});
  ASSERT_TRUE(o.fix.ok) << o.fix.reason;
  EXPECT_LT((o.fix.position - elsewhere).norm(), 3.0) << o.fix.position.transpose();
  EXPECT_EQ(o.support, 6);
}

TEST(RayConsensusTest, FalseAlarmRaysThatMeetFarAwayGiveNoPosition) {
  // Eight false-alarm rays near the start of the route that happen to meet 340 m behind it
  // (the shape of the fix 437 m from the victim that issue 19 reports): no position.
  Rng rng(3);
  const Eigen::Vector3d far(-436, -16, -10);
  const std::vector<Ray> rays = RaysAt(far, -100, -65, 5, 0.3, rng);
  ASSERT_EQ(rays.size(), 8u);
  const ConsensusFix c = LocateByConsensus(rays, {});
  EXPECT_FALSE(c.fix.ok);
  EXPECT_NE(c.fix.reason.find("max_range_m"), std::string::npos) << c.fix.reason;

  // The same rays meeting within range but seen over 35 m from 150 m away span 13 degrees...
  RayConsensusOptions wide;
  wide.max_range_m = 400;
  const ConsensusFix seen = LocateByConsensus(RaysAt(Eigen::Vector3d(-80, 150, 0), -100, -65, 5, 0.3, rng), wide);
  EXPECT_TRUE(seen.fix.ok) << seen.fix.reason;
  // ...and over 15 m, less than min_spread_deg 10: the range along the rays is not known.
  const ConsensusFix narrow = LocateByConsensus(RaysAt(Eigen::Vector3d(-80, 150, 0), -90, -75, 5, 0.3, rng), wide);
  EXPECT_FALSE(narrow.fix.ok);
  EXPECT_NE(narrow.fix.reason.find("less than min_spread_deg 10"), std::string::npos) << narrow.fix.reason;
}

TEST(RayConsensusTest, TooFewAgreeingRaysGiveNoPosition) {
  Rng rng(5);
  const std::vector<Ray> three = RaysAt(Eigen::Vector3d(0, 0, 0), -10, 10, 10, 1.0, rng);
  const ConsensusFix c = LocateByConsensus(three, {});
  EXPECT_FALSE(c.fix.ok);
  EXPECT_NE(c.fix.reason.find("fewer than min_rays 4"), std::string::npos) << c.fix.reason;
  RayConsensusOptions three_suffice;
  three_suffice.min_rays = 3;
  EXPECT_TRUE(LocateByConsensus(three, three_suffice).fix.ok);
  // One ray, or rays that never meet ahead of both, propose nothing.
  const ConsensusFix none = LocateByConsensus({three[0]}, {});
  EXPECT_FALSE(none.fix.ok);
  EXPECT_EQ(none.hypotheses, 0);
  EXPECT_NE(none.fix.reason.find("meet ahead of both"), std::string::npos) << none.fix.reason;
}

TEST(RayConsensusTest, RandomOutlierRaysDoNotMoveTheFix) {
  Rng rng(11);
  const Eigen::Vector3d victim(3, 2, 0);
  std::vector<Ray> rays = RaysAt(victim, -40, 40, 4, 3.0, rng);  // 21 rays, 3 degrees
  const size_t victim_rays = rays.size();
  for (int k = 0; k < 20; ++k) {
    Ray r;
    r.origin = {rng.Uniform(-40, 40), -5.0, 10.0};
    r.direction = Eigen::Vector3d(rng.Normal(), rng.Normal(), -std::abs(rng.Normal())).normalized();
    rays.insert(rays.begin() + static_cast<long>(rng.Below(rays.size() + 1)), r);
  }
  const ConsensusFix c = LocateByConsensus(rays, {});
  ASSERT_TRUE(c.fix.ok) << c.fix.reason;
  EXPECT_LT((c.fix.position - victim).norm(), 1.0) << c.fix.position.transpose();
  EXPECT_GE(c.support, static_cast<int>(victim_rays));
  EXPECT_LE(c.support, static_cast<int>(victim_rays) + 2) << "a random ray may point at the victim by chance";
}

TEST(RayConsensusTest, IncrementalEqualsBatchAndRaysOfWeightZeroNeverCount) {
  Rng rng(2);
  std::vector<Ray> rays = RaysAt(Eigen::Vector3d(0, 0, 0), -30, 30, 3, 2.0, rng);
  rays[4].weight = 0;  // an unusable observation keeps its index
  RayConsensus incremental;
  for (size_t k = 0; k < rays.size(); ++k) {
    incremental.Add(rays[k]);
    if (k + 1 < 6) continue;
    const std::vector<Ray> prefix(rays.begin(), rays.begin() + k + 1);
    const ConsensusFix a = incremental.Locate({}), b = LocateByConsensus(prefix, {});
    ASSERT_EQ(a.fix.ok, b.fix.ok);
    EXPECT_EQ(a.agreeing, b.agreeing);
    EXPECT_EQ((a.fix.position - b.fix.position).norm(), 0.0);
    EXPECT_EQ(std::count(a.agreeing.begin(), a.agreeing.end(), 4), 0);
  }
}

TEST(RayConsensusTest, DisabledIsPlainIntersectRays) {
  Rng rng(4);
  const std::vector<Ray> rays = RaysAt(Eigen::Vector3d(1, 1, 0), -20, 20, 5, 2.0, rng);
  RayConsensusOptions off;
  off.enabled = false;
  const ConsensusFix c = LocateByConsensus(rays, off);
  const LocalizationResult plain = IntersectRays(rays, {});
  ASSERT_TRUE(c.fix.ok);
  EXPECT_EQ((c.fix.position - plain.position).norm(), 0.0);
  EXPECT_EQ(c.support, plain.rays_used);
}

TEST(RayConsensusTest, SkySideRaysAreRefusedWithTheReason) {
  RayConsensusOptions options;
  EXPECT_EQ(SkySideReason(Eigen::Vector3d(1, 0, -0.2), options), "");
  const std::string why = SkySideReason(Eigen::Vector3d(1, 0, 0.2), options);
  EXPECT_NE(why.find("sky-side: world elevation 11.3 deg"), std::string::npos) << why;
  options.max_elevation_deg = 15;
  EXPECT_EQ(SkySideReason(Eigen::Vector3d(1, 0, 0.2), options), "");
}

TEST(RayConsensusTest, BadOptionsAndRaysThrowNamingTheField) {
  RayConsensusOptions o;
  o.consistency_deg = 0;
  ExpectThrowNaming<ConfigError>([&] { RayConsensus c(o); }, "consensus.consistency_deg");
  o = {};
  o.min_rays = 1;
  ExpectThrowNaming<ConfigError>([&] { RayConsensus c(o); }, "consensus.min_rays");
  o = {};
  o.max_range_m = -1;
  ExpectThrowNaming<ConfigError>([&] { RayConsensus c(o); }, "consensus.max_range_m");
  RayConsensus c;
  Ray bad;
  bad.direction = Eigen::Vector3d::Zero();
  ExpectThrowNaming<InputError>([&] { c.Add(bad); }, "consensus: rays[0].direction");
  bad.direction = -Eigen::Vector3d::UnitZ();
  bad.weight = std::nan("");
  ExpectThrowNaming<InputError>([&] { c.Add(bad); }, "consensus: rays[0].weight");
}

}  // namespace
}  // namespace skyear
