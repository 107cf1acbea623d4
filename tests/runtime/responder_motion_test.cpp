// Tests for runtime/responder on a moving array: a UAV passing 3 m over a broadband source at
// 0, 5 and 10 m/s, rendered with the simulator's exact moving-receiver delays
// (sim/array_scene.h), observed with the pose at the window centre. The direction turns
// while the window is recorded (at 10 m/s over a 0.5 s window, by up to 80 degrees above the
// source); the DoA error must stay within a stated bound of the hovering error, and the test
// prints the 1 s window's errors beside it, which is why the default window (ResponderOptions::retro_seconds) is 0.5 s.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "audio/level.h"
#include "core/options.h"
#include "core/rng.h"
#include "runtime/responder.h"
#include "runtime/ring_buffer.h"
#include "sim/array_scene.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

constexpr double kDeg = M_PI / 180.0;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Errors (degrees) of windows centred at x = -4 .. 4 m along y = 0, h = 3 m over a source at
// the origin, flying along +x at `speed`; white sensor noise 20 dB below the source at mic 0.
std::vector<double> PassErrors(double speed, double window_s, uint64_t seed) {
  const ArrayConfig array = LoadOptionsFile<ArrayConfig>(test::SourceDir() / "configs/arrays/circular7.yaml");
  const int rate = array.sample_rate;
  ResponderOptions options;
  options.retro_seconds = window_s;
  options.post_seconds = 0;
  options.weighting = "phat";  // no background in a single window
  Responder responder(array, options);
  const int64_t n = std::llround(window_s * rate);
  const FractionalDelayInterpolator interpolator;
  const Eigen::Vector3d source(0, 0, 0);
  Rng rng(seed);
  std::vector<double> errors;
  for (double centre_x = -4; centre_x <= 4 + 1e-9; centre_x += 1) {
    const Eigen::Vector3d centre(centre_x, 0, 3);
    const Eigen::Vector3d half(0.5 * speed * window_s, 0, 0);
    const Trajectory path = Trajectory::Straight(rate, n, centre - half, centre + half);
    SourceSignal signal;
    signal.origin = rate / 10;  // emitted from 0.1 s before the window, longer than any path
    signal.samples.resize(n + 2 * signal.origin);
    for (float& s : signal.samples) s = static_cast<float>(rng.Normal());
    AudioBuffer out;
    out.sample_rate = rate;
    out.channels = array.num_mics();
    out.samples.assign(static_cast<size_t>(n) * out.channels, 0.0f);
    PropagationOptions law;
    AddWorldPointSource(path, array, source, law, signal, interpolator, AllMics(array), &out);
    double power = 0;
    for (int64_t i = 0; i < n; ++i) power += out.samples[i * out.channels] * out.samples[i * out.channels];
    const double noise = std::sqrt(power / n) * 0.1;
    for (float& s : out.samples) s += static_cast<float>(noise * rng.Normal());
    RingBuffer ring(array.num_mics(), n);
    ring.WriteInterleaved(out.samples.data(), n);
    Pose pose;
    pose.t = 0.5 * window_s;
    pose.position = centre;
    const Observation o = responder.Observe(ring, n, pose);
    errors.push_back(AngleDeg(o.world_direction, (source - centre).normalized()));
  }
  return errors;
}

TEST(ResponderMotionTest, DoaErrorPassingThreeMetresOverTheSourceStaysBoundedUpTo10MetresPerSecond) {
  std::vector<double> hover, at5, at10;
  for (uint64_t seed : {1, 2, 3}) {
    for (double e : PassErrors(0, 0.5, seed)) hover.push_back(e);
    for (double e : PassErrors(5, 0.5, seed)) at5.push_back(e);
    for (double e : PassErrors(10, 0.5, seed)) at10.push_back(e);
  }
  const std::vector<double> long10 = PassErrors(10, 1.0, 1);
  std::printf("0.5 s window, passing 3 m over the source: median DoA error %.2f deg hovering, %.2f at 5 m/s, %.2f at 10 "
              "m/s (max %.1f); 1 s window at 10 m/s: median %.2f, max %.1f\n",
              Median(hover), Median(at5), Median(at10), *std::max_element(at10.begin(), at10.end()), Median(long10),
              *std::max_element(long10.begin(), long10.end()));
  EXPECT_LT(Median(hover), 2.0);
  // The bound: within 5 degrees of hovering in the median at 5 m/s, 10 at 10 m/s.
  EXPECT_LT(Median(at5), Median(hover) + 5.0);
  EXPECT_LT(Median(at10), Median(hover) + 10.0);
}

}  // namespace
}  // namespace skyear
