// Tests for datasets/synth_corpus: deterministic by seed, loadable, and each class has the
// spectral structure it claims.
#include "datasets/synth_corpus.h"

#include <gtest/gtest.h>

#include <cmath>

#include "audio/audio_file.h"
#include "core/error.h"
#include "frontend/log_mel.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

// Mean log-Mel per band over a clip.
std::vector<double> BandProfile(const std::vector<float>& x) {
  const LogMel frontend(FrontendOptions{});
  const auto y = frontend.ComputeClip(x.data());
  std::vector<double> p(64, 0.0);
  for (int m = 0; m < 64; ++m)
    for (int t = 0; t < 96; ++t) p[m] += y[m * 96 + t] / 96;
  return p;
}

double Centroid(const std::vector<double>& profile) {
  double num = 0, den = 0;
  for (size_t m = 0; m < profile.size(); ++m) {
    const double w = std::pow(10.0, profile[m] / 10);
    num += m * w;
    den += w;
  }
  return num / den;
}

TEST(SynthCorpusTest, SameSeedGivesIdenticalFilesAndManifest) {
  test::TempDir a, b, c;
  SynthCorpusOptions o;
  o.seconds_per_class = 4;
  o.file_seconds = 2;
  const auto ea = WriteSyntheticCorpus(a.path(), o);
  WriteSyntheticCorpus(b.path(), o);
  o.seed = 1;
  WriteSyntheticCorpus(c.path(), o);
  ASSERT_EQ(ea.size(), 12u) << "6 classes x 2 files";
  for (const auto& e : ea) {
    EXPECT_EQ(ReadAudio(a / e.file).samples, ReadAudio(b / e.file).samples) << e.file;
    EXPECT_NE(ReadAudio(a / e.file).samples, ReadAudio(c / e.file).samples) << e.file;
  }
  const Corpus corpus = LoadManifest(a / "manifest.csv");
  EXPECT_EQ(corpus.entries.size(), 12u);
  EXPECT_EQ(corpus.ForScenario("desert").OfRole(Role::kAmbience).size(), 2u);
  EXPECT_EQ(corpus.ForScenario("forest").OfRole(Role::kAmbience).size(), 4u);
}

TEST(SynthCorpusTest, ClassesHaveTheirSpectralShape) {
  const int64_t n = 15360;
  const auto uav = BandProfile(SynthesizeSound("uav", n, 16000, 1));
  const auto wind = BandProfile(SynthesizeSound("wind", n, 16000, 1));
  const auto birds = BandProfile(SynthesizeSound("birds", n, 16000, 1));
  const auto cry = BandProfile(SynthesizeSound("cry", n, 16000, 1));
  // Wind is low-passed: its spectral centroid is below the birds' (2-7 kHz chirps).
  EXPECT_LT(Centroid(wind), Centroid(birds));
  // Wind has far more energy in the lowest bands than in the top ones.
  EXPECT_GT(wind[3] - wind[60], 20.0);
  // UAV harmonics and broadband: energy across the whole band (top bands within 40 dB).
  EXPECT_LT(*std::max_element(uav.begin(), uav.end()) - uav[60], 40.0);
  // Cries are voiced: formant region (1-4 kHz, bands ~21-45) well above the lowest band.
  EXPECT_GT(cry[30] - cry[1], 10.0);
  EXPECT_THROW(SynthesizeSound("whale", n, 16000, 1), Error);
}

}  // namespace
}  // namespace skyear
