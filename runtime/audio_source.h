// Where the onboard chain's audio comes from: a recording, raw interleaved PCM on a file
// descriptor (standard input, a pipe from the drone's audio service), or an ALSA capture
// device. Every source gives float frames at its own rate and channel count; the caller
// checks them against the array config. Read() blocks until it has the frames or the
// stream ends, so a live source paces the whole chain.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace skyear {

class AudioSource {
 public:
  virtual ~AudioSource() = default;
  virtual int sample_rate() const = 0;
  virtual int channels() const = 0;
  // Up to `frames` frames, interleaved, into `out` (resized); 0 once the stream has ended.
  virtual int64_t Read(int64_t frames, std::vector<float>* out) = 0;
  // What it reads, for logs and the run summary: "file x.wav", "stdin (s16le, 7 ch at 48000 Hz)".
  virtual std::string Describe() const = 0;
  // Bytes of an incomplete last frame a raw stream ended with (dropped, and warned about).
  virtual int64_t truncated_bytes() const { return 0; }
  // Capture overruns (ALSA): the frames lost are replaced by silence so the stream's clock
  // stays the pose log's; how many were.
  virtual int64_t lost_frames() const { return 0; }
};

// A WAV/FLAC file through AudioReader (its checks: a truncated file is read as far as it goes
// with a warning naming both lengths; a NaN sample is an InputError naming it).
std::unique_ptr<AudioSource> OpenAudioFile(const std::filesystem::path& path);

enum class PcmFormat { kS16Le, kF32Le };
// "s16le" or "f32le"; throws ConfigError naming `key` otherwise.
PcmFormat ParsePcmFormat(const std::string& text, const std::string& key);

// Raw interleaved little-endian PCM read from `fd` (0: standard input), which the source does
// not close. A stream that ends inside a frame keeps every whole frame, drops the partial one
// with a warning and says how many bytes in truncated_bytes(). f32le samples that are NaN or
// infinite are passed on (SearchPipeline replaces and counts them). Throws InputError naming
// `name` for a read error.
std::unique_ptr<AudioSource> OpenRawPcm(int fd, const std::string& name, int sample_rate, int channels, PcmFormat format);

// An ALSA capture device ("default", "hw:1,0", "plughw:1") at the given rate and channel
// count, 16-bit interleaved. Throws InputError naming the device and ALSA's reason when it
// cannot be opened or set up, and ConfigError when this build has no ALSA support.
std::unique_ptr<AudioSource> OpenAlsaCapture(const std::string& device, int sample_rate, int channels);
// Whether this build can capture from ALSA.
bool HaveAlsaCapture();

}  // namespace skyear
