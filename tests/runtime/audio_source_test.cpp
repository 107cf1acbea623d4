// Tests for runtime/audio_source: raw PCM from a pipe gives the same frames whatever the
// read sizes (s16le scaled by 1/32768, f32le bit-exact), a stream ending inside a frame
// keeps every whole frame and says how many bytes it dropped, bad formats and devices are
// named errors, and a file source reads the recording.
#include "runtime/audio_source.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <thread>

#include "audio/audio_file.h"
#include "core/error.h"
#include "core/rng.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

// Writes `bytes` into a pipe from another thread in random pieces; returns the read end.
struct Feeder {
  int fds[2];
  std::thread thread;
  explicit Feeder(std::string bytes, uint64_t seed) {
    EXPECT_EQ(::pipe(fds), 0);
    thread = std::thread([this, bytes = std::move(bytes), seed] {
      Rng rng(seed);
      for (size_t i = 0; i < bytes.size();) {
        const size_t n = std::min<size_t>(bytes.size() - i, 1 + rng.Below(5000));
        if (::write(fds[1], bytes.data() + i, n) != static_cast<ssize_t>(n)) break;
        i += n;
      }
      ::close(fds[1]);
    });
  }
  ~Feeder() {
    thread.join();
    ::close(fds[0]);
  }
};

std::vector<float> ReadAll(AudioSource& source, int64_t chunk) {
  std::vector<float> all, part;
  while (source.Read(chunk, &part) > 0) all.insert(all.end(), part.begin(), part.end());
  return all;
}

TEST(AudioSourceTest, RawS16AndF32FromAPipeGiveTheSameFramesWhateverTheReadSizes) {
  const int channels = 7, frames = 4801;
  std::string s16, f32;
  std::vector<float> expect16, expect32;
  Rng rng(3);
  for (int i = 0; i < frames * channels; ++i) {
    const int16_t v = static_cast<int16_t>(static_cast<int>(rng.Below(65536)) - 32768);
    s16.push_back(static_cast<char>(v & 0xff));
    s16.push_back(static_cast<char>((v >> 8) & 0xff));
    expect16.push_back(static_cast<float>(v) / 32768.0f);
    const float f = static_cast<float>(rng.Uniform() - 0.5);
    char b[4];
    std::memcpy(b, &f, 4);  // this machine is little-endian, as the format
    f32.append(b, 4);
    expect32.push_back(f);
  }
  for (uint64_t seed : {1, 2}) {
    {
      Feeder feed(s16, seed);
      auto source = OpenRawPcm(feed.fds[0], "stdin", 48000, channels, PcmFormat::kS16Le);
      EXPECT_EQ(ReadAll(*source, 1 + 997 * seed), expect16);
      EXPECT_EQ(source->truncated_bytes(), 0);
    }
    {
      Feeder feed(f32, seed);
      auto source = OpenRawPcm(feed.fds[0], "stdin", 48000, channels, PcmFormat::kF32Le);
      EXPECT_EQ(ReadAll(*source, 480), expect32);
    }
  }
}

TEST(AudioSourceTest, AStreamEndingInsideAFrameKeepsTheWholeFramesAndSaysWhatItDropped) {
  std::string bytes(7 * 2 * 100 + 5, '\0');  // 100 frames of 7 s16 samples, then 5 bytes of the next
  Feeder feed(bytes, 4);
  auto source = OpenRawPcm(feed.fds[0], "stdin", 48000, 7, PcmFormat::kS16Le);
  EXPECT_EQ(ReadAll(*source, 64).size(), 700u);
  EXPECT_EQ(source->truncated_bytes(), 5);
  EXPECT_NE(source->Describe().find("stdin (s16le, 7 ch at 48000 Hz)"), std::string::npos);
}

TEST(AudioSourceTest, BadFormatsAndDevicesAreNamedErrors) {
  test::ExpectThrowNaming<ConfigError>([] { ParsePcmFormat("s24le", "--format"); }, {"--format", "s16le or f32le", "s24le"});
  test::ExpectThrowNaming<ConfigError>([] { OpenRawPcm(0, "stdin", 48000, 0, PcmFormat::kS16Le); }, {"stdin", "0 channels"});
  test::ExpectThrowNaming<ConfigError>([] { OpenRawPcm(0, "stdin", 12, 7, PcmFormat::kS16Le); }, {"stdin", "sample rate 12 Hz"});
  if (HaveAlsaCapture())
    test::ExpectThrowNaming<InputError>([] { OpenAlsaCapture("hw:99,0", 48000, 7); }, {"ALSA device 'hw:99,0'", "failed"});
  else
    test::ExpectThrowNaming<ConfigError>([] { OpenAlsaCapture("default", 48000, 7); }, {"no ALSA capture", "libasound2-dev"});
}

TEST(AudioSourceTest, AFileSourceReadsTheRecording) {
  test::TempDir dir;
  AudioBuffer audio;
  audio.sample_rate = 16000;
  audio.channels = 2;
  for (int i = 0; i < 3200; ++i) audio.samples.push_back(static_cast<float>(std::sin(0.01 * i)) * 0.5f);
  WriteAudio(dir / "a.wav", audio);
  auto source = OpenAudioFile(dir / "a.wav");
  EXPECT_EQ(source->sample_rate(), 16000);
  EXPECT_EQ(source->channels(), 2);
  EXPECT_EQ(ReadAll(*source, 333), audio.samples);
}

}  // namespace
}  // namespace skyear
