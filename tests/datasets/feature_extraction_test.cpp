// Tests for datasets/feature_extraction: a file streamed into the feature store gives the
// store of the whole-file computation (read it all, resample it in one go, cut it), whatever
// the block size; what the stream holds at once does not grow with the file.
#include "datasets/feature_extraction.h"

#include <gtest/gtest.h>

#include <cmath>

#include "audio/audio_file.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

// The whole-file computation `skyear features --input` made before it streamed.
FeatureStore WholeFileFeatures(const LogMel& frontend, const fs::path& input, int channel, double hop_seconds) {
  const FrontendOptions& f = frontend.options();
  const AudioBuffer audio = ReadAudio(input);
  const std::vector<float> mono = channel < 0 ? DownmixToMono(audio) : ExtractChannel(audio, channel);
  const std::vector<float> wave = Resample(mono, 1, audio.sample_rate, f.stft.sample_rate);
  const int64_t clip = f.ClipSamples();
  const int64_t hop = hop_seconds > 0 ? static_cast<int64_t>(std::llround(hop_seconds * f.stft.sample_rate)) : clip;
  FeatureStore store;
  store.frontend = f;
  NormStats stats;
  for (int64_t start = 0; start + clip <= static_cast<int64_t>(wave.size()); start += hop) {
    const size_t at = store.logmel.size();
    store.logmel.resize(at + store.clip_values());
    frontend.ComputeClip(wave.data() + start, store.logmel.data() + at);
    stats.Add(store.logmel.data() + at, store.clip_values());
    store.clip_index.push_back(store.clips++);
  }
  store.norm_mean = stats.mean();
  store.norm_std = stats.std();
  return store;
}

// Noise with a tone and a level that changes along the file, so clips differ.
fs::path WriteTestFile(const fs::path& path, int rate, int channels, double seconds, uint64_t seed) {
  Rng rng(seed);
  AudioBuffer a;
  a.sample_rate = rate;
  a.channels = channels;
  const int64_t frames = static_cast<int64_t>(seconds * rate);
  a.samples.resize(static_cast<size_t>(frames * channels));
  for (int64_t i = 0; i < frames; ++i) {
    const double level = 0.05 + 0.2 * (0.5 + 0.5 * std::sin(2 * M_PI * 0.3 * i / rate));
    for (int c = 0; c < channels; ++c)
      a.samples[i * channels + c] = static_cast<float>(level * (0.5 * rng.Normal() + std::sin(2 * M_PI * (300.0 + 200 * c) * i / rate)) * 0.3);
  }
  WriteAudio(path, a);
  return path;
}

struct Case {
  int rate, channels, channel;
  double hop;
};

TEST(FeatureExtractionTest, AStreamedStoreIsTheWholeFileStoreForRandomBlockSizes) {
  test::TempDir dir;
  const FrontendOptions options;
  const LogMel frontend(options);
  Rng rng(7);
  const Case cases[] = {{48000, 2, -1, 0.0}, {44100, 3, 1, 0.5}, {16000, 1, -1, 0.25}, {8000, 1, 0, 2.0}, {22050, 2, -1, 0.96}};
  int n = 0;
  for (const Case& c : cases) {
    const double seconds = rng.Uniform(3.0, 12.0);
    const fs::path wav = WriteTestFile(dir / ("in" + std::to_string(n) + ".wav"), c.rate, c.channels, seconds, 100 + n);
    const FeatureStore want = WholeFileFeatures(frontend, wav, c.channel, c.hop);
    ASSERT_GT(want.clips, 0);
    // A random split of the file into blocks, from one frame to more than the whole file.
    for (const int64_t block : {int64_t{1} + static_cast<int64_t>(rng.Below(5000)), int64_t{1} + static_cast<int64_t>(rng.Below(100000)),
                                int64_t{977}, AudioClipStream::kDefaultBlockFrames, int64_t{10'000'000}}) {
      const std::string what = wav.filename().string() + " at " + std::to_string(c.rate) + " Hz, " +
                               std::to_string(c.channels) + " ch, channel " + std::to_string(c.channel) + ", hop " +
                               std::to_string(c.hop) + ", blocks of " + std::to_string(block);
      const fs::path out = dir / ("out" + std::to_string(n) + "_" + std::to_string(block) + ".h5");
      const AudioFeatureSummary s =
          WriteFeaturesFromAudioFile(frontend, wav, c.channel, c.hop, out, "{\"case\": 1}", 1 + static_cast<int>(rng.Below(3)), block);
      const FeatureStore got = ReadFeatureStore(out);
      ASSERT_EQ(got.clips, want.clips) << what;
      EXPECT_EQ(s.clips, want.clips) << what;
      ASSERT_EQ(got.logmel.size(), want.logmel.size()) << what;
      double worst = 0;
      for (size_t i = 0; i < want.logmel.size(); ++i) worst = std::max(worst, std::fabs(static_cast<double>(got.logmel[i]) - want.logmel[i]));
      EXPECT_LE(worst, 1e-4) << what << ": largest difference " << worst << " dB";
      EXPECT_EQ(got.clip_index, want.clip_index) << what;
      EXPECT_NEAR(got.norm_mean, want.norm_mean, 1e-6 * std::max(1.0, std::fabs(want.norm_mean))) << what;
      EXPECT_NEAR(got.norm_std, want.norm_std, 1e-6 * want.norm_std) << what;
      EXPECT_DOUBLE_EQ(s.norm_mean, got.norm_mean) << what;
      EXPECT_EQ(got.provenance_json, "{\"case\": 1}");
      EXPECT_EQ(got.frontend.stft.sample_rate, options.stft.sample_rate);
      EXPECT_EQ(got.frontend.n_frames, options.n_frames);
      EXPECT_EQ(got.frontend.mel.mel_scale, options.mel.mel_scale);
      EXPECT_DOUBLE_EQ(got.frontend.mel.f_max, options.mel.ResolvedFMax(options.stft.sample_rate));
    }
    ++n;
  }
}

// Bounded memory as the block logic gives it: the stream holds at most one clip, one block's
// resampled output and libsoxr's latency at once, whether the file lasts 10 s or 60 s.
TEST(FeatureExtractionTest, WhatTheStreamHoldsDoesNotGrowWithTheFile) {
  test::TempDir dir;
  const FrontendOptions options;
  const int64_t block = 4096;
  int64_t held[2] = {0, 0};
  int k = 0;
  for (const double seconds : {10.0, 60.0}) {
    const fs::path wav = WriteTestFile(dir / ("long" + std::to_string(k) + ".wav"), 48000, 2, seconds, 3);
    AudioClipStream stream(options, wav, -1, 0.0, block);
    std::vector<float> clips;
    int64_t total = 0;
    Rng rng(k);
    for (;;) {
      clips.clear();
      const int64_t n = stream.Next(1 + static_cast<int64_t>(rng.Below(8)), &clips);
      if (n == 0) break;
      EXPECT_EQ(static_cast<int64_t>(clips.size()), n * stream.clip_samples());
      total += n;
    }
    EXPECT_EQ(total, static_cast<int64_t>(seconds * 16000) / stream.clip_samples());
    EXPECT_EQ(stream.frames_read(), static_cast<int64_t>(seconds * 48000));
    held[k++] = stream.max_samples_held();
  }
  const int64_t clip = FrontendOptions().ClipSamples();
  const int64_t bound = clip + block * 16000 / 48000 + 8192;  // 8192: libsoxr's latency and flush, generously
  EXPECT_LE(held[0], bound);
  EXPECT_LE(held[1], bound);
  EXPECT_LE(held[1], held[0] + block) << "60 s held " << held[1] << " samples, 10 s " << held[0];
}

TEST(FeatureExtractionTest, ShortFilesAndMissingChannelsAreInputErrorsThatLeaveNoStore) {
  test::TempDir dir;
  const LogMel frontend{FrontendOptions()};
  const fs::path shortwav = WriteTestFile(dir / "short.wav", 16000, 1, 0.5, 1);
  test::ExpectThrowNaming<InputError>(
      [&] { WriteFeaturesFromAudioFile(frontend, shortwav, -1, 0.0, dir / "short.h5", "{}", 1); },
      {"short.wav", "shorter than one clip"});
  EXPECT_FALSE(fs::exists(dir / "short.h5"));
  const fs::path stereo = WriteTestFile(dir / "stereo.wav", 16000, 2, 2.0, 1);
  test::ExpectThrowNaming<InputError>(
      [&] { WriteFeaturesFromAudioFile(frontend, stereo, 2, 0.0, dir / "stereo.h5", "{}", 1); },
      {"stereo.wav", "channel 2 requested, the audio has 2"});
  EXPECT_FALSE(fs::exists(dir / "stereo.h5"));
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) files += e.path().extension() != ".wav";
  EXPECT_EQ(files, 0) << "no temporary file left";
}

// The writer holds at most one chunk of clips before it writes them.
TEST(FeatureExtractionTest, TheStoreWriterWritesInChunksAndReadsBackAsOneStore) {
  test::TempDir dir;
  FrontendOptions f;
  FeatureStoreWriter writer(dir / "w.h5", f);
  EXPECT_GE(writer.chunk_clips(), 1);
  EXPECT_LE(writer.chunk_clips() * f.mel.n_mels * f.n_frames * 4, 512 << 10);
  const int64_t values = static_cast<int64_t>(f.mel.n_mels) * f.n_frames;
  const int64_t clips = 3 * writer.chunk_clips() + 5;
  std::vector<float> logmel(static_cast<size_t>(clips * values));
  std::vector<int64_t> index(static_cast<size_t>(clips));
  for (size_t i = 0; i < logmel.size(); ++i) logmel[i] = static_cast<float>(i % 1000) * 0.5f - 100.0f;
  for (int64_t i = 0; i < clips; ++i) index[i] = 1000 + i;
  int64_t at = 0;
  for (const int64_t n : {int64_t{1}, writer.chunk_clips() + 3, int64_t{0}, clips - writer.chunk_clips() - 4}) {
    writer.Append(logmel.data() + at * values, index.data() + at, n);
    at += n;
    EXPECT_EQ(writer.clips(), at);
  }
  EXPECT_FALSE(fs::exists(dir / "w.h5")) << "nothing under the final name before Finish";
  writer.Finish(-20.0, 7.5, "{\"x\":2}");
  const FeatureStore r = ReadFeatureStore(dir / "w.h5");
  EXPECT_EQ(r.clips, clips);
  EXPECT_EQ(r.logmel, logmel);
  EXPECT_EQ(r.clip_index, index);
  EXPECT_DOUBLE_EQ(r.norm_mean, -20.0);
  EXPECT_DOUBLE_EQ(r.norm_std, 7.5);
  EXPECT_EQ(r.provenance_json, "{\"x\":2}");
}

}  // namespace
}  // namespace skyear
