// Tests for runtime/responder: a plane-wave victim written into a RingBuffer and
// triggered at a known sample gives its DoA within 2 degrees at 0 dB white-noise SNR on
// the planar and the non-planar array; the attitude turns the DoA into the world frame
// (yaw 90 degrees; a victim below and ahead of a moving UAV, through a pose log; rays of
// several observations meet at the victim); the noise-aware weighting is measured against
// plain PHAT (and against extra SNR weights) with a louder directional rotor source, with
// bounds set from the spread over 20 seed sets (the disabled *OverSeedSets tests), and a
// window holding only the rotor is unusable; GccPhat's per-bin weights and cross-spectrum
// offsets; channel-count, missing-window and option errors.
#include "runtime/responder.h"

#include <fftw3.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>

#include "core/allocator.h"
#include "core/options.h"
#include "core/rng.h"
#include "tests/runtime/plane_wave.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

using test::ExpectThrowNaming;

// Every simulated scene allocates ~20 MB of signals in blocks of up to a few MB, which
// glibc would map, fault in and unmap afresh each time: tuned, the test runs ~1.5x faster.
const bool kAllocatorTuned = TuneAllocatorForTensors();

constexpr int kRate = 48000;
// One period of every simulated source: 2.73 s, long enough for the noise stretch, the gap
// and the window. Every source is periodic in it, so a delay is an exact phase shift.
constexpr int kPeriod = 1 << 17;
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kDeg = M_PI / 180.0;

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double Hz(int bin) { return static_cast<double>(bin) * kRate / kPeriod; }

// Voice-like: 200 Hz to 5 kHz, flat to 800 Hz, then falling 6 dB per octave (shouted
// speech's long-term spectrum, roughly).
std::vector<std::complex<double>> VictimSpectrum(Rng& rng) {
  std::vector<std::complex<double>> x(kPeriod / 2 + 1, 0.0);
  for (size_t k = 1; k + 1 < x.size(); ++k) {
    const double f = Hz(k);
    if (f < 200 || f > 5000) continue;
    x[k] = (f < 800 ? 1.0 : 800.0 / f) * std::complex<double>(rng.Normal(), rng.Normal());
  }
  return x;
}

// Rotor ego-noise: harmonics 1..25 of a 190 Hz blade-passing frequency (amplitude 1/h,
// random phases), and as much power again of red broadband noise (power falling as
// 1/f^2 above 100 Hz), the whole of it coherent: one source, one direction.
std::vector<std::complex<double>> RotorSpectrum(Rng& rng, double f0 = 190.0) {
  std::vector<std::complex<double>> tones(kPeriod / 2 + 1, 0.0), broad(kPeriod / 2 + 1, 0.0);
  const int fundamental = static_cast<int>(std::lround(f0 * kPeriod / kRate));
  for (int h = 1; h <= 25; ++h) tones[h * fundamental] = std::polar(1.0 / h, rng.Uniform(-M_PI, M_PI));
  for (size_t k = 1; k + 1 < broad.size(); ++k)
    broad[k] = (100.0 / std::max(100.0, Hz(k))) * std::complex<double>(rng.Normal(), rng.Normal());
  double pt = 0, pb = 0;
  for (size_t k = 0; k < tones.size(); ++k) pt += std::norm(tones[k]), pb += std::norm(broad[k]);
  for (size_t k = 0; k < tones.size(); ++k) tones[k] += std::sqrt(pt / pb) * broad[k];
  return tones;
}

// One period of a plane wave with `spectrum` from direction u (array to source), per mic,
// scaled so mic 0 has unit power.
std::vector<std::vector<float>> PlaneWave(const ArrayConfig& array, const Eigen::Vector3d& u,
                                          const std::vector<std::complex<double>>& spectrum) {
  const auto delays = test::PlaneWaveDelays(array, u);
  float* time = fftwf_alloc_real(kPeriod);
  fftwf_complex* freq = fftwf_alloc_complex(kPeriod / 2 + 1);
  const fftwf_plan plan = fftwf_plan_dft_c2r_1d(kPeriod, freq, time, FFTW_ESTIMATE);
  std::vector<std::vector<float>> out(delays.size(), std::vector<float>(kPeriod));
  for (size_t m = 0; m < delays.size(); ++m) {
    // x(t - d) has spectrum X e^{-i w d}; the phasor turns by a fixed step per bin.
    const std::complex<double> step = std::polar(1.0, -2.0 * M_PI * delays[m] / kPeriod);
    std::complex<double> phasor = 1.0;
    for (size_t k = 0; k < spectrum.size(); ++k, phasor *= step) {
      const std::complex<double> v = spectrum[k] * phasor;
      freq[k][0] = static_cast<float>(v.real());
      freq[k][1] = static_cast<float>(v.imag());
    }
    fftwf_execute(plan);
    std::copy(time, time + kPeriod, out[m].begin());
  }
  fftwf_destroy_plan(plan);
  fftwf_free(freq);
  fftwf_free(time);
  double power = 0;
  for (float v : out[0]) power += static_cast<double>(v) * v / kPeriod;
  const float scale = static_cast<float>(1.0 / std::sqrt(power));
  for (auto& c : out)
    for (auto& v : c) v *= scale;
  return out;
}

struct Scene {
  Eigen::Vector3d victim = DirectionFromAngles(0.5, -0.9);  // body frame, array to victim
  double onset_s = 1.8;         // the victim is silent before (10 ms raised-cosine onset)
  double white_snr_db = 0.0;    // victim over independent white noise per mic
  bool rotor = false;
  Eigen::Vector3d rotor_direction = DirectionFromAngles(-2.0, 0.1);
  double rotor_db = 6.0;        // rotor power over victim power, at mic 0
  // The rotors speed up by this fraction between the noise stretch and the window (a
  // throttle change, 1.6 to 1.7 s): the blade-passing harmonics move, the broadband part stays.
  double rotor_speed_change = 0.0;
  uint64_t seed = 1;
};

// The scene's kPeriod samples of every mic, written into a RingBuffer in 10 ms chunks as
// an audio callback would.
void Record(const ArrayConfig& array, const Scene& scene, RingBuffer& ring) {
  Rng rng(scene.seed);
  const auto victim = PlaneWave(array, scene.victim, VictimSpectrum(rng));
  const auto delays = test::PlaneWaveDelays(array, scene.victim);
  std::vector<std::vector<float>> mics(array.num_mics(), std::vector<float>(kPeriod, 0.0f));
  const double onset = scene.onset_s * kRate, ramp = 0.01 * kRate;
  for (int m = 0; m < array.num_mics(); ++m)
    for (int i = 0; i < kPeriod; ++i) {
      // The onset travels with the wave: mic m hears it delays[m] samples later.
      const double t = i - delays[m] - onset;
      const double gate = t <= 0 ? 0.0 : t >= ramp ? 1.0 : 0.5 - 0.5 * std::cos(M_PI * t / ramp);
      mics[m][i] = static_cast<float>(gate) * victim[m][i];
    }
  if (scene.rotor) {
    Rng before_rng = rng, after_rng = rng;  // the same broadband noise and tone phases
    const auto rotor = PlaneWave(array, scene.rotor_direction, RotorSpectrum(before_rng));
    const float gain = static_cast<float>(std::pow(10.0, scene.rotor_db / 20.0));
    if (scene.rotor_speed_change == 0.0) {
      for (int m = 0; m < array.num_mics(); ++m)
        for (int i = 0; i < kPeriod; ++i) mics[m][i] += gain * rotor[m][i];
    } else {
      const auto faster =
          PlaneWave(array, scene.rotor_direction, RotorSpectrum(after_rng, 190.0 * (1.0 + scene.rotor_speed_change)));
      std::vector<float> fade(kPeriod);  // 0 before 1.6 s, 1 after 1.7 s
      for (int i = 0; i < kPeriod; ++i) fade[i] = static_cast<float>(std::clamp((i / double(kRate) - 1.6) / 0.1, 0.0, 1.0));
      for (int m = 0; m < array.num_mics(); ++m)
        for (int i = 0; i < kPeriod; ++i) mics[m][i] += gain * (rotor[m][i] + fade[i] * (faster[m][i] - rotor[m][i]));
    }
    rng = before_rng;
  }
  if (std::isfinite(scene.white_snr_db)) {
    // Box-Muller keeping both values of each pair (Rng::Normal keeps one): half the
    // logarithms and square roots, in what is a large part of a scene's cost.
    const double sd = std::pow(10.0, -scene.white_snr_db / 20.0);
    for (auto& c : mics)
      for (int i = 0; i < kPeriod; i += 2) {
        const double r = sd * std::sqrt(-2.0 * std::log(std::max(rng.Uniform(), 1e-300))), a = 2.0 * M_PI * rng.Uniform();
        c[i] += static_cast<float>(r * std::cos(a));
        c[i + 1] += static_cast<float>(r * std::sin(a));
      }
  }
  std::vector<const float*> channels(mics.size());
  for (int i = 0; i < kPeriod; i += 480) {
    for (size_t m = 0; m < mics.size(); ++m) channels[m] = mics[m].data() + i;
    ring.WritePlanar(channels, std::min(480, kPeriod - i));
  }
}

// The trigger the scenes use: 0.4 s after the onset, so the window [2.1, 2.6) s holds the
// victim throughout and the noise stretch [0.4, 1.4) s precedes it by 0.4 s.
constexpr int64_t kTrigger = 2 * kRate + 2 * kRate / 5;

// The scenes are 2.73 s long: their Responder looks at a 0.5 s window, [t_trig - 0.3,
// t_trig + 0.2) s, and takes the noise from the 1 s stretch ending 0.7 s before it
// (before-window), where the defaults look at the 1 s clip before t_trig and learn the
// noise from background the Sentinel cleared (DefaultWindowIsTheTriggeringClip...).
ResponderOptions SceneOptions() {
  ResponderOptions o;
  o.retro_seconds = 0.3;
  o.post_seconds = 0.2;
  o.noise_source = "before-window";
  o.noise_seconds = 1.0;
  o.noise_gap_seconds = 0.7;
  return o;
}

Eigen::Vector3d RandomVictimDirection(Rng& rng) {
  // Below the UAV, 20 to 80 degrees under the array plane.
  return DirectionFromAngles(rng.Uniform(-M_PI, M_PI), -rng.Uniform(20, 80) * kDeg);
}

TEST(ResponderTest, PlaneWaveAtZeroDbSnrGivesTheDoaWithinTwoDegrees) {
  for (double height : {0.02, 0.0}) {  // circular7 (non-planar), and the flat ring (planar)
    const ArrayConfig array = test::Circular7(height);
    for (const char* weighting : {"phat", "noise-aware"}) {
      ResponderOptions options = SceneOptions();
      options.weighting = weighting;
      Responder responder(array, options);
      Rng rng(DeriveSeed(10, {static_cast<uint64_t>(height * 100)}));
      std::vector<double> errors;
      for (int trial = 0; trial < 12; ++trial) {
        Scene scene;
        scene.victim = RandomVictimDirection(rng);
        scene.seed = DeriveSeed(11, {static_cast<uint64_t>(trial)});
        RingBuffer ring(array.num_mics(), 3 * kRate);
        Record(array, scene, ring);
        const Observation obs = responder.Observe(ring, kTrigger, Pose{});
        EXPECT_EQ(obs.planar, height == 0.0);
        EXPECT_EQ(obs.weighting, weighting);
        EXPECT_TRUE(obs.usable) << "quality " << obs.quality;
        errors.push_back(AngleDeg(obs.body_direction, scene.victim));
        EXPECT_LT(errors.back(), 3.0) << "trial " << trial;
      }
      std::printf("%s array, %s, 0 dB white noise: median DoA error %.2f deg, max %.2f deg\n",
                  height > 0 ? "non-planar" : "planar", weighting, Median(errors),
                  *std::max_element(errors.begin(), errors.end()));
      EXPECT_LE(Median(errors), 2.0);
    }
  }
}

TEST(ResponderTest, ObservationDescribesItsWindowAndPeaks) {
  const ArrayConfig array = test::Circular7(0.02);
  Responder responder(array, SceneOptions());
  EXPECT_EQ(responder.window_samples(), 24000);
  EXPECT_EQ(responder.TriggerSample(2.4), kTrigger);
  const ResponderWindow w = responder.Window(kTrigger);
  EXPECT_EQ(w.begin_sample, kTrigger - 14400);
  EXPECT_EQ(w.end_sample, kTrigger + 9600);
  EXPECT_DOUBLE_EQ(w.centre_s, 2.35);
  EXPECT_EQ(responder.history_samples(), 24000 + 33600 + 48000);
  Scene scene;
  scene.white_snr_db = 10;
  RingBuffer ring(7, 3 * kRate);
  Record(array, scene, ring);
  const Observation obs = responder.Observe(ring, kTrigger, Pose{});
  EXPECT_DOUBLE_EQ(obs.t_trigger_s, 2.4);
  EXPECT_DOUBLE_EQ(obs.t_window_start_s, 2.1);
  EXPECT_DOUBLE_EQ(obs.t_window_end_s, 2.6);
  EXPECT_DOUBLE_EQ(obs.t_window_centre_s, 2.35);
  ASSERT_EQ(obs.peaks.size(), 7u);
  const auto delays = test::PlaneWaveDelays(array, scene.victim);
  for (int m = 1; m < 7; ++m) EXPECT_NEAR(obs.peaks[m].lag_samples, delays[m] - delays[0], 0.2) << "mic " << m;
  EXPECT_NEAR(obs.azimuth, 0.5, 1.5 * kDeg);
  EXPECT_NEAR(obs.elevation, -0.9, 1.5 * kDeg);
  EXPECT_GT(obs.quality, 0.5);
  EXPECT_LE(obs.quality, 1.0);
  EXPECT_LT(obs.residual, 0.01);
  EXPECT_TRUE(obs.note.empty()) << obs.note;
  const Ray ray = ToRay(obs);
  EXPECT_EQ(ray.weight, obs.quality);
  EXPECT_EQ(ray.direction, obs.world_direction);
}

TEST(ResponderTest, YawNinetyDegreesTurnsTheBodyDoaToTheWorldFrame) {
  // A victim ahead and below in the body frame; the UAV's nose points along world +y
  // (yaw +90 degrees), so the victim is along +y and below in the world.
  const ArrayConfig array = test::Circular7(0.02);
  Responder responder(array, SceneOptions());
  Scene scene;
  scene.victim = DirectionFromAngles(0.0, -50 * kDeg);
  scene.white_snr_db = 10;
  RingBuffer ring(7, 3 * kRate);
  Record(array, scene, ring);
  Pose pose;
  pose.position = {3, 4, 20};
  pose.yaw = 90 * kDeg;
  const Observation obs = responder.Observe(ring, kTrigger, pose);
  const Eigen::Vector3d want(0.0, std::cos(50 * kDeg), -std::sin(50 * kDeg));
  EXPECT_LT(AngleDeg(obs.world_direction, want), 1.5);
  EXPECT_LT((obs.world_direction - BodyToWorld(0, 0, 90 * kDeg) * obs.body_direction).norm(), 1e-12);
  EXPECT_NEAR(obs.world_azimuth, 90 * kDeg, 1.5 * kDeg);
  EXPECT_NEAR(obs.world_elevation, -50 * kDeg, 1.5 * kDeg);
  EXPECT_NEAR(obs.azimuth, 0.0, 1.5 * kDeg) << "the body frame is unchanged";
  EXPECT_EQ(obs.origin, pose.position);
  EXPECT_EQ(obs.pose.yaw, pose.yaw);
}

// A pose log of a UAV flying along world +x at 10 m/s, 15 m up, nose turned 20 degrees
// left of +x and pitched 5 degrees down (forward flight), rolling slightly.
PoseLog FlightLog(const test::TempDir& dir) {
  std::ostringstream csv;
  csv.precision(17);
  csv << PoseLog::kHeader << "\n";
  for (int i = 0; i <= 30; ++i) {
    const double t = 0.1 * i;
    csv << t << "," << -40.0 + 10.0 * t << "," << 5.0 << "," << 15.0 << "," << 0.02 * t << "," << 5 * kDeg << ","
        << 20 * kDeg << "\n";
  }
  test::WriteBytes(dir / "flight.csv", csv.str());
  return PoseLog::Load(dir / "flight.csv");
}

TEST(ResponderTest, VictimBelowAndAheadOfAMovingUavGivesTheWorldDirection) {
  const ArrayConfig array = test::Circular7(0.02);
  Responder responder(array, SceneOptions());
  test::TempDir dir;
  const PoseLog log = FlightLog(dir);
  const Eigen::Vector3d victim(0.0, 0.0, 0.0);
  // The UAV at the window centre (2.35 s): x = -16.5 m, so the victim is ahead and below.
  const Pose pose = log.At(responder.Window(kTrigger).centre_s);
  ASSERT_NEAR(pose.position.x(), -16.5, 1e-9);
  const Eigen::Vector3d world = (victim - pose.position).normalized();
  Scene scene;
  scene.victim = pose.BodyToWorld().transpose() * world;
  scene.white_snr_db = 0;
  ASSERT_LT(scene.victim.z(), 0) << "below in the body frame too";
  ASSERT_GT(scene.victim.x(), 0) << "and ahead";
  RingBuffer ring(7, 3 * kRate);
  Record(array, scene, ring);
  const Observation obs = responder.Observe(ring, kTrigger, log);
  EXPECT_LT(AngleDeg(obs.world_direction, world), 2.0);
  EXPECT_LT((obs.origin - pose.position).norm(), 1e-12);
  EXPECT_NEAR(obs.pose.pitch, 5 * kDeg, 1e-12);
  // The ray passes within a few decimetres of the victim (21 m away).
  const Eigen::Vector3d offset = victim - obs.origin;
  const double miss = (offset - obs.world_direction * obs.world_direction.dot(offset)).norm();
  std::printf("moving UAV: world DoA error %.2f deg, the ray misses the victim by %.2f m at %.1f m\n",
              AngleDeg(obs.world_direction, world), miss, offset.norm());
  EXPECT_LT(miss, 0.8);
}

TEST(ResponderTest, RaysOfSeveralObservationsMeetAtTheVictim) {
  // Five observations from 0.5 s to 2.5 s of the flight, each simulated (as its own
  // recording) with the direction the victim has from the UAV then.
  const ArrayConfig array = test::Circular7(0.02);
  Responder responder(array, SceneOptions());
  test::TempDir dir;
  const PoseLog log = FlightLog(dir);
  const Eigen::Vector3d victim(-10.0, -6.0, 0.0);
  std::vector<Ray> rays;
  for (int k = 0; k < 5; ++k) {
    const Pose pose = log.At(0.5 + 0.5 * k);
    Scene scene;
    scene.victim = pose.BodyToWorld().transpose() * (victim - pose.position).normalized();
    scene.white_snr_db = 0;
    scene.seed = 100 + k;
    RingBuffer ring(7, 3 * kRate);
    Record(array, scene, ring);
    rays.push_back(ToRay(responder.Observe(ring, kTrigger, pose)));
  }
  const LocalizationResult r = IntersectRays(rays);
  ASSERT_TRUE(r.ok) << r.reason;
  std::printf("5 observations from 0.5..2.5 s of the flight: victim located %.2f m off\n", (r.position - victim).norm());
  EXPECT_LT((r.position - victim).norm(), 1.5);
}

// The weightings compared, all on the same recordings.
struct Weighting {
  const char* name;
  const char* weighting;
  const char* snr_weight;
};
constexpr Weighting kWeightings[4] = {{"phat", "phat", "none"},
                                      {"noise-aware", "noise-aware", "none"},
                                      {"noise-aware + wiener", "noise-aware", "wiener"},
                                      {"noise-aware + ml", "noise-aware", "ml"}};

// DoA errors (degrees) of each weighting, errors[weighting][trial]: a victim at
// white_snr_db over white noise, and a rotor 6 dB above the victim from around the array
// plane that runs 3% faster in the window than in the noise stretch.
std::vector<std::vector<double>> WeightingErrors(const ArrayConfig& array, double white_snr_db, int trials, uint64_t seed) {
  std::vector<std::unique_ptr<Responder>> responders;
  for (const auto& w : kWeightings) {
    ResponderOptions options = SceneOptions();
    options.weighting = w.weighting;
    options.snr_weight = w.snr_weight;
    responders.push_back(std::make_unique<Responder>(array, options));
  }
  Rng rng(seed);
  std::vector<std::vector<double>> errors(responders.size());
  for (int trial = 0; trial < trials; ++trial) {
    Scene scene;
    scene.victim = RandomVictimDirection(rng);
    scene.rotor = true;
    // The rotors sit at the arm ends, around the array plane and a little above it.
    scene.rotor_direction = DirectionFromAngles(rng.Uniform(-M_PI, M_PI), rng.Uniform(0, 15) * kDeg);
    scene.rotor_speed_change = 0.03;
    scene.white_snr_db = white_snr_db;
    scene.seed = DeriveSeed(seed, {static_cast<uint64_t>(trial)});
    RingBuffer ring(array.num_mics(), 3 * kRate);
    Record(array, scene, ring);
    for (size_t i = 0; i < responders.size(); ++i) {
      const Observation obs = responders[i]->Observe(ring, kTrigger, Pose{});
      EXPECT_EQ(obs.weighting, kWeightings[i].weighting);
      errors[i].push_back(AngleDeg(obs.body_direction, scene.victim));
    }
  }
  return errors;
}

// The weightings' DoA errors on one seed set: `trials` directions per SNR of
// {+10, 0, -5, -10} dB on each array, all four weightings on the same recordings.
enum { kPhat, kNoiseAware, kWiener, kMl };
constexpr double kSnrs[4] = {10, 0, -5, -10};
enum Arrays { kNonPlanar, kPlanar, kBoth };
struct WeightingRun {
  std::vector<double> errors[2][4][4];  // [array: non-planar, planar][SNR][weighting][trial]

  // Weighting w's errors on `arrays` at SNRs at or below max_snr_db.
  std::vector<double> Pool(int w, Arrays arrays, double max_snr_db) const {
    std::vector<double> v;
    for (int a = 0; a < 2; ++a)
      for (int i = 0; i < 4; ++i)
        if ((arrays == kBoth || arrays == a) && kSnrs[i] <= max_snr_db) v.insert(v.end(), errors[a][i][w].begin(), errors[a][i][w].end());
    return v;
  }
  // Median of noise-aware's errors over weighting w's (< 1: noise-aware does better).
  double Ratio(int w, Arrays arrays, double max_snr_db) const {
    return Median(Pool(kNoiseAware, arrays, max_snr_db)) / Median(Pool(w, arrays, max_snr_db));
  }
  // Paired, recording by recording: the fraction in which noise-aware's error is not below w's.
  double Losses(int w, Arrays arrays, double max_snr_db) const {
    const auto na = Pool(kNoiseAware, arrays, max_snr_db), other = Pool(w, arrays, max_snr_db);
    int losses = 0;
    for (size_t t = 0; t < na.size(); ++t) losses += na[t] >= other[t];
    return static_cast<double>(losses) / na.size();
  }
};

WeightingRun MeasureWeightings(int seed_set, int trials = 20) {
  WeightingRun r;
  for (int a = 0; a < 2; ++a) {
    const ArrayConfig array = test::Circular7(a == kNonPlanar ? 0.02 : 0.0);
    for (int i = 0; i < 4; ++i) {
      const uint64_t seed = seed_set == 0 ? DeriveSeed(20, {static_cast<uint64_t>(i)})
                                          : DeriveSeed(20, {static_cast<uint64_t>(i), static_cast<uint64_t>(seed_set)});
      const auto errors = WeightingErrors(array, kSnrs[i], trials, seed);
      for (int w = 0; w < 4; ++w) r.errors[a][i][w] = errors[w];
    }
  }
  return r;
}

// table[array][column][weighting]: the SNRs, then the four pooled.
using WeightingTable = std::array<std::array<std::array<double, 4>, 5>, 2>;
WeightingTable Medians(const WeightingRun& r) {
  WeightingTable t;
  for (int a = 0; a < 2; ++a)
    for (int w = 0; w < 4; ++w) {
      for (int i = 0; i < 4; ++i) t[a][i][w] = Median(r.errors[a][i][w]);
      t[a][4][w] = Median(r.Pool(w, static_cast<Arrays>(a), kInf));
    }
  return t;
}

void PrintWeightingTable(const WeightingTable& t, const char* what) {
  for (int a = 0; a < 2; ++a) {
    std::printf("%s array, rotor +6 dB (3%% faster in the window), %s DoA error (deg)\n",
                a == kNonPlanar ? "non-planar" : "planar", what);
    std::printf("  %-22s", "victim / white noise:");
    for (double snr : kSnrs) std::printf(" %+5.0f dB", snr);
    std::printf("   pooled\n");
    for (int w = 0; w < 4; ++w) {
      std::printf("  %-22s", kWeightings[w].name);
      for (int i = 0; i < 5; ++i) std::printf(" %8.2f", t[a][i][w]);
      std::printf("\n");
    }
  }
}

// A statistic of one seed set that the test bounds from above. The bounds come from the
// spread over 20 seed sets (DISABLED_WeightingsOverSeedSets below; mean, standard
// deviation and range of the statistic over the sets in each comment): every set passed,
// and each bound is at least 3 standard deviations above the mean, yet below "no better"
// (a ratio of 1, a paired fraction of 0.5; noise-aware without its subtraction is plain
// PHAT and gives 1 on both against phat). Not tested, because the seed sets disagree at
// this size: -10 dB alone against phat (median ratio 0.70 +- 0.16, 0.50 to 1.10) or
// + wiener (0.82 +- 0.17, 0.55 to 1.19; 0.80 on the 800 directions of all sets together).
struct WeightingClaim {
  const char* name;
  std::function<double(const WeightingRun&)> value;
  double bound;
};
const std::vector<WeightingClaim>& WeightingClaims() {
  static const std::vector<WeightingClaim> claims = {
      // 0.662 +- 0.076, 0.560 to 0.859
      {"all SNRs, non-planar: median NA / phat", [](const WeightingRun& r) { return r.Ratio(kPhat, kNonPlanar, kInf); }, 0.9},
      // 0.626 +- 0.065, 0.488 to 0.765
      {"all SNRs, planar: median NA / phat", [](const WeightingRun& r) { return r.Ratio(kPhat, kPlanar, kInf); }, 0.85},
      // 0.607 +- 0.085, 0.488 to 0.829
      {"-5/-10 dB, non-planar: median NA / phat", [](const WeightingRun& r) { return r.Ratio(kPhat, kNonPlanar, -5); }, 0.9},
      // 0.604 +- 0.086, 0.505 to 0.858
      {"-5/-10 dB, planar: median NA / phat", [](const WeightingRun& r) { return r.Ratio(kPhat, kPlanar, -5); }, 0.9},
      // 0.266 +- 0.051, 0.200 to 0.425: noise-aware is the better on about 3 recordings in 4
      {"-5/-10 dB, both: NA not better than phat", [](const WeightingRun& r) { return r.Losses(kPhat, kBoth, -5); }, 0.45},
      // 0.602 +- 0.096, 0.473 to 0.826
      {"-5/-10 dB, both: median NA / ml", [](const WeightingRun& r) { return r.Ratio(kMl, kBoth, -5); }, 0.9},
      // 0.200 +- 0.090, 0.100 to 0.425
      {"-10 dB, both: NA not better than ml", [](const WeightingRun& r) { return r.Losses(kMl, kBoth, -10); }, 0.5},
  };
  return claims;
}

TEST(ResponderTest, NoiseAwareWeightingAgainstPhat) {
  const WeightingRun run = MeasureWeightings(0);
  PrintWeightingTable(Medians(run), "median over 20 directions per column,");
  for (const auto& c : WeightingClaims()) {
    const double v = c.value(run);
    std::printf("  %-46s %.3f (bound %.2f)\n", c.name, v, c.bound);
    EXPECT_LT(v, c.bound) << c.name;
  }
}

double Mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x / v.size();
  return m;
}
double StandardDeviation(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m) / std::max<size_t>(1, v.size() - 1);
  return std::sqrt(s);
}

// How the numbers in runtime/responder.h's table and the bounds above were measured: the
// same comparison on independent seed sets (set 0 is the test's), ~10 s per set; run with
//   SKYEAR_RESPONDER_SETS=20 bin/responder_test --gtest_also_run_disabled_tests \
//     --gtest_filter='*WeightingsOverSeedSets*'
TEST(ResponderTest, DISABLED_WeightingsOverSeedSets) {
  const int sets = std::getenv("SKYEAR_RESPONDER_SETS") ? std::atoi(std::getenv("SKYEAR_RESPONDER_SETS")) : 20;
  std::vector<WeightingClaim> claims = WeightingClaims();
  // And the statistics left untested (see above), for the record.
  claims.push_back({"-10 dB, both: median NA / phat", [](const WeightingRun& r) { return r.Ratio(kPhat, kBoth, -10); }, 0});
  claims.push_back({"-10 dB, both: median NA / wiener", [](const WeightingRun& r) { return r.Ratio(kWiener, kBoth, -10); }, 0});
  claims.push_back({"-10 dB, both: median NA / ml", [](const WeightingRun& r) { return r.Ratio(kMl, kBoth, -10); }, 0});
  claims.push_back({"-10 dB, both: NA not better than wiener", [](const WeightingRun& r) { return r.Losses(kWiener, kBoth, -10); }, 0});
  std::vector<WeightingTable> tables;
  std::vector<std::vector<double>> values(claims.size());
  WeightingRun all;  // every set's errors together
  for (int s = 0; s < sets; ++s) {
    const WeightingRun run = MeasureWeightings(s);
    tables.push_back(Medians(run));
    std::printf("set %2d:", s);
    for (size_t k = 0; k < claims.size(); ++k) values[k].push_back(claims[k].value(run)), std::printf(" %.3f", values[k].back());
    std::printf("\n");
    std::fflush(stdout);
    for (int a = 0; a < 2; ++a)
      for (int i = 0; i < 4; ++i)
        for (int w = 0; w < 4; ++w) all.errors[a][i][w].insert(all.errors[a][i][w].end(), run.errors[a][i][w].begin(), run.errors[a][i][w].end());
  }
  WeightingTable mean, sd;
  for (int a = 0; a < 2; ++a)
    for (int i = 0; i < 5; ++i)
      for (int w = 0; w < 4; ++w) {
        std::vector<double> v;
        for (const auto& t : tables) v.push_back(t[a][i][w]);
        mean[a][i][w] = Mean(v), sd[a][i][w] = StandardDeviation(v);
      }
  char what[128];
  std::snprintf(what, sizeof what, "mean over %d seed sets of the median over 20 directions,", sets);
  PrintWeightingTable(mean, what);
  std::snprintf(what, sizeof what, "standard deviation over %d seed sets of that median,", sets);
  PrintWeightingTable(sd, what);
  std::snprintf(what, sizeof what, "median over all %d x 20 directions per column,", sets);
  PrintWeightingTable(Medians(all), what);
  for (size_t k = 0; k < claims.size(); ++k) {
    const auto& v = values[k];
    std::printf("  %-46s mean %.3f sd %.3f min %.3f max %.3f; all sets pooled %.3f\n", claims[k].name, Mean(v),
                StandardDeviation(v), *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end()),
                claims[k].value(all));
  }
}

TEST(ResponderTest, WindowWithoutAVictimIsUnusable) {
  // Only the rotor and white noise. PHAT finds the rotor, a consistent plane wave, and
  // cannot tell it from a victim; with its cross-spectrum subtracted nothing consistent
  // is left, and the observation is marked unusable.
  const ArrayConfig array = test::Circular7(0.02);
  ResponderOptions phat_options = SceneOptions();
  phat_options.weighting = "phat";
  Responder phat(array, phat_options), noise_aware(array, SceneOptions());
  int phat_usable = 0, noise_aware_usable = 0;
  double phat_quality = 0, noise_aware_quality = 0;
  for (int trial = 0; trial < 6; ++trial) {
    Scene scene;
    scene.onset_s = 10.0;  // after the recording: no victim
    scene.rotor = true;
    scene.rotor_direction = DirectionFromAngles(trial, 0.1);
    scene.seed = 300 + trial;
    RingBuffer ring(7, 3 * kRate);
    Record(array, scene, ring);
    const Observation a = phat.Observe(ring, kTrigger, Pose{}), b = noise_aware.Observe(ring, kTrigger, Pose{});
    phat_usable += a.usable;
    noise_aware_usable += b.usable;
    phat_quality += a.quality / 6;
    noise_aware_quality += b.quality / 6;
    EXPECT_EQ(ToRay(b).weight, b.usable ? b.quality : 0.0);
  }
  std::printf("no victim, rotor +6 dB over white noise: mean quality %.3f phat, %.3f noise-aware; usable %d/6, %d/6\n",
              phat_quality, noise_aware_quality, phat_usable, noise_aware_usable);
  EXPECT_EQ(noise_aware_usable, 0);
  EXPECT_LT(noise_aware_quality, 0.5 * phat_quality);
}

TEST(ResponderTest, RingBufferWithOtherChannelCountIsRefusedNamingBoth) {
  const ArrayConfig array = test::Circular7(0.02);
  Responder responder(array, SceneOptions());
  RingBuffer ring(6, 3 * kRate);
  ExpectThrowNaming<InputError>([&] { responder.Observe(ring, kTrigger, Pose{}); }, {"6 channels", "7 mics", "circular7"});
}

TEST(ResponderTest, WindowNotYetRecordedOrOverwrittenIsUnavailable) {
  const ArrayConfig array = test::Circular7(0.02);
  Responder responder(array, SceneOptions());
  RingBuffer ring(7, 3 * kRate);
  std::vector<float> frames(7 * (kTrigger + 9599), 0.01f);
  ring.WriteInterleaved(frames.data(), kTrigger + 9599);  // one sample short of the window's end
  EXPECT_FALSE(responder.Ready(ring, kTrigger));
  EXPECT_EQ(responder.WindowEnd(kTrigger), kTrigger + 9600);
  ExpectThrowNaming<WindowUnavailable>([&] { responder.Observe(ring, kTrigger, Pose{}); },
                                       {"responder", "window [2.100, 2.600) s", "trigger at 2.400 s", "in the future"});
  ring.WriteInterleaved(frames.data(), 1);
  EXPECT_TRUE(responder.Ready(ring, kTrigger));
  EXPECT_NO_THROW(responder.Observe(ring, kTrigger, Pose{}));

  // A buffer holding the window but not the noise stretch before it.
  RingBuffer short_ring(7, kRate);
  short_ring.WriteInterleaved(frames.data(), kTrigger + 9600);
  ExpectThrowNaming<WindowUnavailable>([&] { responder.Observe(short_ring, kTrigger, Pose{}); },
                                       {"noise stretch", "history_samples", "before the oldest sample"});
  // Or not even the window any more.
  ExpectThrowNaming<WindowUnavailable>([&] { responder.Observe(short_ring, kRate, Pose{}); },
                                       {"responder: the window", "before the oldest sample"});
}

TEST(ResponderTest, TriggerTooEarlyForANoiseStretchFallsBackToPhat) {
  const ArrayConfig array = test::Circular7(0.02);
  Responder responder(array, SceneOptions());
  Scene scene;
  scene.white_snr_db = 10;
  scene.onset_s = 0.0;
  RingBuffer ring(7, 3 * kRate);
  Record(array, scene, ring);
  const Observation obs = responder.Observe(ring, kRate / 2, Pose{});  // window [0.2, 0.7) s
  EXPECT_EQ(obs.weighting, "phat");
  EXPECT_NE(obs.note.find("before the stream"), std::string::npos) << obs.note;
  EXPECT_LT(AngleDeg(obs.body_direction, scene.victim), 1.5);
}

TEST(ResponderTest, DefaultWindowIsTheEndOfTheTriggeringClipAndNoiseComesFromBackground) {
  const ArrayConfig array = test::Circular7(0.02);
  Responder responder(array);
  EXPECT_EQ(responder.window_samples(), kRate / 2) << "the last 0.5 s of the triggering clip";
  const ResponderWindow w = responder.Window(kTrigger);
  EXPECT_EQ(w.begin_sample, kTrigger - kRate / 2);
  EXPECT_EQ(w.end_sample, kTrigger) << "no post window: the Responder runs at the trigger";
  EXPECT_EQ(responder.history_samples(), kRate / 2) << "the background needs no stretch before the window";
  // No background noted yet: plain PHAT, and it says why.
  Scene scene;
  scene.white_snr_db = 10;
  RingBuffer ring(7, 3 * kRate);
  Record(array, scene, ring);
  const Observation obs = responder.Observe(ring, kTrigger, Pose{});
  EXPECT_EQ(obs.weighting, "phat");
  EXPECT_NE(obs.note.find("no background"), std::string::npos) << obs.note;
  EXPECT_LT(AngleDeg(obs.body_direction, scene.victim), 1.5);
}

TEST(ResponderTest, NoteBackgroundJoinsClearedStretchesIntoWholeBlocks) {
  const ArrayConfig array = test::Circular7(0.02);
  ResponderOptions options = SceneOptions();
  options.noise_source = "background";
  Responder responder(array, options);  // blocks of the 0.5 s window
  RingBuffer ring(7, 3 * kRate);
  Scene scene;
  scene.onset_s = 10.0;
  scene.rotor = true;
  Record(array, scene, ring);
  const int64_t k = kRate / 100;  // 10 ms
  responder.NoteBackground(ring, 0, 30 * k);
  EXPECT_EQ(responder.background_seconds(), 0.0) << "0.3 s is less than a block";
  responder.NoteBackground(ring, 25 * k, 60 * k);
  EXPECT_EQ(responder.background_seconds(), 0.5) << "joined: [0, 0.6) s holds one block";
  responder.NoteBackground(ring, 60 * k, 110 * k);
  EXPECT_EQ(responder.background_seconds(), 1.0) << "adjacent: [0.5, 1.0) s is the next block";
  responder.NoteBackground(ring, 150 * k, 190 * k);
  EXPECT_EQ(responder.background_seconds(), 1.0) << "a new stretch after a gap, shorter than a block";
  responder.NoteBackground(ring, 190 * k, 200 * k);
  EXPECT_EQ(responder.background_seconds(), 1.5) << "never a block across the gap [1.1, 1.5) s";
  responder.ResetBackground();
  EXPECT_EQ(responder.background_seconds(), 0.0);
  const Observation obs = responder.Observe(ring, kTrigger, Pose{});
  EXPECT_EQ(obs.weighting, "phat") << "forgotten";
  RingBuffer six(6, kRate);
  ExpectThrowNaming<InputError>([&] { responder.NoteBackground(six, 0, kRate / 2); }, {"6 channels", "7 mics"});
  // Other sources and weightings ignore background.
  Responder before(array, SceneOptions());
  before.NoteBackground(ring, 0, kRate);
  EXPECT_EQ(before.background_seconds(), 0.0);
}

// The flyover's case: the victim has been calling for 2.1 s when the Sentinel fires, so
// the stretch before the window holds the victim too, and subtracting it removes the
// victim's own delay. The background learnt from 2.7 s the Sentinel cleared earlier (the
// same rotor +6 dB over the victim, white noise at 0 dB) does not. Median DoA errors
// (degrees) over `trials` directions of one seed set (set 0 is the test's): background,
// stretch before the window, phat; and the fraction of recordings in which background's
// error is not below phat's.
std::array<double, 4> EarlyCallerErrors(int seed_set, int trials) {
  const ArrayConfig array = test::Circular7(0.02);
  ResponderOptions background_options = SceneOptions();
  background_options.noise_source = "background";
  ResponderOptions phat_options = SceneOptions();
  phat_options.weighting = "phat";
  Responder background(array, background_options), before(array, SceneOptions()), phat(array, phat_options);
  Rng rng(seed_set == 0 ? 40 : DeriveSeed(40, {static_cast<uint64_t>(seed_set)}));
  std::vector<double> errors[3];
  for (int trial = 0; trial < trials; ++trial) {
    Scene scene;
    scene.victim = RandomVictimDirection(rng);
    scene.rotor = true;
    scene.rotor_direction = DirectionFromAngles(rng.Uniform(-M_PI, M_PI), rng.Uniform(0, 15) * kDeg);
    scene.seed = seed_set == 0 ? DeriveSeed(41, {static_cast<uint64_t>(trial)})
                               : DeriveSeed(41, {static_cast<uint64_t>(trial), static_cast<uint64_t>(seed_set)});
    // One period of rotor and white noise alone, then the same sources (periodic, so the
    // noise goes on seamlessly) with the victim from 0.3 s into the second period.
    RingBuffer ring(7, 2 * kPeriod);
    Scene quiet = scene;
    quiet.onset_s = 10.0;
    Record(array, quiet, ring);
    scene.onset_s = 0.3;
    Record(array, scene, ring);
    background.ResetBackground();
    background.NoteBackground(ring, 0, kPeriod);
    EXPECT_EQ(background.background_seconds(), 2.5);
    const int64_t trigger = kPeriod + kTrigger;  // the noise stretch before the window: [0.4, 1.4) s of the second period
    const Observation a = background.Observe(ring, trigger, Pose{}), b = before.Observe(ring, trigger, Pose{}),
                      c = phat.Observe(ring, trigger, Pose{});
    EXPECT_EQ(a.weighting, "noise-aware");
    errors[0].push_back(AngleDeg(a.body_direction, scene.victim));
    errors[1].push_back(AngleDeg(b.body_direction, scene.victim));
    errors[2].push_back(AngleDeg(c.body_direction, scene.victim));
  }
  int losses = 0;
  for (int t = 0; t < trials; ++t) losses += errors[0][t] >= errors[2][t];
  return {Median(errors[0]), Median(errors[1]), Median(errors[2]), static_cast<double>(losses) / trials};
}

TEST(ResponderTest, BackgroundNoiseBeatsTheStretchBeforeAVictimWhoCalledEarly) {
  const auto e = EarlyCallerErrors(0, 24);
  std::printf("victim calling 2.1 s before the trigger, rotor +6 dB, white noise 0 dB: median DoA error %.2f deg "
              "(background), %.2f (stretch before the window), %.2f (phat); background not better than phat on %.0f%%\n",
              e[0], e[1], e[2], 100 * e[3]);
  // Over 20 seed sets of 24 directions (DISABLED_EarlyCallerOverSeedSets): background
  // 0.56 to 1.19 deg; background / before 0.006 to 0.012; background / phat 0.65 +- 0.11,
  // 0.43 to 0.93; not better than phat on 0.22 +- 0.06 of the recordings, 0.13 to 0.38.
  EXPECT_LE(e[0], 2.0);
  EXPECT_LT(e[0], 0.5 * e[1]);
  EXPECT_LT(e[0], e[2]);
  EXPECT_LT(e[3], 0.5);
}

TEST(ResponderTest, DISABLED_EarlyCallerOverSeedSets) {
  const int sets = std::getenv("SKYEAR_RESPONDER_SETS") ? std::atoi(std::getenv("SKYEAR_RESPONDER_SETS")) : 20;
  const int trials = std::getenv("SKYEAR_RESPONDER_TRIALS") ? std::atoi(std::getenv("SKYEAR_RESPONDER_TRIALS")) : 24;
  for (int s = 0; s < sets; ++s) {
    const auto e = EarlyCallerErrors(s, trials);
    std::printf("set %2d: background %.3f before %.3f phat %.3f  background/phat %.3f background/before %.3f losses %.3f\n",
                s, e[0], e[1], e[2], e[0] / e[2], e[0] / e[1], e[3]);
    std::fflush(stdout);
  }
}

TEST(ResponderTest, GccPhatBinWeightsAndCrossOffsetsRemoveAnInterferer) {
  // Below 1 kHz a strong rumble with one delay, above it the source with another
  // (as gcc_phat_test's band-limit test): zero weights below 1 kHz must find the source.
  ArrayConfig array = test::Circular7(0.0);
  array.mics.resize(2);
  const int window = 24000;
  const double f = 1.0 / 48000.0;
  const auto rumble = test::DelayedSignals({0.0, -6.0}, window, kInf, 31, test::SourceSpectrum::kWhite, 0.0, 900 * f);
  const auto source = test::DelayedSignals({0.0, 3.6}, window, kInf, 32, test::SourceSpectrum::kWhite, 1100 * f, 0.5);
  std::vector<std::vector<float>> x = source;
  for (int m = 0; m < 2; ++m)
    for (int i = 0; i < window; ++i) x[m][i] += 30.0f * rumble[m][i];
  GccPhatOptions options;
  options.beta = 0.0;
  GccPhat gcc(array, window, options);
  std::vector<const float*> channels = {x[0].data(), x[1].data()};
  std::vector<TdoaEstimate> plain, uniform, high;
  gcc.Compute(channels, plain);
  std::vector<std::vector<float>> weights(2);
  weights[1].assign(gcc.num_bins(), 0.5f);
  gcc.Transform(channels);
  gcc.Correlate(uniform, &weights);
  EXPECT_NEAR(uniform[1].lag_samples, plain[1].lag_samples, 1e-9) << "a constant weight changes nothing";
  EXPECT_NEAR(uniform[1].peak, plain[1].peak, 1e-6);
  EXPECT_GT(std::abs(plain[1].lag_samples - 3.6), 2.0) << "premise: unweighted, the rumble wins";
  for (int k = 0; k < gcc.num_bins(); ++k) weights[1][k] = k * 48000.0 / gcc.fft_size() < 1000 ? 0.0f : 1.0f;
  gcc.Correlate(high, &weights);  // the spectra stay loaded
  EXPECT_NEAR(high[1].lag_samples, 3.6, 0.05);
  EXPECT_GT(high[1].peak, 0.9) << "the source alone, a pure delay, peaks near 1";
  // Subtracting the rumble's own cross-spectrum removes it too, without any weight.
  std::vector<std::vector<float>> rumble_only = rumble;
  for (auto& c : rumble_only)
    for (auto& v : c) v *= 30.0f;
  gcc.Transform({rumble_only[0].data(), rumble_only[1].data()});
  std::vector<std::vector<std::complex<float>>> offsets(2, std::vector<std::complex<float>>(gcc.num_bins()));
  for (int k = 0; k < gcc.num_bins(); ++k) offsets[1][k] = gcc.spectrum(1)[k] * std::conj(gcc.spectrum(0)[k]);
  std::vector<TdoaEstimate> cleaned;
  gcc.Transform(channels);
  gcc.Correlate(cleaned, nullptr, &offsets);
  EXPECT_NEAR(cleaned[1].lag_samples, 3.6, 0.05);
  offsets[1][700] = {std::nanf(""), 0.0f};
  ExpectThrowNaming<InputError>([&] { gcc.Correlate(cleaned, nullptr, &offsets); }, {"cross_offsets[1]", "finite"});
  weights[1][500] = -1.0f;
  ExpectThrowNaming<InputError>([&] { gcc.Correlate(high, &weights); }, {"bin_weights[1]", ">= 0"});
  weights[1].resize(10);
  ExpectThrowNaming<InputError>([&] { gcc.Correlate(high, &weights); }, {"bin_weights[1]", "num_bins"});
  weights.resize(1);
  ExpectThrowNaming<InputError>([&] { gcc.Correlate(high, &weights); }, {"bin_weights", "expected 2"});
  ExpectThrowNaming<ConfigError>([&] { gcc.Transform(channels, window + 1); }, {"length"});
}

TEST(ResponderTest, OptionsAreValidatedAndRoundTripThroughYaml) {
  ResponderOptions o;
  EXPECT_NO_THROW(o.Validate());
  EXPECT_EQ(o.gcc.f_lo, 300.0);
  EXPECT_EQ(o.gcc.f_hi, 4000.0);
  o.weighting = "scot";
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"responder.weighting", "phat|noise-aware", "scot"});
  o = {};
  o.retro_seconds = -1;
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"responder.retro_seconds"});
  o = {};
  o.retro_seconds = o.post_seconds = 0;
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"longer than 0 s"});
  o = {};
  o.noise_seconds = 0;
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"responder.noise_seconds"});
  o = {};
  o.noise_source = "future";
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"responder.noise_source", "background|before-window", "future"});
  o = {};
  o.noise_memory_seconds = -1;
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"responder.noise_memory_seconds"});
  o = {};
  o.noise_smoothing_hz = std::nan("");
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"responder.noise_smoothing_hz"});
  o = {};
  o.min_quality = 1.5;
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"responder.min_quality"});
  o = {};
  o.gcc.upsample = 0;
  ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"gcc_phat.upsample"});
  o = {};
  o.retro_seconds = 0.0002;
  o.post_seconds = 0.0;
  ExpectThrowNaming<ConfigError>([&] { Responder(test::Circular7(0.02), o); }, {"window_samples"});

  o = {};
  o.retro_seconds = 0.25;
  o.weighting = "phat";
  o.gcc.f_hi = 5000;
  o.weight_mics_by_peak = false;
  ResponderOptions back;
  ReadOptions(YAML::Load(OptionsToString(o)), "test", back);
  EXPECT_EQ(back.retro_seconds, 0.25);
  EXPECT_EQ(back.weighting, "phat");
  EXPECT_EQ(back.gcc.f_hi, 5000);
  EXPECT_EQ(back.gcc.f_lo, 300);
  EXPECT_FALSE(back.weight_mics_by_peak);
  EXPECT_THROW(ReadOptions(YAML::Load("{tau_retro: 1}"), "test", back), ConfigError);
}

}  // namespace
}  // namespace skyear
