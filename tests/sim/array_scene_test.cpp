// Tests for sim/array_scene with synthetic signals (no corpus): arrival delays against
// |s - r_m| / c, Doppler on a moving array, 1/d rotor spreading, plane-wave delays, the
// levels that the rotor and ambience scaling give at mic 0, and the propagation laws.
#include "sim/array_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "audio/level.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

constexpr int kRate = 48000;

ArrayConfig Circular7() {
  ArrayConfig a;
  a.mics = {{0.0, 0.0, 0.02}, {0.1, 0.0, 0.0}, {0.05, 0.0866025404, 0.0}, {-0.05, 0.0866025404, 0.0},
            {-0.1, 0.0, 0.0}, {-0.05, -0.0866025404, 0.0}, {0.05, -0.0866025404, 0.0}};
  return a;
}

Vec3 Mic(const ArrayConfig& a, int m) { return Vec3(a.mics[m][0], a.mics[m][1], a.mics[m][2]); }

// A Gaussian pulse (sigma 4 samples: its spectrum is below -100 dB beyond 0.4 x the rate)
// emitted at source time `at_s`: its delayed copies are known exactly.
constexpr double kSigma = 4.0;
SourceSignal Pulse(int64_t origin, int64_t length, double at_s) {
  SourceSignal s;
  s.origin = origin;
  s.samples.resize(length);
  for (int64_t i = 0; i < length; ++i) {
    const double t = static_cast<double>(i - origin) - at_s * kRate;
    s.samples[i] = static_cast<float>(std::exp(-0.5 * t * t / (kSigma * kSigma)));
  }
  return s;
}

// Energy centroid (samples) and RMS-equivalent amplitude of channel c: for a sampled
// Gaussian pulse the centroid of its square is its centre.
struct PulseFit {
  double centre = 0.0;
  double amplitude = 0.0;
};
PulseFit FitPulse(const AudioBuffer& b, int c) {
  double e = 0.0, en = 0.0;
  for (int64_t n = 0; n < b.frames(); ++n) {
    const double v = b.samples[n * b.channels + c];
    e += v * v;
    en += v * v * n;
  }
  // sum_n g(n - tau)^2 = sigma sqrt(pi) for a unit Gaussian sampled finely enough.
  return {en / e, std::sqrt(e / (kSigma * std::sqrt(M_PI)))};
}

double LevelDbSpl(const std::vector<float>& x, double full_scale = 120.0) {
  return DbfsToDbSpl(RmsDbfs(x.data(), x.size()), full_scale);
}

// Band-limited noise as the corpus provides it: white at 16 kHz, resampled to 48 kHz,
// scaled to `db_spl` (RMS), with `margin` samples before time 0.
SourceSignal Noise(uint64_t seed, int64_t frames, int64_t margin, double db_spl) {
  Rng rng(seed);
  const int64_t n16 = (frames + 2 * margin) / 3 + 2;
  std::vector<float> x(n16);
  for (auto& v : x) v = static_cast<float>(rng.Normal());
  SourceSignal s;
  s.samples = Resample(x, 1, 16000, kRate);
  const double gain = std::pow(10.0, (db_spl - 120.0 - RmsDbfs(s.samples.data(), s.samples.size())) / 20.0);
  for (auto& v : s.samples) v = static_cast<float>(v * gain);
  s.origin = margin;
  return s;
}

TEST(FractionalDelayInterpolatorTest, TonesAtFractionalPositionsAreExactToTheStatedAccuracy) {
  const FractionalDelayInterpolator interp;
  for (double f : {0.05, 0.17, 0.3, 0.4}) {  // cycles per sample
    std::vector<float> x(512);
    for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(std::sin(2 * M_PI * f * i + 0.3));
    double worst = 0.0;
    for (double pos = 200.0; pos < 300.0; pos += 0.0137) {
      const double expected = std::sin(2 * M_PI * f * pos + 0.3);
      worst = std::max(worst, std::fabs(interp.At(x.data(), static_cast<int64_t>(x.size()), pos) - expected));
    }
    // Amplitude error A and phase rounding (1/2048 sample) bound the error: 2 pi f / 4096.
    const double bound = 2e-4 + 2 * M_PI * f / 4096.0;
    std::printf("[measured] interpolator: tone %.2f x rate, worst error %.2e (bound %.2e)\n", f, worst, bound);
    EXPECT_LT(worst, bound) << "f = " << f;
  }
  std::vector<float> w(32);
  interp.ExactTaps(0.37, w.data());
  double sum = 0;
  for (float v : w) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-6) << "unit DC gain";
  InterpolationOptions bad;
  bad.half_width = 6;
  EXPECT_THROW(bad.Validate(), ConfigError);
}

TEST(TrajectoryTest, SegmentsAreContiguousAndPositionsInterpolate) {
  EXPECT_THROW(Trajectory(kRate, {}), Error);
  EXPECT_THROW(Trajectory(kRate, {TrajectorySegment{0, 10, Vec3::Zero(), Vec3::Zero(), {}}, TrajectorySegment{11, 20, Vec3::Zero(), Vec3::Zero(), {}}}), Error);
  const Trajectory t(kRate, {TrajectorySegment{0, 100, Vec3(0, 0, 0), Vec3(10, 0, 0), {}},
                             TrajectorySegment{100, 200, Vec3(50, 0, 0), Vec3(50, 0, 0), Attitude{0, 0, 1.0}}});
  EXPECT_EQ(t.total_samples(), 200);
  EXPECT_NEAR(t.PositionAt(25).x(), 2.5, 1e-12);
  EXPECT_NEAR(t.PositionAt(100).x(), 50.0, 1e-12) << "a jump belongs to the next segment";
  EXPECT_NEAR(t.PositionAt(1e9).x(), 50.0, 1e-12) << "held beyond the end";
  EXPECT_DOUBLE_EQ(t.At(150).attitude.yaw, 1.0);
  EXPECT_NEAR(t.MaxDistanceTo(Vec3(0, 0, 0)), 50.0, 1e-12);
}

TEST(ArraySceneTest, StationaryArrayHearsEachMicAfterItsExactDistanceDelay) {
  const ArrayConfig array = Circular7();
  const Attitude attitude{0.1, -0.05, 0.7};  // a tilted, yawed array exercises the rotation
  const Vec3 uav(3.0, -4.0, 10.0), victim(0.0, 0.0, 0.0);
  const int64_t frames = 4000;
  const Trajectory traj = Trajectory::Stationary(kRate, frames, uav, attitude);
  PropagationOptions law;
  law.law = "amplitude";  // alpha 2: the stronger of the two laws, so a wrong exponent shows
  const SourceSignal pulse = Pulse(100, 4000, 0.005);
  AudioBuffer out{kRate, array.num_mics(), std::vector<float>(frames * array.num_mics(), 0.0f)};
  AddWorldPointSource(traj, array, victim, law, pulse, FractionalDelayInterpolator(), AllMics(array), &out);
  const Eigen::Matrix3d R = BodyToWorldRotation(attitude);
  double worst = 0.0;
  for (int m = 0; m < array.num_mics(); ++m) {
    const double d = (victim - (uav + R * Mic(array, m))).norm();
    const double expected = 0.005 * kRate + d / array.speed_of_sound * kRate;
    const PulseFit fit = FitPulse(out, m);
    worst = std::max(worst, std::fabs(fit.centre - expected));
    EXPECT_NEAR(fit.centre, expected, 0.05) << "mic " << m;
    EXPECT_NEAR(fit.amplitude / PropagationGain(law, d), 1.0, 1e-3) << "mic " << m;
  }
  std::printf("[measured] world point source, stationary array: worst arrival-delay error %.2e samples\n", worst);
  // The TDoA between mics is what the Responder measures: check one pair directly.
  const double d1 = (victim - (uav + R * Mic(array, 1))).norm(), d4 = (victim - (uav + R * Mic(array, 4))).norm();
  EXPECT_NEAR(FitPulse(out, 1).centre - FitPulse(out, 4).centre, (d1 - d4) / array.speed_of_sound * kRate, 0.02);
}

TEST(ArraySceneTest, RotorsArriveAfterTheirBodyDistanceWithOneOverDSpreading) {
  const ArrayConfig array = Circular7();
  const Vec3 rotor(0.2, -0.2, 0.05);
  const SourceSignal pulse = Pulse(200, 2000, 0.0);
  AudioBuffer out{kRate, array.num_mics(), std::vector<float>(1000 * array.num_mics(), 0.0f)};
  AddBodyPointSource(array, rotor, pulse, FractionalDelayInterpolator(), AllMics(array), &out);
  double worst = 0.0;
  for (int m = 0; m < array.num_mics(); ++m) {
    const double d = (rotor - Mic(array, m)).norm();
    const PulseFit fit = FitPulse(out, m);
    worst = std::max(worst, std::fabs(fit.centre - d / array.speed_of_sound * kRate));
    EXPECT_NEAR(fit.centre, d / array.speed_of_sound * kRate, 0.05) << "mic " << m;
    EXPECT_NEAR(fit.amplitude * d, 1.0, 1e-3) << "1/d at mic " << m;
  }
  std::printf("[measured] body-fixed rotor: worst arrival-delay error %.2e samples\n", worst);
  const Vec3 on_mic = Mic(array, 2);
  EXPECT_THROW(AddBodyPointSource(array, on_mic, pulse, FractionalDelayInterpolator(), AllMics(array), &out), ConfigError);
}

TEST(ArraySceneTest, PlaneWaveReachesMicsTowardsItsDirectionFirst) {
  const ArrayConfig array = Circular7();
  const Vec3 from = Vec3(0.6, -0.3, -0.74).normalized();
  const SourceSignal pulse = Pulse(300, 2000, 0.002);  // at the body origin at 2 ms
  AudioBuffer out{kRate, array.num_mics(), std::vector<float>(1000 * array.num_mics(), 0.0f)};
  AddBodyPlaneWave(array, from, pulse, FractionalDelayInterpolator(), AllMics(array), &out);
  for (int m = 0; m < array.num_mics(); ++m) {
    const PulseFit fit = FitPulse(out, m);
    EXPECT_NEAR(fit.centre, 0.002 * kRate - Mic(array, m).dot(from) / array.speed_of_sound * kRate, 0.05) << "mic " << m;
    EXPECT_NEAR(fit.amplitude, 1.0, 1e-3);
  }
}

// Zero-crossing frequency of channel c over [begin, end).
double MeasuredFrequency(const AudioBuffer& b, int c, int64_t begin, int64_t end) {
  double first = -1, last = -1;
  int64_t crossings = 0;
  for (int64_t n = begin; n + 1 < end; ++n) {
    const double y0 = b.samples[n * b.channels + c], y1 = b.samples[(n + 1) * b.channels + c];
    if ((y0 < 0) != (y1 < 0)) {
      const double t = (n + y0 / (y0 - y1)) / kRate;
      if (first < 0) first = t;
      last = t;
      ++crossings;
    }
  }
  return (crossings - 1) / (2.0 * (last - first));
}

TEST(ArraySceneTest, MovingArrayHearsTheDopplerShiftedTone) {
  const ArrayConfig array = Circular7();
  const double f = 1000.0, v = 20.0, c = array.speed_of_sound;
  const Vec3 victim(2000.0, 0.0, 10.0);  // on the line of motion: radial speed is v throughout
  const int64_t frames = 3 * kRate;
  SourceSignal tone;
  tone.origin = static_cast<int64_t>(7.0 * kRate);  // emission times from -7 s: the sound in flight
  tone.samples.resize(tone.origin + frames + 100);
  for (size_t i = 0; i < tone.samples.size(); ++i)
    tone.samples[i] = static_cast<float>(std::sin(2 * M_PI * f * (static_cast<double>(i) - tone.origin) / kRate));
  PropagationOptions law;
  for (double direction : {+1.0, -1.0}) {  // towards the victim, then away
    const Trajectory traj = Trajectory::Straight(kRate, frames, Vec3(0, 0, 10), Vec3(direction * v * 3.0, 0, 10));
    AudioBuffer out{kRate, 1, std::vector<float>(frames, 0.0f)};
    AddWorldPointSource(traj, array, victim, law, tone, FractionalDelayInterpolator(), {0}, &out);
    // The distance gain drifts by a few percent over the run; zero crossings do not see it.
    const double radial = -direction * v;  // d(distance)/dt
    const double expected = f * (1.0 - radial / c);
    const double measured = MeasuredFrequency(out, 0, kRate / 2, frames - kRate / 2);
    std::printf("[measured] Doppler, %s at %.0f m/s: %.5f Hz, expected f(1 - v_r/c) = %.5f Hz (shift %+.3f Hz, error %.1e Hz)\n",
                direction > 0 ? "approaching" : "receding", v, measured, expected, expected - f, measured - expected);
    EXPECT_NEAR(measured, expected, 0.01);
  }
}

TEST(ArraySceneTest, RotorLevelsSumToTheUavLevelAtMic0) {
  const ArrayConfig array = Circular7();
  const std::vector<Vec3> rotors = {{0.2, 0.2, 0.05}, {0.2, -0.2, 0.05}, {-0.2, 0.2, 0.05}, {-0.2, -0.2, 0.05}};
  const double target = 75.0;
  const double per_rotor = RotorLevelAt1mDbSpl(array, rotors, target);
  EXPECT_NEAR(per_rotor, target - 10 * std::log10(4.0 / 0.0809), 1e-9) << "4 rotors at 0.284 m from mic 0";
  const int64_t frames = 4 * kRate;
  AudioBuffer mic0{kRate, 1, std::vector<float>(frames, 0.0f)};
  for (size_t k = 0; k < rotors.size(); ++k)
    AddBodyPointSource(array, rotors[k], Noise(11 + k, frames, 200, per_rotor), FractionalDelayInterpolator(), {0}, &mic0);
  const double level = LevelDbSpl(mic0.samples);
  std::printf("[measured] rotors: mic 0 UAV level %.3f dB SPL (target %.1f), each rotor %.2f dB SPL at 1 m\n", level,
              target, per_rotor);
  EXPECT_NEAR(level, target, 1.0);
  EXPECT_NEAR(level, target, 0.2) << "independent noises add in power";
}

TEST(ArraySceneTest, PlaneWavesMakeADiffuseFieldAtTheAmbienceLevel) {
  const ArrayConfig array = Circular7();
  const int waves = 16;
  const double target = 25.0, per_wave = target - 10 * std::log10(waves);
  const auto dirs = RandomDirections(5, waves);
  for (const auto& d : dirs) EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  const int64_t frames = 4 * kRate;
  AudioBuffer out{kRate, array.num_mics(), std::vector<float>(frames * array.num_mics(), 0.0f)};
  for (int w = 0; w < waves; ++w)
    AddBodyPlaneWave(array, dirs[w], Noise(100 + w, frames, 200, per_wave), FractionalDelayInterpolator(), AllMics(array), &out);
  for (int m = 0; m < array.num_mics(); ++m) {
    std::vector<float> ch(frames);
    for (int64_t n = 0; n < frames; ++n) ch[n] = out.samples[n * array.num_mics() + m];
    const double level = LevelDbSpl(ch);
    if (m == 0) std::printf("[measured] ambience: mic 0 level %.3f dB SPL (target %.1f, %d waves)\n", level, target, waves);
    EXPECT_NEAR(level, target, 1.0) << "mic " << m;
  }
}

TEST(ArraySceneTest, VictimLevelFollowsTheConfiguredLaw) {
  const ArrayConfig array = Circular7();
  const int64_t frames = 2 * kRate;
  struct Case {
    const char* law;
    double alpha, db_per_doubling;
  };
  for (const Case& k : {Case{"amplitude", 2.0, 40 * std::log10(2.0)}, Case{"amplitude", 2.5, 50 * std::log10(2.0)},
                        Case{"intensity", 2.0, 20 * std::log10(2.0)}}) {
    PropagationOptions law;
    law.law = k.law;
    law.alpha = k.alpha;
    // 120 dB SPL at 1 m, emitted over the whole emission window that reaches the array.
    const SourceSignal victim = Noise(7, frames, kRate / 4, 120.0);
    double level[2];
    for (int i = 0; i < 2; ++i) {
      const double d = 10.0 * (i + 1);
      const Trajectory traj = Trajectory::Stationary(kRate, frames, Vec3(0, 0, d - 0.02));  // mic 0 at d
      AudioBuffer mic0{kRate, 1, std::vector<float>(frames, 0.0f)};
      AddWorldPointSource(traj, array, Vec3::Zero(), law, victim, FractionalDelayInterpolator(), {0}, &mic0);
      const std::vector<float> tail(mic0.samples.begin() + kRate / 10, mic0.samples.end());  // after the first arrival
      level[i] = LevelDbSpl(tail);
    }
    const double at10 = 120.0 - (k.law == std::string("amplitude") ? 20 * k.alpha : 10 * k.alpha);
    std::printf("[measured] %s law alpha %.1f: %.3f dB SPL at 10 m (expected %.3f), %.3f dB less at 20 m (expected %.3f)\n",
                k.law, k.alpha, level[0], at10, level[0] - level[1], k.db_per_doubling);
    EXPECT_NEAR(level[0], at10, 0.5);
    EXPECT_NEAR(level[0] - level[1], k.db_per_doubling, 0.5);
  }
}

}  // namespace
}  // namespace skyear
