// Tests for audio/audio_file: round trips, and hostile files rejected with the file named.
#include "audio/audio_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "core/error.h"
#include "tests/test_util.h"

namespace skyear {
namespace {
namespace fs = std::filesystem;

AudioBuffer Sine(int sr, int channels, double seconds) {
  AudioBuffer a;
  a.sample_rate = sr;
  a.channels = channels;
  const int64_t n = static_cast<int64_t>(seconds * sr);
  for (int64_t i = 0; i < n; ++i)
    for (int c = 0; c < channels; ++c) a.samples.push_back(static_cast<float>(0.5 * std::sin(0.01 * i * (c + 1))));
  return a;
}

std::string ReadErrorOf(const fs::path& p) {
  try {
    ReadAudio(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(AudioFileTest, FloatWavRoundTripIsExact) {
  test::TempDir dir;
  const AudioBuffer a = Sine(22050, 3, 0.2);
  WriteAudio(dir / "a.wav", a);
  const AudioBuffer b = ReadAudio(dir / "a.wav");
  EXPECT_EQ(b.sample_rate, 22050);
  EXPECT_EQ(b.channels, 3);
  EXPECT_EQ(b.samples, a.samples);
  const AudioInfo info = ProbeAudio(dir / "a.wav");
  EXPECT_EQ(info.frames, a.frames());
  EXPECT_NE(info.format.find("WAV"), std::string::npos);
}

TEST(AudioFileTest, FlacAndPcm16RoundTripWithinQuantisation) {
  test::TempDir dir;
  const AudioBuffer a = Sine(16000, 1, 0.1);
  WriteAudio(dir / "a.flac", a, SampleEncoding::kPcm16);
  WriteAudio(dir / "a16.wav", a, SampleEncoding::kPcm16);
  for (const char* name : {"a.flac", "a16.wav"}) {
    const AudioBuffer b = ReadAudio(dir / name);
    ASSERT_EQ(b.samples.size(), a.samples.size()) << name;
    for (size_t i = 0; i < a.samples.size(); ++i) ASSERT_NEAR(b.samples[i], a.samples[i], 1.0 / 32768 + 1e-7) << name;
  }
}

TEST(AudioFileTest, DownmixAndChannelSelection) {
  AudioBuffer a;
  a.sample_rate = 8000;
  a.channels = 2;
  a.samples = {1.0f, 0.0f, 0.5f, -0.5f};
  EXPECT_EQ(DownmixToMono(a), (std::vector<float>{0.5f, 0.0f}));
  EXPECT_EQ(ExtractChannel(a, 1), (std::vector<float>{0.0f, -0.5f}));
  EXPECT_THROW(ExtractChannel(a, 2), InputError);
}

TEST(AudioFileTest, MissingFile) {
  EXPECT_NE(ReadErrorOf("/nonexistent/x.wav").find("/nonexistent/x.wav: no such file"), std::string::npos);
}

TEST(AudioFileTest, EmptyFile) {
  test::TempDir dir;
  test::WriteBytes(dir / "empty.wav", "");
  EXPECT_NE(ReadErrorOf(dir / "empty.wav").find("empty.wav: empty file"), std::string::npos);
}

TEST(AudioFileTest, TextFileNamedWav) {
  test::TempDir dir;
  test::WriteBytes(dir / "notes.wav", "these are my field notes, not audio\n");
  const std::string e = ReadErrorOf(dir / "notes.wav");
  EXPECT_NE(e.find("notes.wav: not a readable audio file"), std::string::npos) << e;
}

TEST(AudioFileTest, TruncatedHeader) {
  test::TempDir dir;
  WriteAudio(dir / "ok.wav", Sine(16000, 1, 0.1), SampleEncoding::kPcm16);
  std::ifstream in(dir / "ok.wav", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  test::WriteBytes(dir / "trunc.wav", bytes.substr(0, 20));  // RIFF header cut inside the fmt chunk
  const std::string e = ReadErrorOf(dir / "trunc.wav");
  EXPECT_NE(e.find("trunc.wav"), std::string::npos) << e;
  EXPECT_FALSE(e.empty());
}

TEST(AudioFileTest, HeaderWithoutData) {
  test::TempDir dir;
  WriteAudio(dir / "ok.wav", Sine(16000, 1, 0.1), SampleEncoding::kPcm16);
  std::ifstream in(dir / "ok.wav", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  test::WriteBytes(dir / "nodata.wav", bytes.substr(0, 44));  // complete header, no samples
  const std::string e = ReadErrorOf(dir / "nodata.wav");
  EXPECT_NE(e.find("nodata.wav"), std::string::npos) << e;
  EXPECT_FALSE(e.empty());
}

TEST(AudioFileTest, NanSamplesAreRejectedWithTheirPosition) {
  test::TempDir dir;
  AudioBuffer a = Sine(16000, 2, 0.01);
  a.samples[2 * 37 + 1] = std::numeric_limits<float>::quiet_NaN();
  WriteAudio(dir / "nan.wav", a);
  const std::string e = ReadErrorOf(dir / "nan.wav");
  EXPECT_NE(e.find("nan.wav: sample 37 channel 1 is NaN or infinite"), std::string::npos) << e;
}

TEST(AudioFileTest, UnsupportedOutputExtensionWritesNothing) {
  test::TempDir dir;
  EXPECT_THROW(WriteAudio(dir / "a.mp4", Sine(16000, 1, 0.01)), OutputError);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

}  // namespace
}  // namespace skyear
