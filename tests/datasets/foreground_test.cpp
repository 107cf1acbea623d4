// Tests for datasets/foreground: the asked SNR over each sound's span, the asked share of
// clips, several sounds per clip, formant-shaped tones, determinism per (seed, index), and
// clear errors for impossible options.
#include "datasets/foreground.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {
namespace {

constexpr int kRate = 16000;
constexpr int64_t kClip = 15360;

std::vector<float> Noise(uint64_t seed, double rms) {
  Rng rng(seed);
  std::vector<float> x(kClip);
  for (auto& v : x) v = static_cast<float>(rms * rng.Normal());
  return x;
}

double MeanSquare(const std::vector<float>& x, int64_t begin, int64_t end) {
  double s = 0;
  for (int64_t i = begin; i < end; ++i) s += static_cast<double>(x[i]) * x[i];
  return s / static_cast<double>(end - begin);
}

TEST(ForegroundTest, TheAddedSoundHasTheAskedSnrOverItsSpan) {
  for (double formant_probability : {0.0, 1.0}) {
    ForegroundOptions o;
    o.probability = 1.0;
    o.formant_probability = formant_probability;
    const SyntheticForeground fg(o, kRate, 3);
    std::set<ForegroundEvent::Kind> kinds;
    for (uint64_t i = 0; i < 60; ++i) {
      const auto clean = Noise(100 + i, 0.01 * (1 + i % 5));
      auto mixed = clean;
      const std::vector<ForegroundEvent> events = fg.AddTo(i, mixed);
      ASSERT_EQ(events.size(), 1u) << "clip " << i;
      const ForegroundEvent& e = events[0];
      EXPECT_EQ(e.formants, formant_probability > 0 && e.kind == ForegroundEvent::Kind::kHarmonic);
      kinds.insert(e.kind);
      ASSERT_GE(e.begin, 0);
      ASSERT_LE(e.end, kClip);
      // At least half of an event of >= min_seconds lies in the clip.
      ASSERT_GE(e.end - e.begin, static_cast<int64_t>(0.5 * o.min_seconds * kRate) - 1) << "clip " << i;
      ASSERT_GE(e.snr_db, o.snr_min_db);
      ASSERT_LE(e.snr_db, o.snr_max_db);
      std::vector<float> added(kClip);
      for (int64_t k = 0; k < kClip; ++k) added[k] = mixed[k] - clean[k];
      // Nothing outside the span; inside it, the asked SNR (float rounding only).
      for (int64_t k = 0; k < e.begin; ++k) ASSERT_EQ(added[k], 0.0f);
      for (int64_t k = e.end; k < kClip; ++k) ASSERT_EQ(added[k], 0.0f);
      const double snr = 10 * std::log10(MeanSquare(added, e.begin, e.end) / MeanSquare(clean, 0, kClip));
      EXPECT_NEAR(snr, e.snr_db, 0.05) << "clip " << i << " (" << ForegroundKindName(e.kind) << ")";
    }
    EXPECT_EQ(kinds.size(), 3u) << "harmonic tones, noise bursts and chirps all drawn in 60 clips";
  }
}

TEST(ForegroundTest, SeveralSoundsPerClipEachAtItsSnr) {
  ForegroundOptions o;
  o.probability = 1.0;
  o.max_events = 3;
  o.max_seconds = 0.3;  // short sounds: many clips with disjoint spans to measure each one
  const SyntheticForeground fg(o, kRate, 11);
  int counts[4] = {0, 0, 0, 0}, measured = 0;
  const int n = 300;
  for (uint64_t i = 0; i < n; ++i) {
    const auto clean = Noise(500 + i, 0.02);
    auto mixed = clean;
    const std::vector<ForegroundEvent> events = fg.AddTo(i, mixed);
    ASSERT_GE(events.size(), 1u);
    ASSERT_LE(events.size(), 3u);
    ++counts[events.size()];
    std::vector<char> covered(kClip, 0);
    for (const auto& e : events)
      for (int64_t k = e.begin; k < e.end; ++k) ++covered[k];
    for (int64_t k = 0; k < kClip; ++k)
      if (!covered[k]) ASSERT_EQ(mixed[k], clean[k]) << "clip " << i << ": sound outside every span at " << k;
    for (const auto& e : events) {
      bool alone = true;
      for (int64_t k = e.begin; k < e.end && alone; ++k) alone = covered[k] == 1;
      if (!alone) continue;
      std::vector<float> added(kClip);
      for (int64_t k = 0; k < kClip; ++k) added[k] = mixed[k] - clean[k];
      const double snr = 10 * std::log10(MeanSquare(added, e.begin, e.end) / MeanSquare(clean, 0, kClip));
      EXPECT_NEAR(snr, e.snr_db, 0.05) << "clip " << i;
      ++measured;
    }
  }
  // Uniform on 1..3 in 300 clips: 100 each, sd 8.2; 4 sd.
  for (int c = 1; c <= 3; ++c) EXPECT_NEAR(counts[c], n / 3.0, 33) << c << " sounds";
  EXPECT_GT(measured, 200) << "sounds measured on a span of their own";
}

// Mean squared first difference over mean square: the spectrum's mean of 2 - 2 cos(w), a
// measure of how much of a sound lies at high frequencies.
double HighFrequencyShare(const std::vector<float>& x, int64_t begin, int64_t end) {
  double d = 0, p = 0;
  for (int64_t i = begin + 1; i < end; ++i) {
    d += (static_cast<double>(x[i]) - x[i - 1]) * (static_cast<double>(x[i]) - x[i - 1]);
    p += static_cast<double>(x[i]) * x[i];
  }
  return d / p;
}

TEST(ForegroundTest, FormantShapedTonesAreTheAskedShareAndDarker) {
  ForegroundOptions o;
  o.probability = 1.0;
  o.formant_probability = 0.5;
  const SyntheticForeground fg(o, kRate, 21);
  ForegroundOptions plain_options = o;
  plain_options.formant_probability = 0.0;
  const SyntheticForeground plain(plain_options, kRate, 21);
  int harmonic = 0, shaped = 0;
  double shaped_share = 0, plain_share = 0;
  int plain_count = 0;
  std::vector<float> wave;
  for (uint64_t i = 0; i < 1200; ++i) {
    const auto events = fg.Draw(i, kClip, wave);
    ASSERT_EQ(events.size(), 1u);
    if (events[0].kind != ForegroundEvent::Kind::kHarmonic) continue;
    ++harmonic;
    if (events[0].formants) {
      ++shaped;
      shaped_share += HighFrequencyShare(wave, events[0].begin, events[0].end);
    }
    const auto same = plain.Draw(i, kClip, wave);
    ASSERT_EQ(same[0].kind, ForegroundEvent::Kind::kHarmonic) << "the kind is drawn before the shaping";
    EXPECT_FALSE(same[0].formants);
    plain_share += HighFrequencyShare(wave, same[0].begin, same[0].end);
    ++plain_count;
  }
  // About 400 harmonic tones, half of them shaped: sd 10; 4 sd.
  EXPECT_GT(harmonic, 300);
  EXPECT_NEAR(shaped, 0.5 * harmonic, 40);
  // Three resonances below 3.8 kHz roll the spectrum off above them.
  EXPECT_LT(shaped_share / shaped, 0.7 * plain_share / plain_count);
}

TEST(ForegroundTest, TheAskedShareOfClipsGetsOneAndNoneWhenOff) {
  ForegroundOptions o;
  o.probability = 0.3;
  const SyntheticForeground fg(o, kRate, 0);
  int with = 0;
  const int n = 2000;
  std::vector<float> wave;
  for (uint64_t i = 0; i < n; ++i) with += !fg.Draw(i, kClip, wave).empty();
  // Binomial(2000, 0.3): sd 0.010; 4 sd.
  EXPECT_NEAR(with / static_cast<double>(n), 0.3, 0.04);
  o.probability = 0.0;
  const SyntheticForeground off(o, kRate, 0);
  const auto clean = Noise(5, 0.02);
  for (uint64_t i = 0; i < 50; ++i) {
    auto x = clean;
    EXPECT_TRUE(off.AddTo(i, x).empty());
    ASSERT_EQ(x, clean);
  }
}

TEST(ForegroundTest, SameSeedAndIndexSameSoundOtherSeedsOther) {
  ForegroundOptions o;
  o.probability = 1.0;
  const SyntheticForeground a(o, kRate, 7), b(o, kRate, 7), c(o, kRate, 8);
  std::vector<float> wa, wb, wc;
  a.Draw(4, kClip, wa);
  b.Draw(9, kClip, wb);  // another index first: no hidden state
  b.Draw(4, kClip, wb);
  c.Draw(4, kClip, wc);
  EXPECT_EQ(wa, wb);
  EXPECT_NE(wa, wc);
  o.seed = 1;
  const SyntheticForeground d(o, kRate, 7);
  std::vector<float> wd;
  d.Draw(4, kClip, wd);
  EXPECT_NE(wa, wd);
}

TEST(ForegroundTest, ASilentClipGetsNothing) {
  ForegroundOptions o;
  o.probability = 1.0;
  const SyntheticForeground fg(o, kRate, 0);
  std::vector<float> silence(kClip, 0.0f);
  EXPECT_TRUE(fg.AddTo(0, silence).empty());
  for (float v : silence) ASSERT_EQ(v, 0.0f);
}

TEST(ForegroundTest, ImpossibleOptionsNameTheField) {
  auto message = [](ForegroundOptions o) {
    try {
      o.Validate(kRate);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ForegroundOptions o;
  o.probability = 1.5;
  EXPECT_NE(message(o).find("train.foreground.probability"), std::string::npos) << message(o);
  o = {};
  o.f0_max_hz = 9000;
  EXPECT_NE(message(o).find("train.foreground.f0_max_hz"), std::string::npos) << message(o);
  EXPECT_NE(message(o).find("Nyquist"), std::string::npos) << message(o);
  o = {};
  o.snr_max_db = o.snr_min_db - 1;
  EXPECT_NE(message(o).find("train.foreground.snr_max_db"), std::string::npos) << message(o);
  o = {};
  o.min_seconds = 0;
  EXPECT_NE(message(o).find("train.foreground.min_seconds"), std::string::npos) << message(o);
  o = {};
  o.max_events = 0;
  EXPECT_NE(message(o).find("train.foreground.max_events"), std::string::npos) << message(o);
  o = {};
  o.formant_probability = -0.1;
  EXPECT_NE(message(o).find("train.foreground.formant_probability"), std::string::npos) << message(o);
  EXPECT_NO_THROW(ForegroundOptions{}.Validate(kRate));
}

}  // namespace
}  // namespace skyear
