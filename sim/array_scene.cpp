// Array scene simulator (see array_scene.h).
#include "sim/array_scene.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/options.h"
#include "core/parallel.h"
#include "core/rng.h"

namespace skyear {
namespace {

// Frames per unit of parallel work: large enough to amortise the hand-out, small enough
// that the scratch block of the constant-delay path stays in L1/L2.
constexpr int64_t kBlockFrames = 4096;

double BesselI0(double x) {
  double sum = 1.0, term = 1.0;
  for (int k = 1; k < 200; ++k) {
    const double r = x / (2.0 * k);
    term *= r * r;
    sum += term;
    if (term < 1e-17 * sum) break;
  }
  return sum;
}

// Weights for value at i0 + frac from x[i0 - H + 1 + j]: t = frac + H - 1 - j in (-H, H].
void KaiserSincTaps(double frac, int half_width, double beta, float* w) {
  const int taps = 2 * half_width;
  const double norm = 1.0 / BesselI0(beta);
  std::vector<double> d(taps);
  double sum = 0.0;
  for (int j = 0; j < taps; ++j) {
    const double t = frac + half_width - 1 - j;
    const double sinc = std::fabs(t) < 1e-12 ? 1.0 : std::sin(M_PI * t) / (M_PI * t);
    const double r = t / half_width;
    const double window = std::fabs(r) < 1.0 ? BesselI0(beta * std::sqrt(1.0 - r * r)) * norm : 0.0;
    d[j] = sinc * window;
    sum += d[j];
  }
  // Unit DC gain for every fraction, so a constant is reproduced exactly.
  for (int j = 0; j < taps; ++j) w[j] = static_cast<float>(d[j] / sum);
}

// taps is a multiple of 8 (validated): eight partial sums let the compiler vectorise
// without reassociation flags.
inline float Dot(const float* w, const float* x, int taps) {
  float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < taps; i += 8)
    for (int k = 0; k < 8; ++k) acc[k] += w[i + k] * x[i + k];
  return ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
}

void CheckOutput(const Trajectory* trajectory, const std::vector<int>& mics, const ArrayConfig& array,
                 const AudioBuffer* out, const char* who) {
  if (!out || out->channels != static_cast<int>(mics.size()))
    throw Error(std::string(who) + ": output has " + std::to_string(out ? out->channels : 0) + " channels for " +
                std::to_string(mics.size()) + " mics");
  for (int m : mics)
    if (m < 0 || m >= array.num_mics())
      throw Error(std::string(who) + ": mic " + std::to_string(m) + " not in the array (" +
                  std::to_string(array.num_mics()) + " mics)");
  if (trajectory && out->frames() != trajectory->total_samples())
    throw Error(std::string(who) + ": output has " + std::to_string(out->frames()) + " frames, the trajectory " +
                std::to_string(trajectory->total_samples()));
}

Vec3 MicBody(const ArrayConfig& array, int m) { return Vec3(array.mics[m][0], array.mics[m][1], array.mics[m][2]); }

// Adds gain x signal(t - delay) to output channel `channel`, delay in samples (constant,
// may be negative), via exact taps: out[n] += gain sum_j w[j] x[n + base - H + 1 + j].
void AddConstantDelay(const SourceSignal& signal, double delay_samples, double gain,
                      const FractionalDelayInterpolator& interpolator, int channel, AudioBuffer* out, int threads) {
  const int H = interpolator.options().half_width;
  const int taps = interpolator.taps();
  const double start = static_cast<double>(signal.origin) - delay_samples;  // source index of output sample 0
  const double base_floor = std::floor(start);
  const int64_t base = static_cast<int64_t>(base_floor);
  std::vector<float> w(taps);
  interpolator.ExactTaps(start - base_floor, w.data());
  for (auto& v : w) v = static_cast<float>(v * gain);
  const int64_t frames = out->frames();
  const int64_t n_src = static_cast<int64_t>(signal.samples.size());
  const float* x = signal.samples.data();
  const int C = out->channels;
  const int64_t blocks = (frames + kBlockFrames - 1) / kBlockFrames;
  ParallelFor(blocks, threads, [&](int64_t b) {
    const int64_t n0 = b * kBlockFrames;
    const int64_t len = std::min(kBlockFrames, frames - n0);
    std::vector<float> y(len, 0.0f);
    for (int j = 0; j < taps; ++j) {
      const int64_t first = n0 + base - H + 1 + j;  // source index feeding y[0] through tap j
      const float wj = w[j];
      if (first >= 0 && first + len <= n_src) {
        const float* xp = x + first;
        for (int64_t i = 0; i < len; ++i) y[i] += wj * xp[i];
      } else {
        for (int64_t i = 0; i < len; ++i) {
          const int64_t k = first + i;
          if (k >= 0 && k < n_src) y[i] += wj * x[k];
        }
      }
    }
    float* o = out->samples.data() + n0 * C + channel;
    for (int64_t i = 0; i < len; ++i) o[i * C] += y[i];
  });
}

}  // namespace

Eigen::Matrix3d BodyToWorldRotation(const Attitude& a) {
  return (Eigen::AngleAxisd(a.yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(a.pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(a.roll, Vec3::UnitX()))
      .toRotationMatrix();
}

Trajectory::Trajectory(int sample_rate, std::vector<TrajectorySegment> segments)
    : sample_rate_(sample_rate), segments_(std::move(segments)) {
  if (sample_rate_ <= 0) throw Error("Trajectory: sample rate must be positive");
  if (segments_.empty()) throw Error("Trajectory: no segments");
  int64_t expected = 0;
  for (size_t i = 0; i < segments_.size(); ++i) {
    const auto& s = segments_[i];
    if (s.begin_sample != expected || s.end_sample <= s.begin_sample)
      throw Error("Trajectory: segment " + std::to_string(i) + " covers [" + std::to_string(s.begin_sample) + ", " +
                  std::to_string(s.end_sample) + "), expected a non-empty span from " + std::to_string(expected));
    expected = s.end_sample;
  }
}

Trajectory Trajectory::Stationary(int sample_rate, int64_t samples, const Vec3& position, const Attitude& attitude) {
  return Trajectory(sample_rate, {TrajectorySegment{0, samples, position, position, attitude}});
}

Trajectory Trajectory::Straight(int sample_rate, int64_t samples, const Vec3& from, const Vec3& to,
                                const Attitude& attitude) {
  return Trajectory(sample_rate, {TrajectorySegment{0, samples, from, to, attitude}});
}

size_t Trajectory::SegmentAt(double sample) const {
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), sample,
                                   [](double s, const TrajectorySegment& seg) { return s < seg.end_sample; });
  return it == segments_.end() ? segments_.size() - 1 : static_cast<size_t>(it - segments_.begin());
}

Vec3 Trajectory::PositionAt(double sample) const {
  const TrajectorySegment& s = segments_[SegmentAt(sample)];
  const double a = std::clamp((sample - s.begin_sample) / static_cast<double>(s.end_sample - s.begin_sample), 0.0, 1.0);
  return s.from + a * (s.to - s.from);
}

ArrayPose Trajectory::At(double sample) const {
  ArrayPose p;
  p.t_s = sample / sample_rate_;
  p.position = PositionAt(sample);
  p.attitude = segments_[SegmentAt(sample)].attitude;
  return p;
}

double Trajectory::MaxDistanceTo(const Vec3& point) const {
  double d = 0.0;  // distance to a point is convex along a straight segment: ends suffice
  for (const auto& s : segments_) d = std::max({d, (s.from - point).norm(), (s.to - point).norm()});
  return d;
}

void InterpolationOptions::Validate() const {
  if (half_width < 4 || half_width > 64 || half_width % 4 != 0)
    throw ConfigError("interpolation.half_width: expected a multiple of 4 in [4, 64], got " + std::to_string(half_width));
  if (!(kaiser_beta >= 0 && kaiser_beta <= 40))
    throw ConfigError("interpolation.kaiser_beta: expected a value in [0, 40], got " + std::to_string(kaiser_beta));
  if (phases < 16 || phases > 65536)
    throw ConfigError("interpolation.phases: expected a value in [16, 65536], got " + std::to_string(phases));
}

std::string InterpolationOptions::Describe() const {
  char buf[200];
  std::snprintf(buf, sizeof buf, "Kaiser-windowed sinc, %d taps, beta %.3g, time-varying delays rounded to 1/%d sample",
                2 * half_width, kaiser_beta, phases);
  return buf;
}

FractionalDelayInterpolator::FractionalDelayInterpolator(const InterpolationOptions& options) : options_(options) {
  options_.Validate();
  const int taps = 2 * options_.half_width;
  table_.resize(static_cast<size_t>(options_.phases + 1) * taps);
  for (int p = 0; p <= options_.phases; ++p)
    KaiserSincTaps(static_cast<double>(p) / options_.phases, options_.half_width, options_.kaiser_beta,
                   table_.data() + static_cast<size_t>(p) * taps);
}

void FractionalDelayInterpolator::ExactTaps(double frac, float* w) const {
  KaiserSincTaps(frac, options_.half_width, options_.kaiser_beta, w);
}

float FractionalDelayInterpolator::At(const float* x, int64_t n, double pos) const {
  const int H = options_.half_width;
  const int taps = 2 * H;
  const double fl = std::floor(pos);
  const int64_t i0 = static_cast<int64_t>(fl);
  const int64_t first = i0 - H + 1;
  if (first >= n || i0 + H < 0) return 0.0f;
  const int p = static_cast<int>(std::lround((pos - fl) * options_.phases));
  const float* w = table_.data() + static_cast<size_t>(p) * taps;
  if (first >= 0 && first + taps <= n) return Dot(w, x + first, taps);
  float acc = 0.0f;
  for (int j = 0; j < taps; ++j) {
    const int64_t k = first + j;
    if (k >= 0 && k < n) acc += w[j] * x[k];
  }
  return acc;
}

std::vector<int> AllMics(const ArrayConfig& array) {
  std::vector<int> mics(array.num_mics());
  for (int m = 0; m < array.num_mics(); ++m) mics[m] = m;
  return mics;
}

void AddWorldPointSource(const Trajectory& trajectory, const ArrayConfig& array, const Vec3& source,
                         const PropagationOptions& law, const SourceSignal& signal,
                         const FractionalDelayInterpolator& interpolator, const std::vector<int>& mics,
                         AudioBuffer* out, int threads) {
  CheckOutput(&trajectory, mics, array, out, "AddWorldPointSource");
  const int C = out->channels;
  const auto& segments = trajectory.segments();
  // The mics' world offsets from the array origin, once per segment (attitude is constant).
  std::vector<Vec3> offsets(segments.size() * C);
  for (size_t s = 0; s < segments.size(); ++s) {
    const Eigen::Matrix3d R = BodyToWorldRotation(segments[s].attitude);
    for (int c = 0; c < C; ++c) offsets[s * C + c] = R * MicBody(array, mics[c]);
  }
  const double samples_per_metre = trajectory.sample_rate() / array.speed_of_sound;
  const int64_t frames = out->frames();
  const int64_t n_src = static_cast<int64_t>(signal.samples.size());
  const float* x = signal.samples.data();
  const double origin = static_cast<double>(signal.origin);
  const int64_t blocks = (frames + kBlockFrames - 1) / kBlockFrames;
  ParallelFor(blocks, threads, [&](int64_t b) {
    const int64_t n0 = b * kBlockFrames;
    const int64_t n1 = std::min(frames, n0 + kBlockFrames);
    size_t s = trajectory.SegmentAt(static_cast<double>(n0));
    // Hovers keep d constant for thousands of samples: skip the pow() then.
    std::vector<double> last_d(C, -1.0), last_gain(C, 0.0);
    for (int64_t n = n0; n < n1; ++n) {
      while (n >= segments[s].end_sample && s + 1 < segments.size()) ++s;
      const TrajectorySegment& seg = segments[s];
      const double a = static_cast<double>(n - seg.begin_sample) / static_cast<double>(seg.end_sample - seg.begin_sample);
      const Vec3 p = seg.from + a * (seg.to - seg.from);
      float* o = out->samples.data() + n * C;
      for (int c = 0; c < C; ++c) {
        const double d = (source - (p + offsets[s * C + c])).norm();
        if (d != last_d[c]) {
          last_d[c] = d;
          last_gain[c] = PropagationGain(law, d);
        }
        const double pos = origin + static_cast<double>(n) - d * samples_per_metre;
        o[c] += static_cast<float>(last_gain[c]) * interpolator.At(x, n_src, pos);
      }
    }
  });
}

void AddBodyPointSource(const ArrayConfig& array, const Vec3& source_body, const SourceSignal& signal,
                        const FractionalDelayInterpolator& interpolator, const std::vector<int>& mics,
                        AudioBuffer* out, int threads) {
  CheckOutput(nullptr, mics, array, out, "AddBodyPointSource");
  for (size_t c = 0; c < mics.size(); ++c) {
    const double d = (source_body - MicBody(array, mics[c])).norm();
    if (d < 1e-3) throw ConfigError("rotor at (" + std::to_string(source_body.x()) + ", " + std::to_string(source_body.y()) +
                                    ", " + std::to_string(source_body.z()) + ") m is within 1 mm of mic " +
                                    std::to_string(mics[c]));
    AddConstantDelay(signal, d / array.speed_of_sound * array.sample_rate, 1.0 / d, interpolator, static_cast<int>(c),
                     out, threads);
  }
}

void AddBodyPlaneWave(const ArrayConfig& array, const Vec3& from_body, const SourceSignal& signal,
                      const FractionalDelayInterpolator& interpolator, const std::vector<int>& mics,
                      AudioBuffer* out, int threads) {
  CheckOutput(nullptr, mics, array, out, "AddBodyPlaneWave");
  const Vec3 u = from_body.normalized();
  for (size_t c = 0; c < mics.size(); ++c) {
    const double advance_m = MicBody(array, mics[c]).dot(u);  // mics towards the source hear it earlier
    AddConstantDelay(signal, -advance_m / array.speed_of_sound * array.sample_rate, 1.0, interpolator,
                     static_cast<int>(c), out, threads);
  }
}

double RotorLevelAt1mDbSpl(const ArrayConfig& array, const std::vector<Vec3>& rotors_body,
                           double level_at_mic0_db_spl) {
  if (rotors_body.empty()) throw ConfigError("rotors.positions_m: expected at least one rotor");
  double sum = 0.0;
  for (const auto& r : rotors_body) sum += 1.0 / (r - MicBody(array, 0)).squaredNorm();
  return level_at_mic0_db_spl - 10.0 * std::log10(sum);
}

std::vector<Vec3> RandomDirections(uint64_t seed, int count) {
  Rng rng(seed);
  std::vector<Vec3> dirs;
  for (int i = 0; i < count; ++i) {
    // Uniform z and azimuth give a uniform density on the sphere (Archimedes).
    const double z = rng.Uniform(-1.0, 1.0);
    const double phi = rng.Uniform(0.0, 2.0 * M_PI);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    dirs.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return dirs;
}

}  // namespace skyear
