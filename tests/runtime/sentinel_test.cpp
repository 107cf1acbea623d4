// Tests for runtime/sentinel with a tiny exported model: streaming equals offline for
// random-size chunks (at the model rate and through the resampler), window scores equal the
// model's score of each clip, triggers obey the threshold, refractory period and k-of-n
// confirmation, memory stays flat, Reset starts over; a model calibrated on 2 of 3 triggers only
// where the newest window is above D_th; a model calibrated on the adaptive
// score triggers on it.
#include "runtime/sentinel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "audio/audio_file.h"
#include "core/error.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

class SentinelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const std::string skyear = test::SkyearBinary().string() + " --threads 1 --log-level warn ";
    const std::string cfg = (test::SourceDir() / "configs" / "default.yaml").string();
    const std::string corpus = (dir_->path() / "c" / "manifest.csv").string(), run = (dir_->path() / "run").string();
    // A second calibration of the same weights into dir/<name>/calib.json, and its export.
    auto calibrate_as = [&](const std::string& name, const std::string& sets) {
      return skyear + "calibrate --checkpoint " + run + " --config " + cfg + " --manifest " + corpus +
             " --set calibrate.victims_per_height=2 --set calibrate.victim_free=4 " + sets + " --out " +
             (dir_->path() / name / "calib.json").string();
    };
    auto export_as = [&](const std::string& name, const std::string& model) {
      return skyear + "export --checkpoint " + run + " --calibration " + (dir_->path() / name / "calib.json").string() +
             " --out " + (dir_->path() / model).string();
    };
    for (const std::string& cmd :
         {skyear + "synth-corpus --seconds 24 --out " + (dir_->path() / "c").string(),
          skyear + "train --config " + cfg + " --manifest " + corpus + " --scenario desert --model tiny --epochs 1 --seed 4"
                   " --set train.samples_per_epoch=64 --set train.batch_size=32 --set train.validation_samples=32"
                   " --set train.warmup_epochs=1 --out " + run,
          skyear + "calibrate --checkpoint " + run + " --config " + cfg + " --manifest " + corpus +
                   " --set calibrate.victims_per_height=2 --set calibrate.victim_free=4 --set calibrate.adaptive_modes=[none]"
                   " --set calibrate.confirm=[1/1]",
          skyear + "export --checkpoint " + run + " --out " + (dir_->path() / "m.pt").string(),
          // The same weights with a threshold on the background-adaptive score,
          calibrate_as("cfar", "--set calibrate.adaptive_modes=[cfar] --set calibrate.confirm=[1/1]"),
          export_as("cfar", "m_cfar.pt"),
          // on 2 of 3 (the second largest of the last three D_re),
          calibrate_as("two_of_three", "--set calibrate.adaptive_modes=[none] --set calibrate.confirm=[2/3]"),
          export_as("two_of_three", "m_2of3.pt"),
          // and calibrated on clips every 0.25 s instead of 0.5 s.
          calibrate_as("hop_quarter",
                       "--set calibrate.adaptive_modes=[none] --set calibrate.confirm=[1/1] --set calibrate.hop_seconds=0.25"),
          export_as("hop_quarter", "m_hop_quarter.pt")}) {
      const auto r = test::RunCommand(cmd);
      ASSERT_EQ(r.exit_code, 0) << cmd << "\n" << r.output;
    }
    model_ = new ExportedModel(ExportedModel::Load(dir_->path() / "m.pt"));
  }
  static void TearDownTestSuite() {
    delete model_;
    delete dir_;
  }

  // Noise with bursts, so scores vary.
  static std::vector<float> Audio(int rate, double seconds, uint64_t seed) {
    Rng rng(seed);
    std::vector<float> x(static_cast<size_t>(rate * seconds));
    for (size_t i = 0; i < x.size(); ++i) {
      const double t = static_cast<double>(i) / rate;
      const double burst = std::fmod(t, 3.0) < 0.7 ? 0.2 * std::sin(2 * M_PI * (600 + 300 * std::sin(3 * t)) * t) : 0.0;
      x[i] = static_cast<float>(0.02 * (rng.Uniform() - 0.5) + burst);
    }
    return x;
  }

  // Every window of the stream, as a caller collects them from Decode.
  static std::vector<SentinelWindow> Windows(Sentinel& s, int rate, const std::vector<float>& x, uint64_t chunk_seed) {
    s.Reset();
    std::vector<SentinelWindow> windows;
    Rng rng(chunk_seed);
    for (size_t i = 0; i < x.size();) {
      const size_t n = chunk_seed == 0 ? x.size() : std::min<size_t>(x.size() - i, 1 + rng.Below(9000));
      s.AcceptWaveform(rate, x.data() + i, static_cast<int64_t>(n));
      if (rng.Below(2)) s.Decode(&windows);  // decode at random moments, or let windows pile up
      i += n;
    }
    s.InputFinished();
    s.Decode(&windows);
    EXPECT_EQ(s.windows_scored(), static_cast<int64_t>(windows.size()));
    return windows;
  }

  static std::vector<double> Scores(Sentinel& s, int rate, const std::vector<float>& x, uint64_t chunk_seed) {
    std::vector<double> out;
    for (const auto& w : Windows(s, rate, x, chunk_seed)) out.push_back(w.d_re);
    return out;
  }

  static test::TempDir* dir_;
  static ExportedModel* model_;
};
test::TempDir* SentinelTest::dir_ = nullptr;
ExportedModel* SentinelTest::model_ = nullptr;

TEST_F(SentinelTest, StreamingEqualsOfflineForRandomChunks) {
  Sentinel s(*model_, SentinelOptions{});
  for (int rate : {16000, 48000}) {
    const auto x = Audio(rate, 10.0, 3);
    const auto offline = Scores(s, rate, x, 0);
    ASSERT_GE(offline.size(), 17u) << rate;
    for (uint64_t seed : {1, 2, 3}) EXPECT_EQ(Scores(s, rate, x, seed), offline) << "rate " << rate << ", chunking " << seed;
  }
}

TEST_F(SentinelTest, WindowScoresAreTheModelsScoresOfEachClip) {
  Sentinel s(*model_, SentinelOptions{});
  const auto x = Audio(16000, 6.0, 5);
  const auto scores = Scores(s, 16000, x, 7);
  const LogMel frontend(model_->metadata().frontend);
  ASSERT_EQ(static_cast<int64_t>(scores.size()), 1 + (static_cast<int64_t>(x.size()) - s.clip_samples()) / s.hop_samples());
  for (size_t w = 0; w < scores.size(); ++w) {
    torch::Tensor clip = torch::empty({1, 64, 96});
    frontend.ComputeClip(x.data() + w * s.hop_samples(), clip.data_ptr<float>());
    EXPECT_NEAR(scores[w], model_->Score(clip)[0].item<double>(), 1e-6) << w;
  }
}

TEST_F(SentinelTest, ClipsFollowTheHopTheModelWasCalibratedAtUnlessTheOptionsSayOtherwise) {
  EXPECT_EQ(model_->metadata().calibration_hop_seconds, 0.5);  // configs/default.yaml's calibrate.hop_seconds
  EXPECT_EQ(Sentinel(*model_, SentinelOptions{}).hop_samples(), 8000);
  ExportedModel quarter = ExportedModel::Load(dir_->path() / "m_hop_quarter.pt");
  EXPECT_EQ(quarter.metadata().calibration_hop_seconds, 0.25);
  Sentinel s(quarter, SentinelOptions{});
  EXPECT_EQ(s.hop_seconds(), 0.25);
  EXPECT_EQ(s.hop_samples(), 4000);
  const auto x = Audio(16000, 6.0, 5);
  const auto scores = Scores(s, 16000, x, 7);
  EXPECT_EQ(static_cast<int64_t>(scores.size()), 1 + (static_cast<int64_t>(x.size()) - s.clip_samples()) / 4000);
  SentinelOptions half;
  half.hop_seconds = 0.5;  // allowed, with a warning: D_th's rate was measured at 0.25 s
  EXPECT_EQ(Sentinel(quarter, half).hop_samples(), 8000);
  for (double bad : {-1.0, 1e-6}) {
    half.hop_seconds = bad;
    EXPECT_THROW(Sentinel(quarter, half), ConfigError) << bad;
  }
}

TEST_F(SentinelTest, TriggersObeyThresholdRefractoryAndConfirmation) {
  const auto x = Audio(16000, 30.0, 9);
  SentinelOptions probe;
  Sentinel p(*model_, probe);
  auto scores = Scores(p, 16000, x, 0);
  std::vector<double> sorted = scores;
  std::sort(sorted.begin(), sorted.end());
  SentinelOptions o;
  o.threshold = sorted[sorted.size() / 2];  // half the windows exceed it
  o.refractory_seconds = 3.0;
  o.confirm_k = 2;
  o.confirm_n = 3;
  Sentinel s(*model_, o);
  EXPECT_DOUBLE_EQ(s.threshold(), o.threshold);
  s.AcceptWaveform(16000, x.data(), static_cast<int64_t>(x.size()));
  const auto triggers = s.Decode();
  ASSERT_GE(triggers.size(), 2u);
  for (size_t i = 0; i < triggers.size(); ++i) {
    const auto& t = triggers[i];
    EXPECT_GT(t.d_re, o.threshold);
    EXPECT_DOUBLE_EQ(t.t_trig, t.clip_end_s);
    int above = 0;
    for (int64_t w = std::max<int64_t>(0, t.window - 2); w <= t.window; ++w) {
      above += scores[w] > o.threshold;
    }
    EXPECT_GE(above, 2) << "window " << t.window;
    if (i > 0) {
      EXPECT_GE(t.t_trig - triggers[i - 1].t_trig, 3.0 - 1e-9);
    }
  }
  EXPECT_DOUBLE_EQ(Sentinel(*model_, SentinelOptions{}).threshold(), model_->metadata().threshold);
  o.confirm_k = 4;
  EXPECT_THROW(Sentinel(*model_, o), ConfigError);
}

// A model calibrated on the CFAR score: the Sentinel compares D_th with the adaptive score of
// each window's D_re (runtime/adaptive_score.h, tested there against hand-computed values),
// is not armed for the warm-up, and does not depend on the chunking.
TEST_F(SentinelTest, AnAdaptiveModelComparesItsThresholdWithTheCfarScore) {
  ExportedModel cfar = ExportedModel::Load(dir_->path() / "m_cfar.pt");
  ASSERT_EQ(cfar.metadata().adaptive.mode, "cfar");
  EXPECT_EQ(model_->metadata().adaptive.mode, "none");
  const auto x = Audio(16000, 30.0, 9);
  Sentinel s(cfar, SentinelOptions{});
  std::vector<double> d_re, score;
  for (const auto& w : Windows(s, 16000, x, 5)) d_re.push_back(w.d_re), score.push_back(w.score);
  EXPECT_EQ(score, AdaptScores({}, d_re, cfar.metadata().adaptive));
  const int warmup = cfar.metadata().adaptive.warmup_windows();
  ASSERT_GT(static_cast<int>(score.size()), warmup + 10);
  for (int w = 0; w < warmup; ++w) EXPECT_TRUE(std::isinf(score[w]) && score[w] < 0) << w;
  // A threshold that half the armed windows exceed: every trigger is such a window.
  std::vector<double> armed(score.begin() + warmup, score.end());
  std::sort(armed.begin(), armed.end());
  SentinelOptions o;
  o.threshold = std::max(1e-3, armed[armed.size() / 2]);
  Sentinel t(cfar, o);
  t.AcceptWaveform(16000, x.data(), static_cast<int64_t>(x.size()));
  const auto triggers = t.Decode();
  ASSERT_GE(triggers.size(), 1u);
  for (const auto& tr : triggers) {
    EXPECT_GT(tr.score, o.threshold);
    EXPECT_GE(tr.window, warmup);
    EXPECT_DOUBLE_EQ(tr.score, score[tr.window]);
  }
}

// A model calibrated on 2 of 3: the window score is the second largest of the last three D_re,
// which stays above D_th for a window after a call ends. A trigger also needs the newest
// window's own D_re above D_th, so none fires on the window after a call (with no refractory
// time, every other crossing of the score still triggers).
TEST_F(SentinelTest, ATwoOfThreeModelTriggersOnlyWhereTheNewestWindowIsAbove) {
  ExportedModel model = ExportedModel::Load(dir_->path() / "m_2of3.pt");
  ASSERT_EQ(model.metadata().adaptive.confirm_k, 2);
  ASSERT_EQ(model.metadata().adaptive.confirm_n, 3);
  const auto x = Audio(16000, 30.0, 9);
  Sentinel probe(model, SentinelOptions{});
  const auto windows = Windows(probe, 16000, x, 0);
  std::vector<double> d_re, score;
  for (const auto& w : windows) d_re.push_back(w.d_re), score.push_back(w.score);
  EXPECT_EQ(score, AdaptScores({}, d_re, model.metadata().adaptive));
  std::vector<double> sorted(d_re.begin() + 2, d_re.end());
  std::sort(sorted.begin(), sorted.end());
  SentinelOptions o;
  o.threshold = sorted[sorted.size() / 2];
  o.refractory_seconds = 0;
  Sentinel s(model, o);
  s.AcceptWaveform(16000, x.data(), static_cast<int64_t>(x.size()));
  const auto triggers = s.Decode();
  std::vector<int64_t> fired;
  for (const auto& t : triggers) fired.push_back(t.window);
  std::vector<int64_t> expected;
  int score_only = 0;  // windows whose 2-of-3 score is above D_th but whose own D_re is not
  for (size_t w = 0; w < score.size(); ++w) {
    if (!(score[w] > o.threshold)) continue;
    if (d_re[w] > o.threshold) expected.push_back(static_cast<int64_t>(w));
    else ++score_only;
  }
  EXPECT_EQ(fired, expected);
  EXPECT_GE(score_only, 1) << "the audio must hold a window where the two rules differ";
  for (const auto& t : triggers) EXPECT_GT(t.score, o.threshold);
}

// `skyear detect` on a 1-sample WAV said exit 0 with zero windows.
TEST_F(SentinelTest, DetectOnAudioShorterThanOneClipIsAnError) {
  AudioBuffer one;
  one.sample_rate = 16000;
  one.channels = 1;
  one.samples = {0.1f};
  WriteAudio(dir_->path() / "one.wav", one);
  const auto r = test::RunCommand(test::SkyearBinary().string() + " detect --model " + (dir_->path() / "m.pt").string() +
                                  " --input " + (dir_->path() / "one.wav").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("one.wav: 1 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("is shorter than one clip of the model"), std::string::npos) << r.output;
}

TEST_F(SentinelTest, MemoryStaysFlatWithStreamLength) {
  Sentinel s(*model_, SentinelOptions{});
  const auto x = Audio(48000, 5.0, 11);
  int64_t most = 0;
  for (int rep = 0; rep < 12; ++rep) {  // a minute of audio
    for (size_t i = 0; i < x.size(); i += 4800) {
      s.AcceptWaveform(48000, x.data() + i, std::min<int64_t>(4800, x.size() - i));
      s.Decode();
      most = std::max(most, s.buffered_samples());
    }
  }
  EXPECT_NEAR(s.seconds_accepted(), 60.0, 0.05);
  EXPECT_LE(most, s.clip_samples() + s.hop_samples() + 1600 + 64);
  EXPECT_THROW(s.AcceptWaveform(44100, x.data(), 10), InputError);  // the rate may not change within a stream
}

}  // namespace
}  // namespace skyear
