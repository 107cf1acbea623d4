// Tests for runtime/doa: plane waves at 0 dB SNR through GCC-PHAT give DoAs within 2
// degrees (median) for a planar and a non-planar array, the signs follow DESIGN.md, exact
// TDoAs give exact directions, the unit-length constraint beats normalising the free
// solution on the nearly planar circular7, the planar rule picks the ground side, PlaneSide::kGround moves
// a flat array's sky-side solution there (and leaves a 3-D array's), and the attitude
// rotation and angle conventions are as documented.
#include "runtime/doa.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "core/options.h"
#include "core/rng.h"
#include "runtime/gcc_phat.h"
#include "tests/runtime/plane_wave.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

using test::ExpectThrowNaming;

constexpr int kWindow = 24000;  // 0.5 s at 48 kHz

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// Uniform on the lower half of the unit sphere (below the array plane).
Eigen::Vector3d RandomLowerDirection(Rng& rng) {
  const double z = -rng.Uniform(0.0, 1.0), azimuth = rng.Uniform(-M_PI, M_PI);
  const double rho = std::sqrt(1.0 - z * z);
  return {rho * std::cos(azimuth), rho * std::sin(azimuth), z};
}

std::vector<double> ExactTdoas(const ArrayConfig& array, const Eigen::Vector3d& u) {
  const auto delays = test::PlaneWaveDelays(array, u);
  std::vector<double> t(delays.size());
  for (size_t m = 0; m < delays.size(); ++m) t[m] = (delays[m] - delays[0]) / array.sample_rate;
  return t;
}

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  return i + 1 < v.size() ? v[i] + (pos - i) * (v[i + 1] - v[i]) : v.back();
}

struct ErrorStats {
  double median, p90;
};

// 40 seeded directions in the lower hemisphere, 0 dB SNR per mic (white noise).
ErrorStats PlaneWaveErrors(const ArrayConfig& array, bool expect_planar, uint64_t seed,
                           test::SourceSpectrum spectrum = test::SourceSpectrum::kWhite) {
  GccPhat gcc(array, kWindow);
  Rng rng(seed);
  std::vector<double> errors;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Vector3d u = RandomLowerDirection(rng);
    const auto x = test::DelayedSignals(test::PlaneWaveDelays(array, u), kWindow, 0.0, DeriveSeed(seed, {uint64_t(trial)}), spectrum);
    const DoaEstimate est = EstimateDoa(array, TdoaSeconds(gcc.Compute(x)));
    EXPECT_EQ(est.planar, expect_planar);
    errors.push_back(AngleDeg(est.u, u));
  }
  return {Quantile(errors, 0.5), Quantile(errors, 0.9)};
}

TEST(DoaTest, PlaneWavesAtZeroDbSnrOnThePlanarRing) {
  const ErrorStats s = PlaneWaveErrors(test::Circular7(0.0), true, 1);
  std::printf("planar circular7 (centre in the ring plane), 0 dB SNR, 0.5 s: median %.3f deg, p90 %.3f deg\n",
              s.median, s.p90);
  EXPECT_LE(s.median, 2.0);
  EXPECT_LE(s.p90, 2.0);
}

TEST(DoaTest, PlaneWavesAtZeroDbSnrOnNonPlanarArrays) {
  const ErrorStats raised = PlaneWaveErrors(test::Circular7(0.05), false, 2);
  std::printf("circular7 with the centre mic 5 cm above the ring, 0 dB SNR, 0.5 s: median %.3f deg, p90 %.3f deg\n",
              raised.median, raised.p90);
  EXPECT_LE(raised.median, 2.0);
  EXPECT_LE(raised.p90, 2.0);
  const auto config = LoadOptionsFile<ArrayConfig>(test::SourceDir() / "configs/arrays/circular7.yaml");
  const ErrorStats shipped = PlaneWaveErrors(config, false, 3);
  std::printf("configs/arrays/circular7.yaml (centre 2 cm above), 0 dB SNR, 0.5 s: median %.3f deg, p90 %.3f deg\n",
              shipped.median, shipped.p90);
  EXPECT_LE(shipped.median, 2.0);
  EXPECT_LE(shipped.p90, 2.0);
}

TEST(DoaTest, PinkSourceInWhiteNoiseAtZeroDbSnr) {
  // Most of a pink source's power is at low frequencies, where the 0.1 m ring resolves
  // least, and PHAT gives the noise-dominated high bins equal weight: a harder case.
  const auto pink = test::SourceSpectrum::kPink;
  const ErrorStats flat = PlaneWaveErrors(test::Circular7(0.0), true, 4, pink);
  const ErrorStats raised = PlaneWaveErrors(test::Circular7(0.05), false, 5, pink);
  std::printf("pink source, 0 dB SNR, 0.5 s: planar ring median %.3f deg, p90 %.3f deg; centre raised 5 cm median "
              "%.3f deg, p90 %.3f deg\n",
              flat.median, flat.p90, raised.median, raised.p90);
  EXPECT_LE(flat.median, 2.0);
  EXPECT_LE(flat.p90, 2.0);
  EXPECT_LE(raised.median, 2.0);
  EXPECT_LE(raised.p90, 2.0);
}

TEST(DoaTest, SourceAheadAndBelowGivesForwardDownwardDirection) {
  // Integer-sample delays in the time domain (no FFT convention involved): a source ahead
  // (+x) and below reaches mic 1 (x = +0.1 m) first and mic 4 (x = -0.1 m) last.
  const ArrayConfig array = test::Circular7(0.05);
  const Eigen::Vector3d truth = Eigen::Vector3d(1.0, 0.0, -1.0).normalized();
  const auto delays = test::PlaneWaveDelays(array, truth);
  Rng rng(5);
  std::vector<float> source(kWindow + 200);
  for (auto& v : source) v = static_cast<float>(rng.Normal());
  std::vector<std::vector<float>> x(7, std::vector<float>(kWindow));
  for (int m = 0; m < 7; ++m) {
    const int shift = static_cast<int>(std::lround(delays[m]));
    for (int i = 0; i < kWindow; ++i) x[m][i] = source[100 + i - shift];
  }
  GccPhat gcc(array, kWindow);
  const auto tdoa = gcc.Compute(x);
  EXPECT_LT(tdoa[1].tdoa_s, 0) << "mic 1 is nearest the source: negative TDoA";
  EXPECT_GT(tdoa[4].tdoa_s, 0) << "mic 4 is farthest: positive TDoA";
  const DoaEstimate est = EstimateDoa(array, TdoaSeconds(tdoa));
  EXPECT_GT(est.u.x(), 0.6);
  EXPECT_LT(est.u.z(), -0.6);
  EXPECT_LT(AngleDeg(est.u, truth), 5.0) << "integer rounding of the delays costs a few degrees at most";
  EXPECT_NEAR(est.azimuth, 0.0, 0.1);
  EXPECT_LT(est.elevation, -0.6);
}

TEST(DoaTest, ExactTdoasGiveExactDirections) {
  Rng rng(9);
  for (const double height : {0.0, 0.02, 0.05}) {
    const ArrayConfig array = test::Circular7(height);
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Vector3d u = RandomLowerDirection(rng);
      const DoaEstimate est = EstimateDoa(array, ExactTdoas(array, u));
      EXPECT_LT((est.u - u).norm(), 1e-9) << "height " << height;
      EXPECT_LT(est.residual, 1e-12);
      EXPECT_NEAR(est.quality, 1.0, 1e-12);
      // A planar array solves only the in-plane part by least squares.
      EXPECT_NEAR(est.solution_norm, height == 0.0 ? std::sqrt(1.0 - u.z() * u.z()) : 1.0, 1e-9);
      EXPECT_EQ(est.planar, height == 0.0);
    }
  }
  // A common offset in the arrival times cancels.
  const ArrayConfig array = test::Circular7(0.05);
  const Eigen::Vector3d u = Eigen::Vector3d(-0.3, 0.5, -0.8).normalized();
  auto t = ExactTdoas(array, u);
  for (auto& v : t) v += 0.123;
  EXPECT_LT((EstimateDoa(array, t).u - u).norm(), 1e-9);
}

TEST(DoaTest, UnitConstraintBeatsNormalisingOnANearlyPlanarArray) {
  // configs/arrays/circular7.yaml has its centre mic 2 cm above the 10 cm ring: the free
  // least-squares solution's vertical part rests on 2 cm baselines. Every mic's arrival
  // time off by 0.5 samples rms, independently (what rotor noise leaves after GCC); mic 0's
  // error is common to all TDoAs and moves only that vertical part. 200 directions below.
  const auto array = LoadOptionsFile<ArrayConfig>(test::SourceDir() / "configs/arrays/circular7.yaml");
  Eigen::Matrix<double, 6, 3> g;
  for (int m = 1; m < 7; ++m)
    for (int k = 0; k < 3; ++k) g(m - 1, k) = array.mics[m][k] - array.mics[0][k];
  Rng rng(12);
  std::vector<double> constrained, normalised;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d u = RandomLowerDirection(rng);
    auto t = ExactTdoas(array, u);
    const double e0 = 0.5 * rng.Normal();
    for (int m = 1; m < 7; ++m) t[m] += (0.5 * rng.Normal() - e0) / array.sample_rate;
    constrained.push_back(AngleDeg(EstimateDoa(array, t).u, u));
    Eigen::Matrix<double, 6, 1> v;
    for (int m = 1; m < 7; ++m) v(m - 1) = array.speed_of_sound * t[m];
    const Eigen::Vector3d free = -(g.transpose() * g).ldlt().solve(g.transpose() * v);
    normalised.push_back(AngleDeg(free, u));
  }
  std::printf("circular7, arrival-time error 0.5 samples rms per mic: median DoA error %.2f deg (|u| = 1 constraint), %.2f deg "
              "(free solution normalised); p90 %.2f vs %.2f\n",
              Quantile(constrained, 0.5), Quantile(normalised, 0.5), Quantile(constrained, 0.9), Quantile(normalised, 0.9));
  EXPECT_LT(Quantile(constrained, 0.5), 0.6 * Quantile(normalised, 0.5));
  EXPECT_LT(Quantile(constrained, 0.9), 0.6 * Quantile(normalised, 0.9));
  EXPECT_LT(Quantile(constrained, 0.5), 3.0);
}

TEST(DoaTest, PlanarArrayPutsTheSourceOnTheGroundSide) {
  const ArrayConfig flat = test::Circular7(0.0);
  // A source above the plane gives the same TDoAs as its mirror image below it.
  const Eigen::Vector3d above = Eigen::Vector3d(0.4, -0.2, 0.7).normalized();
  const DoaEstimate est = EstimateDoa(flat, ExactTdoas(flat, above));
  EXPECT_LT((est.u - Eigen::Vector3d(above.x(), above.y(), -above.z())).norm(), 1e-9);
  // TDoAs too long for any direction (a wrong speed of sound): u lies in the plane.
  auto t = ExactTdoas(flat, Eigen::Vector3d(1.0, 0.0, 0.0));
  for (auto& v : t) v *= 1.2;
  const DoaEstimate stretched = EstimateDoa(flat, t);
  EXPECT_NEAR(stretched.solution_norm, 1.2, 1e-9);
  EXPECT_NEAR(stretched.u.z(), 0.0, 1e-12);
  EXPECT_NEAR(stretched.u.x(), 1.0, 1e-9);
  // rms of 20% of the baselines' x-extent, 0.1 and 0.05 m: 0.014 m, two samples of path.
  EXPECT_NEAR(stretched.residual, 0.2 * std::sqrt((2 * 0.01 + 4 * 0.0025) / 6), 1e-9);
  EXPECT_LT(stretched.quality, 0.2);
  // A tilted planar array (rolled 30 degrees) still resolves towards body -z.
  ArrayConfig tilted = flat;
  const Eigen::Matrix3d roll = BodyToWorld(0.5, 0.0, 0.0);
  for (auto& mic : tilted.mics) {
    const Eigen::Vector3d r = roll * Eigen::Vector3d(mic[0], mic[1], mic[2]);
    mic = {r.x(), r.y(), r.z()};
  }
  const Eigen::Vector3d below = Eigen::Vector3d(0.1, 0.3, -0.9).normalized();
  const DoaEstimate tilted_est = EstimateDoa(tilted, ExactTdoas(tilted, below));
  EXPECT_TRUE(tilted_est.planar);
  EXPECT_LT((tilted_est.u - below).norm(), 1e-9);
}

TEST(DoaTest, GroundSideMovesAFlatArraysSkySideSolutionBelowThePlane) {
  // circular7 (centre 2 cm above a 10 cm ring: flatness 0.28 < kFlatArrayRatio): a sky-side
  // solution, as noise in the short out-of-plane baselines gives at low SNR, is mirrored to
  // the ground side with PlaneSide::kGround, and left where it is with kFree.
  const ArrayConfig array = test::Circular7(0.02);
  const Eigen::Vector3d above = Eigen::Vector3d(0.4, -0.2, 0.3).normalized();
  const DoaEstimate free = EstimateDoa(array, ExactTdoas(array, above), {}, PlaneSide::kFree);
  EXPECT_LT((free.u - above).norm(), 1e-9);
  EXPECT_FALSE(free.ground_side_forced);
  const DoaEstimate ground = EstimateDoa(array, ExactTdoas(array, above), {}, PlaneSide::kGround);
  EXPECT_TRUE(ground.ground_side_forced);
  EXPECT_TRUE(ground.planar);
  EXPECT_LT((ground.u - Eigen::Vector3d(above.x(), above.y(), -above.z())).norm(), 1e-9);
  // A ground-side solution is not touched.
  const Eigen::Vector3d below = Eigen::Vector3d(0.4, -0.2, -0.3).normalized();
  const DoaEstimate kept = EstimateDoa(array, ExactTdoas(array, below), {}, PlaneSide::kGround);
  EXPECT_FALSE(kept.ground_side_forced);
  EXPECT_LT((kept.u - below).norm(), 1e-9);
  // Nor is a 3-D array's sky-side solution (centre 5 cm up: flatness 0.71), whose normal
  // component is measured.
  const ArrayConfig solid = test::Circular7(0.05);
  const DoaEstimate measured = EstimateDoa(solid, ExactTdoas(solid, above), {}, PlaneSide::kGround);
  EXPECT_FALSE(measured.ground_side_forced);
  EXPECT_LT((measured.u - above).norm(), 1e-9);
}

TEST(DoaTest, ZeroWeightDropsABadMic) {
  const ArrayConfig array = test::Circular7(0.05);
  const Eigen::Vector3d u = Eigen::Vector3d(0.2, 0.6, -0.7).normalized();
  auto t = ExactTdoas(array, u);
  t[3] += 20.0 / array.sample_rate;  // a wrong peak
  const DoaEstimate unweighted = EstimateDoa(array, t);
  EXPECT_GT(AngleDeg(unweighted.u, u), 5.0);
  EXPECT_LT(unweighted.quality, 0.5);
  std::vector<double> w(7, 1.0);
  w[3] = 0.0;
  const DoaEstimate weighted = EstimateDoa(array, t, w);
  EXPECT_LT((weighted.u - u).norm(), 1e-9);
  EXPECT_NEAR(weighted.quality, 1.0, 1e-9);
}

TEST(DoaTest, AngleConventions) {
  const ArrayConfig array = test::Circular7(0.05);
  const DoaEstimate left = EstimateDoa(array, ExactTdoas(array, Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(left.azimuth, M_PI / 2, 1e-9);
  EXPECT_NEAR(left.elevation, 0.0, 1e-9);
  const DoaEstimate down = EstimateDoa(array, ExactTdoas(array, -Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(down.elevation, -M_PI / 2, 1e-6);
  const Eigen::Vector3d v = DirectionFromAngles(2.0, -0.4);
  const DoaEstimate back = EstimateDoa(array, ExactTdoas(array, v));
  EXPECT_NEAR(back.azimuth, 2.0, 1e-9);
  EXPECT_NEAR(back.elevation, -0.4, 1e-9);
}

TEST(DoaTest, BodyToWorldIsYawPitchRollAboutZYX) {
  const double d90 = M_PI / 2;
  // Yaw +90: nose (x) turns left, to world +y.
  EXPECT_LT((RotateBodyToWorld(Eigen::Vector3d::UnitX(), 0, 0, d90) - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // Pitch +90 about +y (left): the nose goes down.
  EXPECT_LT((RotateBodyToWorld(Eigen::Vector3d::UnitX(), 0, d90, 0) + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  // Roll +90 about +x: the left side goes up.
  EXPECT_LT((RotateBodyToWorld(Eigen::Vector3d::UnitY(), d90, 0, 0) - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  // Order: R = Rz(yaw) Ry(pitch) Rx(roll), roll applied first to a body vector.
  const double roll = 0.3, pitch = -0.2, yaw = 1.1;
  Eigen::Matrix3d rx, ry, rz;
  rx << 1, 0, 0, 0, std::cos(roll), -std::sin(roll), 0, std::sin(roll), std::cos(roll);
  ry << std::cos(pitch), 0, std::sin(pitch), 0, 1, 0, -std::sin(pitch), 0, std::cos(pitch);
  rz << std::cos(yaw), -std::sin(yaw), 0, std::sin(yaw), std::cos(yaw), 0, 0, 0, 1;
  const Eigen::Matrix3d r = BodyToWorld(roll, pitch, yaw);
  EXPECT_LT((r - rz * ry * rx).norm(), 1e-12);
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(DoaTest, BadInputIsRefusedNamingTheField) {
  const ArrayConfig array = test::Circular7(0.05);
  const std::vector<double> t(7, 0.0);
  ExpectThrowNaming<InputError>([&] { EstimateDoa(array, std::vector<double>(6, 0.0)); }, "tdoas: expected 7");
  auto nan = t;
  nan[2] = std::numeric_limits<double>::quiet_NaN();
  ExpectThrowNaming<InputError>([&] { EstimateDoa(array, nan); }, "tdoas[2]");
  ExpectThrowNaming<InputError>([&] { EstimateDoa(array, t, std::vector<double>(3, 1.0)); }, "weights: expected 7");
  std::vector<double> w(7, 1.0);
  w[5] = -1.0;
  ExpectThrowNaming<InputError>([&] { EstimateDoa(array, t, w); }, "weights[5]");
  w = {1, 1, 0, 0, 0, 0, 0};  // one baseline left: only its own direction is observable
  ExpectThrowNaming<InputError>([&] { EstimateDoa(array, t, w); }, "weights");
  ArrayConfig line;
  line.mics = {{0, 0, 0}, {0.1, 0, 0}, {-0.1, 0, 0}, {0.2, 0, 0}};
  ExpectThrowNaming<ConfigError>([&] { EstimateDoa(line, std::vector<double>(4, 0.0)); }, "collinear");
  ArrayConfig bad = array;
  bad.speed_of_sound = 0;
  ExpectThrowNaming<ConfigError>([&] { EstimateDoa(bad, t); }, "array.speed_of_sound");
}

}  // namespace
}  // namespace skyear
