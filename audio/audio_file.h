// Decoding and encoding audio files with libsndfile (WAV, FLAC, OGG, AIFF, ...), to and from
// float32 samples of any channel count.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace skyear {

struct AudioBuffer {
  int sample_rate = 0;
  int channels = 0;
  std::vector<float> samples;  // interleaved, frames * channels
  int64_t frames() const { return channels > 0 ? static_cast<int64_t>(samples.size()) / channels : 0; }
  double seconds() const { return sample_rate > 0 ? static_cast<double>(frames()) / sample_rate : 0.0; }
};

struct AudioInfo {
  int sample_rate = 0;
  int channels = 0;
  int64_t frames = 0;
  std::string format;  // e.g. "WAV PCM_16"
};

// What a header may claim and still be read: wider than any recorder or codec, narrow enough
// that sizes and resampling work derived from it stay bounded.
inline constexpr int kMinSampleRate = 1000, kMaxSampleRate = 768000, kMaxChannels = 256;

// Header only. Throws InputError naming the file when it is missing or not decodable.
AudioInfo ProbeAudio(const std::filesystem::path& path);

// Whole file as float32 in [-1, 1] for PCM. Throws InputError naming the file when it is
// missing, not decodable, empty (no frames), claims a sample rate or channel count outside the
// limits above, or holds NaN/Inf samples. A file shorter than its header promises (a truncated
// recording) is read as far as it goes, with a warning naming the file and both lengths.
AudioBuffer ReadAudio(const std::filesystem::path& path);

// Reads a file in chunks, for streams longer than memory should hold (`skyear detect`).
// Same checks as ReadAudio, applied to each chunk as it is read.
class AudioReader {
 public:
  explicit AudioReader(const std::filesystem::path& path);
  ~AudioReader();
  AudioReader(const AudioReader&) = delete;
  AudioReader& operator=(const AudioReader&) = delete;
  const AudioInfo& info() const { return info_; }
  // Up to `frames` more frames, interleaved, into `out` (resized); 0 at the end.
  int64_t Read(int64_t frames, std::vector<float>* out);

 private:
  std::filesystem::path path_;
  AudioInfo info_;
  void* file_ = nullptr;  // SNDFILE*
  int64_t position_ = 0;
  bool warned_truncated_ = false;
};

// Sample encodings for WriteAudio.
enum class SampleEncoding { kFloat32, kPcm16, kPcm24 };

// Writes WAV or FLAC (by extension) atomically: temporary file, then rename. FLAC supports
// only PCM encodings. Throws OutputError.
void WriteAudio(const std::filesystem::path& path, const AudioBuffer& audio,
                SampleEncoding encoding = SampleEncoding::kFloat32);

// One channel of an interleaved buffer.
std::vector<float> ExtractChannel(const AudioBuffer& audio, int channel);

// Mean over channels (for mono corpora made from multi-channel recordings).
std::vector<float> DownmixToMono(const AudioBuffer& audio);

}  // namespace skyear
