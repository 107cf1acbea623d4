// Array scene simulator: how sound sources reach the microphones of a moving array. The
// array's pose at every sample (a piecewise-straight trajectory), a band-limited
// fractional-delay interpolator, and renderers for the three kinds of source a flight has:
//   - a point source fixed in the world (the victim): exact, time-varying delay
//     |s - r_m(t)| / c for each mic, so Doppler appears, attenuated by the scenario's
//     propagation law (PropagationGain, the single-channel protocol's attenuation);
//   - point sources fixed in the body frame (rotors): constant delay and 1/d near field;
//   - far plane waves fixed in the body frame (the diffuse ambience).
// Every renderer adds into an interleaved buffer, so components can be rendered separately
// (victim-only, noise-only, mic 0 only) and summed. Synthetic waveforms can be rendered
// directly, which is how the physics is tested without a corpus.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "audio/array.h"
#include "audio/audio_file.h"
#include "audio/level.h"

namespace skyear {

using Vec3 = Eigen::Vector3d;

// Radians. Same convention as runtime/doa.h: R = Rz(yaw) Ry(pitch) Rx(roll), world = R body,
// body x forward, y left, z up; world z up.
struct Attitude {
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;
};

Eigen::Matrix3d BodyToWorldRotation(const Attitude& attitude);

// (Not `Pose`: runtime/pose_log.h's Pose is what reads poses.csv back.)
struct ArrayPose {
  double t_s = 0.0;
  Vec3 position = Vec3::Zero();
  Attitude attitude;
};

// Straight motion at constant speed from `from` (at begin_sample) towards `to` (reached at
// end_sample, where the next segment takes over) with a constant attitude. A hover has
// from == to.
struct TrajectorySegment {
  int64_t begin_sample = 0;
  int64_t end_sample = 0;
  Vec3 from = Vec3::Zero();
  Vec3 to = Vec3::Zero();
  Attitude attitude;
};

// The array's motion over a recording of total_samples() samples: contiguous segments from
// sample 0. Positions may jump between segments (the paper's separate hover recordings).
class Trajectory {
 public:
  // Throws Error if the segments are not contiguous from 0 or one is empty.
  Trajectory(int sample_rate, std::vector<TrajectorySegment> segments);

  static Trajectory Stationary(int sample_rate, int64_t samples, const Vec3& position, const Attitude& attitude = {});
  static Trajectory Straight(int sample_rate, int64_t samples, const Vec3& from, const Vec3& to,
                             const Attitude& attitude = {});

  int sample_rate() const { return sample_rate_; }
  int64_t total_samples() const { return segments_.back().end_sample; }
  double duration_s() const { return static_cast<double>(total_samples()) / sample_rate_; }
  const std::vector<TrajectorySegment>& segments() const { return segments_; }

  // Index of the segment holding (fractional) sample position `sample`; clamped to the ends.
  size_t SegmentAt(double sample) const;
  // Pose at a fractional sample position; held beyond the ends.
  ArrayPose At(double sample) const;
  Vec3 PositionAt(double sample) const;
  // Largest distance from `point` to the array origin over the whole trajectory.
  double MaxDistanceTo(const Vec3& point) const;

 private:
  int sample_rate_;
  std::vector<TrajectorySegment> segments_;
};

// Kaiser-windowed sinc interpolation, normalised to unit DC gain per phase. With half_width
// 16 and beta 10 the exact taps are off by under 1e-5 samples in delay and 1e-3 dB in gain
// up to 0.4 x the sample rate; the table used for time-varying delays rounds the fraction to
// the nearest 1/phases, i.e. by at most 1 / (2 phases) sample (tests/sim/array_scene_test.cpp).
struct InterpolationOptions {
  int half_width = 16;  // taps on each side; 2 x half_width taps in all
  double kaiser_beta = 10.0;
  int phases = 2048;

  template <class V>
  void Visit(V& v) {
    v("half_width", half_width);
    v("kaiser_beta", kaiser_beta);
    v("phases", phases);
  }
  void Validate() const;
  std::string Describe() const;
};

class FractionalDelayInterpolator {
 public:
  explicit FractionalDelayInterpolator(const InterpolationOptions& options = {});

  const InterpolationOptions& options() const { return options_; }
  int taps() const { return 2 * options_.half_width; }
  // Exact (not tabulated) weights for fraction `frac` in [0, 1): the value at position
  // i0 + frac is sum_j w[j] x[i0 - half_width + 1 + j].
  void ExactTaps(double frac, float* w) const;
  // The band-limited value of x[0, n) at fractional index `pos` (zero outside), with the
  // delay rounded to the nearest of `phases` tabulated fractions.
  float At(const float* x, int64_t n, double pos) const;

 private:
  InterpolationOptions options_;
  std::vector<float> table_;  // (phases + 1) rows of taps()
};

// A mono source waveform at the array rate: samples[i] is what the source emits (or, for a
// plane wave, the field at the body origin) at time (i - origin) / sample_rate. Zero outside.
struct SourceSignal {
  std::vector<float> samples;
  int64_t origin = 0;
};

// Output channel c of `out` receives mic mics[c]; out->channels == mics.size() and
// out->frames() == trajectory.total_samples(). Renderers add into `out`.
std::vector<int> AllMics(const ArrayConfig& array);

// World-fixed point source at `source`: mic m receives
//   PropagationGain(law, d_m(t)) x signal(t - d_m(t) / c),  d_m(t) = |source - r_m(t)|,
// the exact retarded time for a stationary source and a moving receiver, r_m(t) the mic's
// world position at reception time t. Work is split over `threads`; the result does not
// depend on their number.
void AddWorldPointSource(const Trajectory& trajectory, const ArrayConfig& array, const Vec3& source,
                         const PropagationOptions& law, const SourceSignal& signal,
                         const FractionalDelayInterpolator& interpolator, const std::vector<int>& mics,
                         AudioBuffer* out, int threads = 1);

// Body-fixed point source at `source_body` (metres, body frame), `signal` its pressure at
// 1 m: mic m receives signal(t - d_m / c) / d_m with the constant distance d_m to the mic.
void AddBodyPointSource(const ArrayConfig& array, const Vec3& source_body, const SourceSignal& signal,
                        const FractionalDelayInterpolator& interpolator, const std::vector<int>& mics,
                        AudioBuffer* out, int threads = 1);

// Far plane wave arriving from body-frame direction `from_body` (unit vector from the array
// towards where the wave comes from), `signal` the field at the body origin: mic m receives
// signal(t + r_m . from_body / c) with unit gain.
void AddBodyPlaneWave(const ArrayConfig& array, const Vec3& from_body, const SourceSignal& signal,
                      const FractionalDelayInterpolator& interpolator, const std::vector<int>& mics,
                      AudioBuffer* out, int threads = 1);

// Level (dB SPL at 1 m) each of the rotors must emit so that their uncorrelated sum at mic 0
// is `level_at_mic0_db_spl`: L - 10 log10(sum_k 1 / d_k0^2), d in metres.
double RotorLevelAt1mDbSpl(const ArrayConfig& array, const std::vector<Vec3>& rotors_body,
                           double level_at_mic0_db_spl);

// `count` directions uniform on the sphere (unit vectors), deterministic per seed.
std::vector<Vec3> RandomDirections(uint64_t seed, int count);

}  // namespace skyear
