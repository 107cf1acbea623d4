// Procedural sound synthesis for the built-in corpus (see synth_corpus.h). The models are
// deliberately simple and documented, not tuned: they give the toolkit signals with the
// right structure (tonal rotor noise vs harmonic vocalisations) to run on.
#include "datasets/synth_corpus.h"

#include <algorithm>
#include <cmath>

#include "audio/audio_file.h"
#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace fs = std::filesystem;

namespace {

constexpr double kTwoPi = 6.283185307179586;

// One-pole low-pass state.
struct OnePole {
  double y = 0;
  double Step(double x, double a) { return y += a * (x - y); }
};

double OnePoleCoefficient(double cutoff_hz, int sr) { return 1.0 - std::exp(-kTwoPi * cutoff_hz / sr); }

// Slow random walk in [lo, hi], updated every sample with a smoothed normal step.
struct Wander {
  double value, lo, hi, rate;
  OnePole smooth;
  double Step(Rng& rng, int sr) {
    value += smooth.Step(rng.Normal(), 0.01) * rate / std::sqrt(static_cast<double>(sr));
    if (value < lo) value = 2 * lo - value;
    if (value > hi) value = 2 * hi - value;
    return value;
  }
};

// Quadcopter ego-noise: 4 rotors, 2 blades each, blade-pass harmonics with RPM wander,
// motor whine at 7 pole pairs, broadband noise modulated at the blade-pass rate.
std::vector<float> Uav(Rng& rng, int64_t n, int sr) {
  std::vector<double> out(n, 0.0);
  for (int rotor = 0; rotor < 4; ++rotor) {
    const double rpm0 = rng.Uniform(5000, 8000);
    Wander rpm{rpm0, rpm0 * 0.93, rpm0 * 1.07, rpm0 * 0.2, {}};
    double phase = rng.Uniform(0, kTwoPi), whine_phase = rng.Uniform(0, kTwoPi);
    std::vector<double> harmonic_phase(24), harmonic_weight(24);
    for (int k = 1; k <= 24; ++k) {
      harmonic_phase[k - 1] = rng.Uniform(0, kTwoPi);
      harmonic_weight[k - 1] = std::pow(k, -0.9);
    }
    for (int64_t i = 0; i < n; ++i) {
      const double f_bp = 2.0 * rpm.Step(rng, sr) / 60.0;
      phase += kTwoPi * f_bp / sr;
      whine_phase += kTwoPi * 7.0 * f_bp / sr;
      double s = 0;
      for (int k = 1; k <= 24; ++k) {
        if (k * f_bp >= sr / 2.0) break;
        s += harmonic_weight[k - 1] * std::sin(k * phase + harmonic_phase[k - 1]);
      }
      s += 0.15 * std::sin(whine_phase);
      out[i] += s;
      // broadband: white noise with a blade-pass amplitude modulation
      out[i] += 0.35 * rng.Normal() * (1.0 + 0.5 * std::sin(phase));
    }
  }
  std::vector<float> f(n);
  for (int64_t i = 0; i < n; ++i) f[i] = static_cast<float>(out[i]);
  return f;
}

// Wind: white noise through a two-stage low-pass whose cutoff and gain follow slow gusts.
std::vector<float> Wind(Rng& rng, int64_t n, int sr) {
  std::vector<float> out(n);
  OnePole lp1, lp2, gust;
  Wander cutoff{400, 150, 1200, 600, {}};
  for (int64_t i = 0; i < n; ++i) {
    const double g = 0.3 + std::fabs(gust.Step(rng.Normal() * 40.0, OnePoleCoefficient(0.7, sr)));
    const double a = OnePoleCoefficient(cutoff.Step(rng, sr), sr);
    out[i] = static_cast<float>(g * lp2.Step(lp1.Step(rng.Normal(), a), a) * 4.0);
  }
  return out;
}

// Hann-shaped event envelope.
double Hann(double t, double dur) { return t < 0 || t > dur ? 0.0 : 0.5 - 0.5 * std::cos(kTwoPi * t / dur); }

// Birds: Poisson chirps (about 2 per second), each a 60-250 ms frequency sweep between
// 2 and 7 kHz with a weak second harmonic, over a quiet leaf-rustle floor.
std::vector<float> Birds(Rng& rng, int64_t n, int sr) {
  std::vector<double> out(n, 0.0);
  OnePole floor_lp;
  for (int64_t i = 0; i < n; ++i) out[i] = 0.05 * floor_lp.Step(rng.Normal(), OnePoleCoefficient(2000, sr));
  double t = rng.Uniform(0, 0.5);
  const double total = static_cast<double>(n) / sr;
  while (t < total) {
    const double dur = rng.Uniform(0.06, 0.25);
    const double f0 = rng.Uniform(2000, 5000), f1 = std::min(7000.0, f0 * rng.Uniform(0.7, 1.6));
    const double amp = rng.Uniform(0.3, 1.0);
    const int repeats = 1 + static_cast<int>(rng.Below(4));
    for (int r = 0; r < repeats; ++r) {
      const double t0 = t + r * dur * 1.3;
      double ph = 0;
      for (int64_t i = static_cast<int64_t>(t0 * sr); i < n && i < static_cast<int64_t>((t0 + dur) * sr); ++i) {
        const double u = (static_cast<double>(i) / sr - t0) / dur;
        ph += kTwoPi * (f0 + (f1 - f0) * u) / sr;
        out[i] += amp * Hann(u * dur, dur) * (std::sin(ph) + 0.2 * std::sin(2 * ph));
      }
    }
    t += repeats * dur * 1.3 - std::log(1.0 - rng.Uniform()) / 2.0;
  }
  std::vector<float> f(n);
  for (int64_t i = 0; i < n; ++i) f[i] = static_cast<float>(out[i]);
  return f;
}

// Insects and crickets: a 3.5-6 kHz carrier amplitude-modulated at 30-80 Hz (buzz), gated
// into pulse trains of a few hundred ms, plus a continuous faint buzz.
std::vector<float> Insects(Rng& rng, int64_t n, int sr) {
  std::vector<float> out(n);
  const double fc = rng.Uniform(3500, 6000), fm = rng.Uniform(30, 80), gate_hz = rng.Uniform(1.5, 4.0);
  const double duty = rng.Uniform(0.3, 0.7);
  double pc = 0, pm = 0, pg = rng.Uniform(0, 1);
  for (int64_t i = 0; i < n; ++i) {
    pc += kTwoPi * fc / sr;
    pm += kTwoPi * fm / sr;
    pg += gate_hz / sr;
    const double gate = std::fmod(pg, 1.0) < duty ? 1.0 : 0.15;
    out[i] = static_cast<float>(gate * (0.6 + 0.4 * std::sin(pm)) * std::sin(pc) + 0.02 * rng.Normal());
  }
  return out;
}

// Formant resonance gain at frequency f (a sum of three Lorentzian peaks).
double FormantGain(double f, const double (&formants)[3], const double (&bandwidths)[3]) {
  double g = 0.05;
  for (int i = 0; i < 3; ++i) {
    const double x = (f - formants[i]) / (bandwidths[i] / 2);
    g += 1.0 / (1.0 + x * x) / (i + 1);
  }
  return g;
}

// Harmonic vocalisation bursts: f0 contour (rise-fall plus vibrato and jitter), harmonics
// shaped by three formants, a breath-noise component, separated by pauses.
std::vector<float> Vocal(Rng& rng, int64_t n, int sr, bool cry) {
  std::vector<double> out(n, 0.0);
  const double formants[3] = {cry ? rng.Uniform(900, 1200) : rng.Uniform(650, 800),
                              cry ? rng.Uniform(2200, 2800) : rng.Uniform(1100, 1400),
                              cry ? rng.Uniform(3400, 4200) : rng.Uniform(2400, 2800)};
  const double bandwidths[3] = {150, 250, 350};
  double t = rng.Uniform(0.05, 0.3);
  const double total = static_cast<double>(n) / sr;
  while (t < total) {
    const double dur = cry ? rng.Uniform(0.6, 1.6) : rng.Uniform(0.35, 0.8);
    const double f_base = cry ? rng.Uniform(350, 550) : rng.Uniform(140, 260);
    const double rise = rng.Uniform(0.15, 0.4), vib_hz = rng.Uniform(4, 7);
    double ph = 0;
    OnePole jitter;
    const int64_t i0 = static_cast<int64_t>(t * sr), i1 = std::min<int64_t>(n, static_cast<int64_t>((t + dur) * sr));
    for (int64_t i = i0; i < i1; ++i) {
      const double u = (static_cast<double>(i - i0) / sr) / dur;  // 0..1 through the burst
      const double contour = 1.0 + rise * std::sin(M_PI * u) - 0.1 * u;
      const double f0 = f_base * contour * (1.0 + 0.02 * std::sin(kTwoPi * vib_hz * u * dur)) *
                        (1.0 + jitter.Step(rng.Normal() * 0.5, 0.002));
      ph += kTwoPi * f0 / sr;
      double s = 0;
      for (int k = 1; k * f0 < sr / 2.0 && k <= 40; ++k) s += FormantGain(k * f0, formants, bandwidths) * std::sin(k * ph) / std::sqrt(k);
      const double env = std::pow(Hann(u * dur, dur), 0.5);
      out[i] += env * (s + 0.05 * rng.Normal());
    }
    t += dur + (cry ? rng.Uniform(0.2, 0.6) : rng.Uniform(0.3, 1.0));
  }
  std::vector<float> f(n);
  for (int64_t i = 0; i < n; ++i) f[i] = static_cast<float>(out[i]);
  return f;
}

struct SoundClass {
  const char* name;
  Role role;
  const char* scenario;
  const char* folder;
};

const SoundClass kClasses[] = {
    {"uav", Role::kUav, "", "uav/synth_quad"},
    {"wind", Role::kAmbience, "desert", "ambience/desert/synth_wind"},
    {"birds", Role::kAmbience, "forest", "ambience/forest/synth_birds"},
    {"insects", Role::kAmbience, "forest", "ambience/forest/synth_insects"},
    {"cry", Role::kVictim, "", "victim/synth_cry"},
    {"shout", Role::kVictim, "", "victim/synth_shout"},
};

}  // namespace

void SynthCorpusOptions::Validate() const {
  if (!(seconds_per_class > 0)) throw ConfigError("synth-corpus --seconds: expected > 0");
  if (!(file_seconds > 0)) throw ConfigError("synth-corpus: file_seconds must be > 0");
  if (sample_rate < 8000) throw ConfigError("synth-corpus: sample_rate must be >= 8000");
}

std::vector<float> SynthesizeSound(const std::string& sound_class, int64_t samples, int sr, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> s;
  if (sound_class == "uav") s = Uav(rng, samples, sr);
  else if (sound_class == "wind") s = Wind(rng, samples, sr);
  else if (sound_class == "birds") s = Birds(rng, samples, sr);
  else if (sound_class == "insects") s = Insects(rng, samples, sr);
  else if (sound_class == "cry") s = Vocal(rng, samples, sr, true);
  else if (sound_class == "shout") s = Vocal(rng, samples, sr, false);
  else throw Error("unknown synthetic sound class '" + sound_class + "'");
  // Peak-normalise to -6 dBFS so the files read like ordinary recordings; levels are
  // calibrated when the corpus is used.
  float peak = 0;
  for (float v : s) peak = std::max(peak, std::fabs(v));
  if (peak > 0)
    for (float& v : s) v *= 0.5f / peak;
  return s;
}

std::vector<CorpusEntry> WriteSyntheticCorpus(const fs::path& dir, const SynthCorpusOptions& options) {
  options.Validate();
  std::vector<CorpusEntry> entries;
  const int files = std::max(1, static_cast<int>(std::ceil(options.seconds_per_class / options.file_seconds)));
  const int64_t samples = static_cast<int64_t>(std::llround(options.file_seconds * options.sample_rate));
  for (const SoundClass& c : kClasses) {
    for (int k = 0; k < files; ++k) {
      char name[64];
      std::snprintf(name, sizeof name, "synth_%s_r%03d.wav", c.name, k);
      CorpusEntry e;
      e.file = std::string(c.folder) + "/" + name;
      e.path = dir / e.file;
      e.role = c.role;
      e.scenario = c.scenario;
      e.source = std::string("skyear synth-corpus class=") + c.name + " seed=" + std::to_string(options.seed) +
                 " index=" + std::to_string(k);
      e.licence = "generated (public domain)";
      AudioBuffer audio;
      audio.sample_rate = options.sample_rate;
      audio.channels = 1;
      audio.samples = SynthesizeSound(c.name, samples, options.sample_rate,
                                      DeriveSeed(options.seed, {HashString(c.name), static_cast<uint64_t>(k)}));
      WriteAudio(e.path, audio, SampleEncoding::kPcm16);
      entries.push_back(std::move(e));
    }
  }
  WriteManifest(dir / "manifest.csv", entries);
  return entries;
}

}  // namespace skyear
