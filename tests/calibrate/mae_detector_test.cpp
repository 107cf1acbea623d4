// Tests for calibrate/mae_detector: each scoring (space x norm) of a window equals the
// formula applied to the model's error map (the TorchScript normalised scores against the
// torch-free error_statistics), and calibration's scores are bit-identical to the scores
// of a model built for that scoring (what export freezes and the runtime runs).
#include "calibrate/mae_detector.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "tests/model/tiny_mae_options.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

MaeOptions Tiny(const std::string& norm = "raw") {
  MaeOptions o = test::TinyMaeOptions(0.25);
  o.score_norm = norm;
  return o;
}

FrontendOptions Frontend() { return FrontendOptions{}; }

std::vector<float> Noise(int64_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> x(n);
  for (auto& v : x) v = static_cast<float>(0.05 * rng.Normal());
  return x;
}

// Statistics of the model's own error maps on noise: a realistic, non-identity precision.
// band: of the maps' band profiles (BandMeans) instead; mel: of the mel profiles.
ErrorStatistics FitOn(MaeDetector& d, const WindowLayout& layout, int space, bool band = false, bool mel = false) {
  std::vector<std::vector<double>> maps;
  const PatchGrid& g = d.mae().grid();
  for (uint64_t s = 0; s < 6; ++s) {
    const auto audio = Noise(layout.sample_rate * 3, 100 + s);
    const auto both = mel ? d.MelProfiles(audio, layout) : d.ErrorMaps(audio, layout);
    for (const auto& m : both[space])
      maps.push_back(LogErrors(band ? BandMeans(m, g.freq_patches, g.time_patches) : m));
  }
  return FitErrorStatistics(maps);
}

TEST(MaeDetectorTest, EveryScoringIsItsFormulaOnTheErrorMap) {
  const FrontendOptions f = Frontend();
  const PatchGrid grid = PatchGrid::From(f, PatchOptions{});
  const WindowLayout layout{f.stft.sample_rate, f.ClipSamples(), f.stft.sample_rate / 2};
  std::vector<MaeScoring> scorings;
  for (const char* space : {"normalized", "input"})
    for (const char* norm : {"raw", "zscore", "mahalanobis", "band-zscore", "band-mahalanobis", "mel-zscore", "mel-mahalanobis"})
      scorings.push_back({space, norm});
  MaeDetector d(std::make_unique<Mae>(Tiny(), grid, -40.0, 10.0, 3), f, 4, scorings);
  const ErrorStatistics stats[2] = {FitOn(d, layout, 0), FitOn(d, layout, 1)};
  const ErrorStatistics band_stats[2] = {FitOn(d, layout, 0, true), FitOn(d, layout, 1, true)};
  d.SetStatistics("normalized", stats[0]);
  d.SetStatistics("input", stats[1]);
  d.SetStatistics("normalized/band", band_stats[0]);
  d.SetStatistics("input/band", band_stats[1]);
  const ErrorStatistics mel_stats[2] = {FitOn(d, layout, 0, false, true), FitOn(d, layout, 1, false, true)};
  d.SetStatistics("normalized/mel", mel_stats[0]);
  d.SetStatistics("input/mel", mel_stats[1]);
  // band statistics are of the 8 frequency rows, mel statistics of the 64 mel bins, not of the 96 patches
  test::ExpectThrowNaming<InputError>([&] { d.SetStatistics("input/band", stats[1]); }, "8 frequency rows");
  test::ExpectThrowNaming<InputError>([&] { d.SetStatistics("input/mel", stats[1]); }, "64 mel bins");
  const int mel_k = d.mae().sizes().mel_top_k;
  EXPECT_EQ(mel_k, 6);  // round(64 x 10%)
  const int band_k = d.mae().sizes().band_top_k;
  EXPECT_EQ(band_k, 1);  // 10% of 8 rows rounds to 1: the most anomalous band
  const auto audio = Noise(layout.sample_rate * 2, 7);
  const auto scores = d.ScoreWindowOutputs(audio, layout);
  const auto maps = d.ErrorMaps(audio, layout);
  const auto mels = d.MelProfiles(audio, layout);
  const int k = d.mae().sizes().top_k;
  ASSERT_EQ(scores.size(), scorings.size());
  for (size_t c = 0; c < scorings.size(); ++c) {
    const int space = scorings[c].space == "input" ? 1 : 0;
    for (size_t w = 0; w < scores[c].size(); ++w) {
      const auto& m = maps[space][w];
      double expected;
      if (scorings[c].norm == "raw") {
        std::vector<double> sorted = m;
        std::sort(sorted.rbegin(), sorted.rend());
        expected = 0;
        for (int i = 0; i < k; ++i) expected += sorted[i] / k;
      } else if (scorings[c].norm == "zscore") {
        expected = ZScoreTopK(LogErrors(m), stats[space], k);
      } else if (scorings[c].norm == "band-zscore") {
        expected = ZScoreTopK(LogErrors(BandMeans(m, grid.freq_patches, grid.time_patches)), band_stats[space], band_k);
      } else if (scorings[c].norm == "mel-zscore") {
        expected = ZScoreTopK(LogErrors(mels[space][w]), mel_stats[space], mel_k);
      } else if (scorings[c].norm == "mel-mahalanobis") {
        expected = MahalanobisPerDim(LogErrors(mels[space][w]), mel_stats[space]);
      } else if (scorings[c].norm == "band-mahalanobis") {
        expected = MahalanobisPerDim(LogErrors(BandMeans(m, grid.freq_patches, grid.time_patches)), band_stats[space]);
      } else {
        expected = MahalanobisPerDim(LogErrors(m), stats[space]);
      }
      // float32 in the model against double here
      EXPECT_NEAR(scores[c][w], expected, 2e-4 * std::max(1.0, std::abs(expected))) << scorings[c].name() << " window " << w;
    }
  }
}

TEST(MaeDetectorTest, CalibrationScoresEqualTheScoresOfTheModelBuiltForThatScoring) {
  const FrontendOptions f = Frontend();
  const PatchGrid grid = PatchGrid::From(f, PatchOptions{});
  const WindowLayout layout{f.stft.sample_rate, f.ClipSamples(), f.stft.sample_rate / 2};
  for (const char* norm : {"raw", "zscore", "mahalanobis", "band-zscore", "band-mahalanobis", "mel-zscore", "mel-mahalanobis"}) {
    const MaeScoring scoring{"input", norm};
    MaeDetector calib(std::make_unique<Mae>(Tiny(), grid, -40.0, 10.0, 3), f, 3, std::vector<MaeScoring>{scoring});
    const ErrorStatistics stats = FitOn(calib, layout, 1, scoring.band(), scoring.mel());
    calib.SetStatistics(scoring.statistics_key(), stats);
    MaeOptions o = Tiny(norm);
    o.score_space = "input";
    auto runtime_mae = std::make_unique<Mae>(o, grid, -40.0, 10.0, 3);
    if (std::string(norm) != "raw") runtime_mae->SetScoreStatistics(ToScoreStatistics(stats));
    MaeDetector runtime(std::move(runtime_mae), f, 5);  // its own scoring, another batch size
    const auto audio = Noise(layout.sample_rate * 3, 9);
    const auto a = calib.ScoreWindows(audio, layout);
    // The model's forward (what export freezes) on the same clips.
    const LogMel frontend(f);
    const int64_t windows = layout.Count(static_cast<int64_t>(audio.size()));
    torch::Tensor clips = torch::empty({windows, f.mel.n_mels, f.n_frames});
    for (int64_t w = 0; w < windows; ++w)
      frontend.ComputeClip(audio.data() + layout.Start(w), clips.data_ptr<float>() + w * f.mel.n_mels * f.n_frames);
    const torch::Tensor forward = runtime.mae().Score(clips).to(torch::kDouble).contiguous();
    ASSERT_EQ(static_cast<int64_t>(a.size()), windows);
    // float32, batches of 3 against the whole: reductions round differently (measured up to
    // 3e-6 relative for the band norms, whose log of a mean amplifies it); a wrong formula or
    // statistic is off by far more.
    for (int64_t w = 0; w < windows; ++w)
      EXPECT_NEAR(a[w], forward.data_ptr<double>()[w], 1e-5 * std::max(1.0, std::abs(a[w]))) << norm << " window " << w;
  }
}

TEST(MaeDetectorTest, NormalisedScoringsNeedStatisticsAndEveryPatchScored) {
  const FrontendOptions f = Frontend();
  const PatchGrid grid = PatchGrid::From(f, PatchOptions{});
  const WindowLayout layout{f.stft.sample_rate, f.ClipSamples(), f.stft.sample_rate / 2};
  MaeDetector d(std::make_unique<Mae>(Tiny(), grid, -40.0, 10.0, 3), f, 4, std::vector<MaeScoring>{{"input", "zscore"}});
  test::ExpectThrowNaming<Error>([&] { d.ScoreWindows(Noise(layout.sample_rate * 2, 1), layout); },
                                 "needs the victim-free statistics");
  MaeOptions fixed = Tiny();
  fixed.score_mode = "fixed";
  test::ExpectThrowNaming<ConfigError>(
      [&] { MaeDetector(std::make_unique<Mae>(fixed, grid, -40.0, 10.0, 3), f, 4, std::vector<MaeScoring>{{"input", "mahalanobis"}}); },
      "needs every patch scored");
}

}  // namespace
}  // namespace skyear
