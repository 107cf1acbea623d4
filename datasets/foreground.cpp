// Synthetic foreground sounds for denoising training targets (see foreground.h).
#include "datasets/foreground.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

constexpr double kTwoPi = 6.283185307179586;

void Require(const std::string& where, bool ok, const std::string& field, const std::string& expected, double got) {
  if (!ok) throw ConfigError(where + "." + field + ": expected " + expected + ", got " + std::to_string(got));
}

double LogUniform(Rng& rng, double lo, double hi) { return lo * std::pow(hi / lo, rng.Uniform()); }

// Raised-cosine attack and release (each at most a third of the event) times a slow
// amplitude modulation, so events start, swell and stop as sounds do.
std::vector<double> Envelope(Rng& rng, int64_t length, int sample_rate) {
  const int64_t ramp = std::max<int64_t>(
      1, std::min<int64_t>(length / 3, static_cast<int64_t>(rng.Uniform(0.01, 0.08) * sample_rate)));
  const double depth = rng.Uniform(0.0, 0.5), rate = rng.Uniform(2.0, 12.0), phase = rng.Uniform(0.0, kTwoPi);
  std::vector<double> env(static_cast<size_t>(length));
  for (int64_t i = 0; i < length; ++i) {
    double e = 1.0;
    if (i < ramp) e = 0.5 - 0.5 * std::cos(M_PI * (i + 0.5) / ramp);
    if (length - 1 - i < ramp) e = std::min(e, 0.5 - 0.5 * std::cos(M_PI * (length - i - 0.5) / ramp));
    env[static_cast<size_t>(i)] = e * (1.0 + depth * std::sin(kTwoPi * rate * i / sample_rate + phase));
  }
  return env;
}

// A voiced sound: fundamental gliding up to an octave either way, with vibrato; harmonics
// fall off as h^-tilt and stop below Nyquist. sin(h phi) by the Chebyshev recurrence.
void Harmonic(Rng& rng, const ForegroundOptions& o, int sr, std::vector<double>& out) {
  const double f0 = LogUniform(rng, o.f0_min_hz, o.f0_max_hz), glide = rng.Uniform(-1.0, 1.0);
  const double vib_depth = rng.Uniform(0.0, 0.03), vib_rate = rng.Uniform(3.0, 8.0);
  const double tilt = rng.Uniform(0.5, 2.0), limit = 0.45 * sr;
  constexpr int kMaxHarmonics = 40;
  double weight[kMaxHarmonics + 1];
  for (int h = 1; h <= kMaxHarmonics; ++h) weight[h] = std::pow(static_cast<double>(h), -tilt);
  const auto n = static_cast<int64_t>(out.size());
  double phase = rng.Uniform(0.0, kTwoPi);
  for (int64_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / sr;
    const double f = f0 * std::pow(2.0, glide * i / std::max<int64_t>(1, n - 1)) * (1.0 + vib_depth * std::sin(kTwoPi * vib_rate * t));
    phase += kTwoPi * f / sr;
    const double s1 = std::sin(phase), c1 = std::cos(phase);
    double prev = 0.0, cur = s1, sum = 0.0;
    for (int h = 1; h <= kMaxHarmonics && h * f < limit; ++h) {
      sum += cur * weight[h];
      const double next = 2.0 * c1 * cur - prev;
      prev = cur;
      cur = next;
    }
    out[static_cast<size_t>(i)] = sum;
  }
}

// White noise through a band-pass biquad (RBJ, 0 dB peak) at a random centre and Q.
void NoiseBurst(Rng& rng, const ForegroundOptions& o, int sr, std::vector<double>& out) {
  const double fc = LogUniform(rng, o.band_min_hz, o.band_max_hz), q = rng.Uniform(0.7, 6.0);
  const double w = kTwoPi * fc / sr, alpha = std::sin(w) / (2.0 * q), a0 = 1.0 + alpha;
  const double b0 = alpha / a0, b2 = -alpha / a0, a1 = -2.0 * std::cos(w) / a0, a2 = (1.0 - alpha) / a0;
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  for (auto& v : out) {
    const double x = rng.Normal();
    const double y = b0 * x + b2 * x2 - a1 * y1 - a2 * y2;
    x2 = x1;
    x1 = x;
    y2 = y1;
    y1 = y;
    v = y;
  }
}

// A pure tone sweeping exponentially between two frequencies of the band.
void Chirp(Rng& rng, const ForegroundOptions& o, int sr, std::vector<double>& out) {
  const double fa = LogUniform(rng, o.band_min_hz, o.band_max_hz), fb = LogUniform(rng, o.band_min_hz, o.band_max_hz);
  const auto n = static_cast<int64_t>(out.size());
  double phase = rng.Uniform(0.0, kTwoPi);
  for (int64_t i = 0; i < n; ++i) {
    phase += kTwoPi * fa * std::pow(fb / fa, static_cast<double>(i) / std::max<int64_t>(1, n - 1)) / sr;
    out[static_cast<size_t>(i)] = std::sin(phase);
  }
}

// Three formant resonances (two-pole, unit gain at 0 Hz, as in a cascade formant synthesiser)
// whose centres glide from one random vowel to another over the sound. The ranges span adult
// and child voices; each formant stays above the one below it.
void Formants(Rng& rng, int sr, std::vector<double>& x) {
  struct Range { double lo, hi; };
  constexpr Range kRanges[3] = {{250.0, 1000.0}, {700.0, 3000.0}, {1800.0, 3800.0}};
  double from[3], to[3], bandwidth[3];
  for (double* vowel : {from, to}) {
    double below = 0.0;
    for (int k = 0; k < 3; ++k) {
      vowel[k] = LogUniform(rng, std::max(kRanges[k].lo, below + 200.0), std::max(kRanges[k].hi, below + 400.0));
      below = vowel[k];
    }
  }
  for (double& b : bandwidth) b = rng.Uniform(60.0, 200.0);
  const auto n = static_cast<int64_t>(x.size());
  const double nyquist_guard = 0.45 * sr;
  for (int k = 0; k < 3; ++k) {
    const double c = -std::exp(-kTwoPi * bandwidth[k] / sr), r = std::exp(-M_PI * bandwidth[k] / sr);
    double y1 = 0.0, y2 = 0.0;
    for (int64_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / std::max<int64_t>(1, n - 1);
      const double f = std::min(nyquist_guard, from[k] * std::pow(to[k] / from[k], t));
      const double b = 2.0 * r * std::cos(kTwoPi * f / sr), a = 1.0 - b - c;
      const double y = a * x[static_cast<size_t>(i)] + b * y1 + c * y2;
      y2 = y1;
      y1 = y;
      x[static_cast<size_t>(i)] = y;
    }
  }
}

}  // namespace

void ForegroundOptions::Validate(int sample_rate, const std::string& where) const {
  const double nyquist = sample_rate / 2.0;
  Require(where, probability >= 0 && probability <= 1, "probability", "a share in [0, 1]", probability);
  Require(where, std::isfinite(snr_min_db), "snr_min_db", "a finite dB value", snr_min_db);
  Require(where, std::isfinite(snr_max_db) && snr_max_db >= snr_min_db, "snr_max_db", ">= snr_min_db (" + std::to_string(snr_min_db) + ")", snr_max_db);
  Require(where, min_seconds > 0, "min_seconds", "> 0", min_seconds);
  Require(where, max_seconds >= min_seconds && max_seconds <= 60, "max_seconds", ">= min_seconds and <= 60", max_seconds);
  Require(where, f0_min_hz > 0, "f0_min_hz", "> 0", f0_min_hz);
  Require(where, f0_max_hz >= f0_min_hz && f0_max_hz < nyquist, "f0_max_hz", ">= f0_min_hz and below Nyquist (" + std::to_string(nyquist) + " Hz)", f0_max_hz);
  Require(where, band_min_hz > 0, "band_min_hz", "> 0", band_min_hz);
  Require(where, band_max_hz >= band_min_hz && band_max_hz < nyquist, "band_max_hz", ">= band_min_hz and below Nyquist (" + std::to_string(nyquist) + " Hz)", band_max_hz);
  Require(where, max_events >= 1 && max_events <= 16, "max_events", "an integer in [1, 16]", max_events);
  Require(where, formant_probability >= 0 && formant_probability <= 1, "formant_probability", "a share in [0, 1]", formant_probability);
}

std::string ForegroundKindName(ForegroundEvent::Kind kind) {
  switch (kind) {
    case ForegroundEvent::Kind::kHarmonic: return "harmonic";
    case ForegroundEvent::Kind::kNoiseBurst: return "noise-burst";
    case ForegroundEvent::Kind::kChirp: return "chirp";
  }
  return "?";
}

SyntheticForeground::SyntheticForeground(const ForegroundOptions& options, int sample_rate, uint64_t training_seed)
    : options_(options),
      sample_rate_(sample_rate),
      seed_(DeriveSeed(static_cast<uint64_t>(options.seed), {HashString("foreground"), training_seed})) {
  options_.Validate(sample_rate);
}

std::vector<ForegroundEvent> SyntheticForeground::Draw(uint64_t index, int64_t clip_samples, std::vector<float>& wave) const {
  std::vector<ForegroundEvent> events;
  wave.assign(static_cast<size_t>(std::max<int64_t>(0, clip_samples)), 0.0f);
  Rng rng(DeriveSeed(seed_, {index}));
  if (clip_samples <= 0 || !(rng.Uniform() < options_.probability)) return events;
  // The count is drawn only when there is a choice, so that one event per clip draws as before.
  const int count = options_.max_events > 1 ? 1 + static_cast<int>(rng.Below(static_cast<uint64_t>(options_.max_events))) : 1;
  std::vector<double> sum(wave.size(), 0.0);
  for (int n = 0; n < count; ++n) {
    ForegroundEvent e;
    e.kind = static_cast<ForegroundEvent::Kind>(rng.Below(3));
    e.snr_db = rng.Uniform(options_.snr_min_db, options_.snr_max_db);
    const auto length = std::max<int64_t>(2, static_cast<int64_t>(rng.Uniform(options_.min_seconds, options_.max_seconds) * sample_rate_));
    // At least half the event (or the whole clip) lies inside the clip.
    const auto start = static_cast<int64_t>(std::floor(rng.Uniform(-0.5 * length, clip_samples - 0.5 * length)));
    std::vector<double> event(static_cast<size_t>(length));
    switch (e.kind) {
      case ForegroundEvent::Kind::kHarmonic:
        Harmonic(rng, options_, sample_rate_, event);
        if (options_.formant_probability > 0 && rng.Uniform() < options_.formant_probability) {
          e.formants = true;
          Formants(rng, sample_rate_, event);
        }
        break;
      case ForegroundEvent::Kind::kNoiseBurst: NoiseBurst(rng, options_, sample_rate_, event); break;
      default: Chirp(rng, options_, sample_rate_, event); break;
    }
    const std::vector<double> env = Envelope(rng, length, sample_rate_);
    e.begin = std::max<int64_t>(0, start);
    e.end = std::min<int64_t>(clip_samples, start + length);
    double power = 0.0;
    for (int64_t i = e.begin; i < e.end; ++i) {
      double& v = event[static_cast<size_t>(i - start)];
      v *= env[static_cast<size_t>(i - start)];
      power += v * v;
    }
    power /= static_cast<double>(e.end - e.begin);
    if (!(power > 0)) continue;  // a silent sound has nothing to add
    const double gain = std::pow(10.0, e.snr_db / 20.0) / std::sqrt(power);
    for (int64_t i = e.begin; i < e.end; ++i) sum[static_cast<size_t>(i)] += gain * event[static_cast<size_t>(i - start)];
    events.push_back(e);
  }
  for (size_t i = 0; i < sum.size(); ++i) wave[i] = static_cast<float>(sum[i]);
  return events;
}

std::vector<ForegroundEvent> SyntheticForeground::AddTo(uint64_t index, std::vector<float>& clip) const {
  double power = 0;
  for (float v : clip) power += static_cast<double>(v) * v;
  // A silent clip has no level to set an SNR against.
  if (clip.empty() || !(power > 0)) return {};
  std::vector<float> wave;
  std::vector<ForegroundEvent> events = Draw(index, static_cast<int64_t>(clip.size()), wave);
  const double rms = std::sqrt(power / static_cast<double>(clip.size()));
  for (size_t i = 0; i < clip.size(); ++i) clip[i] += static_cast<float>(rms * wave[i]);
  return events;
}

}  // namespace skyear
