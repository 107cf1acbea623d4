// Tests for audio/audio_file: round trips, and hostile files rejected with the file named.
#include "audio/audio_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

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

std::string WavBytes(const AudioBuffer& a, const test::TempDir& dir) {
  WriteAudio(dir / "src.wav", a, SampleEncoding::kPcm16);
  std::ifstream in(dir / "src.wav", std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

void PutLe32(std::string& bytes, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) bytes[at + k] = static_cast<char>((v >> (8 * k)) & 0xff);
}

// Collects what the default logger says while alive.
class LogCapture {
 public:
  LogCapture() : previous_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text_);
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("capture", sink));
  }
  ~LogCapture() { spdlog::set_default_logger(previous_); }
  std::string text() const { return text_.str(); }

 private:
  std::ostringstream text_;
  std::shared_ptr<spdlog::logger> previous_;
};

// A header claiming 1 Hz made resampling to the model's rate run for minutes; such rates and
// absurd channel counts are refused before anything is sized from them.
TEST(AudioFileTest, HeaderRatesAndChannelsOutsideTheLimitsAreRefused) {
  test::TempDir dir;
  std::string bytes = WavBytes(Sine(16000, 1, 0.05), dir);
  PutLe32(bytes, 24, 1);  // fmt sample rate
  PutLe32(bytes, 28, 2);  // byte rate
  test::WriteBytes(dir / "1hz.wav", bytes);
  const std::string e = ReadErrorOf(dir / "1hz.wav");
  EXPECT_NE(e.find("1hz.wav: header claims a sample rate of 1 Hz, expected 1000 to 768000 Hz"), std::string::npos) << e;
  EXPECT_THROW(ProbeAudio(dir / "1hz.wav"), InputError);
  EXPECT_THROW(AudioReader{dir / "1hz.wav"}, InputError);
}

// A data chunk claiming 2 GB in a 1.6 kB file: read as far as it goes (no allocation of the
// promise), with a warning naming the file and both lengths; same for a cut 7-channel file.
TEST(AudioFileTest, ADataChunkPromisingMoreThanTheFileIsReadWithAWarning) {
  test::TempDir dir;
  std::string bytes = WavBytes(Sine(16000, 1, 0.05), dir);  // 800 frames, data chunk size at byte 40
  PutLe32(bytes, 40, 0x7ffffff0u);
  test::WriteBytes(dir / "liar.wav", bytes);
  {
    LogCapture log;
    const AudioBuffer a = ReadAudio(dir / "liar.wav");
    EXPECT_EQ(a.frames(), 800);
    EXPECT_NE(log.text().find("liar.wav: truncated or mislabelled: the header disagrees with the file (data : 2147483632 "
                              "(should be 1600)); reading the 800 frames it holds (0.050 s)"),
              std::string::npos)
        << log.text();
  }
  const std::string seven = WavBytes(Sine(16000, 7, 0.1), dir);
  test::WriteBytes(dir / "cut7.wav", seven.substr(0, 44 + 7 * 2 * 600));  // 600 of 1600 frames
  LogCapture log;
  const AudioBuffer a = ReadAudio(dir / "cut7.wav");
  EXPECT_EQ(a.channels, 7);
  EXPECT_EQ(a.frames(), 600);
  EXPECT_NE(log.text().find("cut7.wav: truncated or mislabelled"), std::string::npos) << log.text();
  EXPECT_NE(log.text().find("data : 22400 (should be 8400)"), std::string::npos) << log.text();
  AudioReader reader(dir / "cut7.wav");  // what `skyear detect` and `run` stream through
  std::vector<float> chunk;
  int64_t total = 0;
  while (const int64_t got = reader.Read(256, &chunk)) total += got;
  EXPECT_EQ(total, 600);
  const std::string said = log.text();
  size_t warnings = 0;
  for (size_t at = said.find("cut7.wav: truncated"); at != std::string::npos; at = said.find("cut7.wav: truncated", at + 1)) ++warnings;
  EXPECT_EQ(warnings, 2u) << "once for ReadAudio, once for the streaming reader: " << said;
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
