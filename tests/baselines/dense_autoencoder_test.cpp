// Tests for baselines/dense_autoencoder on the dev corpus's mixes (or the synthetic corpus's,
// test::AnyCorpus): a harmonic tone 10 dB above the background raises the windows that hold
// it; training is reproducible from its seed; the denoising option (foreground) trains
// against the clean mixes and names its config field when impossible.
#include "baselines/dense_autoencoder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "datasets/data_config.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

class DenseAutoencoderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const Corpus c = LoadManifest(test::AnyCorpus().manifest).ForScenario("desert");
    uav_ = new AudioPool(c.OfRole(Role::kUav), 16000, CorpusOptions{});
    amb_ = new AudioPool(c.OfRole(Role::kAmbience), 16000, CorpusOptions{});
    ScenarioConfig scenario;
    scenario.name = "desert";
    mixer_ = new TrainingMixer(*uav_, *amb_, scenario, 120.0, MixerOptions{}, FrontendOptions{}.ClipSamples());
  }
  static void TearDownTestSuite() {
    delete mixer_;
    delete amb_;
    delete uav_;
  }

  static DenseAutoencoderOptions Small() {
    DenseAutoencoderOptions o;
    o.epochs = 4;
    o.training_mixes = 64;
    o.batch_size = 256;
    return o;
  }

  // 8 s of mixes not trained on, with a 200 Hz harmonic tone (8 harmonics) at +10 dB over
  // seconds 4..6.
  static std::vector<float> AudioWithTone() {
    std::vector<float> audio;
    while (audio.size() < 8 * 16000) {
      const auto m = mixer_->Sample(5000 + audio.size());
      audio.insert(audio.end(), m.begin(), m.end());
    }
    audio.resize(8 * 16000);
    double bg = 0;
    for (float v : audio) bg += static_cast<double>(v) * v;
    bg /= static_cast<double>(audio.size());
    std::vector<double> tone(2 * 16000);
    double tp = 0;
    for (int i = 0; i < 2 * 16000; ++i) {
      for (int h = 1; h <= 8; ++h) tone[i] += std::sin(2 * M_PI * 200.0 * h * i / 16000) / h;
      tp += tone[i] * tone[i];
    }
    const double gain = std::sqrt(bg / (tp / (2 * 16000)) * 10.0);
    for (int i = 0; i < 2 * 16000; ++i) audio[4 * 16000 + i] += static_cast<float>(gain * tone[i]);
    return audio;
  }

  // Mean score of the windows fully inside the tone over the median of those without it.
  static double ToneContrast(DenseAutoencoderDetector& d, std::vector<double>* scores = nullptr) {
    const WindowLayout layout{16000, FrontendOptions{}.ClipSamples(), 1600};
    const auto s = d.ScoreWindows(AudioWithTone(), layout);
    std::vector<double> inside, outside;
    for (int64_t w = 0; w < static_cast<int64_t>(s.size()); ++w) {
      const int64_t a = layout.Start(w), b = a + layout.clip_samples;
      if (a >= 4 * 16000 && b <= 6 * 16000) inside.push_back(s[w]);
      else if (b <= 4 * 16000 || a >= 6 * 16000) outside.push_back(s[w]);
    }
    if (scores) *scores = s;
    std::nth_element(outside.begin(), outside.begin() + outside.size() / 2, outside.end());
    double mean = 0;
    for (double v : inside) mean += v / inside.size();
    return mean / outside[outside.size() / 2];
  }

  static AudioPool *uav_, *amb_;
  static TrainingMixer* mixer_;
};
AudioPool* DenseAutoencoderTest::uav_ = nullptr;
AudioPool* DenseAutoencoderTest::amb_ = nullptr;
TrainingMixer* DenseAutoencoderTest::mixer_ = nullptr;

TEST_F(DenseAutoencoderTest, AToneAboveTheBackgroundRaisesItsWindowsReproducibly) {
  DenseAutoencoderDetector a(FrontendOptions{}, Small(), *mixer_, 1), b(FrontendOptions{}, Small(), *mixer_, 2);
  std::vector<double> sa, sb;
  const double contrast = ToneContrast(a, &sa);
  ToneContrast(b, &sb);
  EXPECT_GT(contrast, 1.5) << "the tone's windows against the median tone-free window";
  ASSERT_EQ(sa.size(), sb.size());
  for (size_t i = 0; i < sa.size(); ++i) EXPECT_NEAR(sa[i], sb[i], 1e-9 * std::abs(sa[i])) << "window " << i;
}

TEST_F(DenseAutoencoderTest, DenoisingTrainsAgainstTheCleanMixes) {
  DenseAutoencoderOptions o = Small();
  DenseAutoencoderDetector plain(FrontendOptions{}, o, *mixer_, 2);
  o.foreground.probability = 1.0;
  DenseAutoencoderDetector denoising(FrontendOptions{}, o, *mixer_, 2);
  // Its input carries sounds its target lacks: it cannot reach the plain model's training
  // error, and it still singles out the tone.
  EXPECT_GT(denoising.final_training_loss(), plain.final_training_loss());
  EXPECT_GT(ToneContrast(denoising), 1.5);
  o.foreground.band_max_hz = 9000;
  try {
    DenseAutoencoderDetector bad(FrontendOptions{}, o, *mixer_, 1);
    FAIL() << "a band above Nyquist was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("evaluate.dense_ae.foreground.band_max_hz"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace skyear
