// libsndfile decoding and encoding (see audio_file.h).
#include "audio/audio_file.h"

#include <sndfile.h>

#include <cmath>
#include <memory>
#include <sstream>

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/files.h"

namespace skyear {
namespace fs = std::filesystem;

namespace {

struct SndfileCloser {
  void operator()(SNDFILE* f) const { sf_close(f); }
};
using SndfilePtr = std::unique_ptr<SNDFILE, SndfileCloser>;

SndfilePtr OpenForRead(const fs::path& path, SF_INFO* info) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string() + ": no such file");
  if (fs::is_directory(path, ec)) throw InputError(path.string() + ": is a folder, expected an audio file");
  if (fs::file_size(path, ec) == 0) throw InputError(path.string() + ": empty file (0 bytes), expected audio");
  *info = SF_INFO{};
  SNDFILE* f = sf_open(path.c_str(), SFM_READ, info);
  if (!f) {
    throw InputError(path.string() + ": not a readable audio file (libsndfile: " + sf_strerror(nullptr) + ")");
  }
  // libsndfile trusts the file over a header that promises more (a cut recording) and says so
  // in its log as "(should be N)"; the user hears of it here instead of getting less audio
  // than they think.
  char log[4096] = {};
  sf_command(f, SFC_GET_LOG_INFO, log, sizeof log);
  std::istringstream lines(log);
  std::string discrepancies;
  for (std::string line; std::getline(lines, line);)
    if (line.find("should be") != std::string::npos) discrepancies += (discrepancies.empty() ? "" : "; ") + line;
  if (!discrepancies.empty())
    spdlog::warn("{}: truncated or mislabelled: the header disagrees with the file ({}); reading the {} frames it holds ({:.3f} s)",
                 path.string(), discrepancies, static_cast<int64_t>(info->frames),
                 info->samplerate > 0 ? static_cast<double>(info->frames) / info->samplerate : 0.0);
  return SndfilePtr(f);
}

std::string FormatName(int format) {
  SF_FORMAT_INFO fi{};
  fi.format = format & SF_FORMAT_TYPEMASK;
  std::string major = sf_command(nullptr, SFC_GET_FORMAT_INFO, &fi, sizeof(fi)) == 0 && fi.name ? fi.name : "?";
  fi = SF_FORMAT_INFO{};
  fi.format = format & SF_FORMAT_SUBMASK;
  std::string sub = sf_command(nullptr, SFC_GET_FORMAT_INFO, &fi, sizeof(fi)) == 0 && fi.name ? fi.name : "?";
  return major + " " + sub;
}

// The header's promises, checked before anything is sized from them. Rates outside what any
// microphone or codec records would make resampling to the model's rate unbounded work.
void CheckHeader(const fs::path& path, const SF_INFO& info) {
  if (info.frames <= 0) throw InputError(path.string() + ": no audio frames (truncated or empty data chunk)");
  if (info.channels <= 0 || info.channels > kMaxChannels)
    throw InputError(path.string() + ": header claims " + std::to_string(info.channels) + " channels, expected 1 to " +
                     std::to_string(kMaxChannels));
  if (info.samplerate < kMinSampleRate || info.samplerate > kMaxSampleRate)
    throw InputError(path.string() + ": header claims a sample rate of " + std::to_string(info.samplerate) +
                     " Hz, expected " + std::to_string(kMinSampleRate) + " to " + std::to_string(kMaxSampleRate) + " Hz");
}

}  // namespace

AudioInfo ProbeAudio(const fs::path& path) {
  SF_INFO info;
  auto f = OpenForRead(path, &info);
  CheckHeader(path, info);
  return AudioInfo{info.samplerate, info.channels, static_cast<int64_t>(info.frames), FormatName(info.format)};
}

AudioBuffer ReadAudio(const fs::path& path) {
  SF_INFO info;
  auto f = OpenForRead(path, &info);
  CheckHeader(path, info);
  AudioBuffer audio;
  audio.sample_rate = info.samplerate;
  audio.channels = info.channels;
  // Decoded in blocks, so a header that promises more frames than the file holds costs only
  // what really decodes (one reserve of the promise would be a bad_alloc or gigabytes).
  constexpr sf_count_t kBlock = 1 << 16;
  std::vector<float> block(static_cast<size_t>(kBlock) * info.channels);
  sf_count_t total = 0;
  for (;;) {
    const sf_count_t got = sf_readf_float(f.get(), block.data(), kBlock);
    if (got < 0) throw InputError(path.string() + ": cannot decode samples (" + sf_strerror(f.get()) + ")");
    if (got == 0) break;
    audio.samples.insert(audio.samples.end(), block.begin(), block.begin() + static_cast<std::ptrdiff_t>(got * info.channels));
    total += got;
    if (total >= info.frames) break;
  }
  if (total <= 0) throw InputError(path.string() + ": cannot decode samples (" + std::string(sf_strerror(f.get())) + ")");
  if (total < info.frames)
    spdlog::warn("{}: truncated: the header promises {} frames, the file holds {} ({:.3f} of {:.3f} s); using what it holds",
                 path.string(), static_cast<int64_t>(info.frames), static_cast<int64_t>(total),
                 static_cast<double>(total) / info.samplerate, static_cast<double>(info.frames) / info.samplerate);
  for (size_t i = 0; i < audio.samples.size(); ++i) {
    if (!std::isfinite(audio.samples[i])) {
      throw InputError(path.string() + ": sample " + std::to_string(i / info.channels) + " channel " +
                       std::to_string(i % info.channels) + " is NaN or infinite, expected finite samples");
    }
  }
  return audio;
}

AudioReader::AudioReader(const fs::path& path) : path_(path) {
  SF_INFO info;
  SndfilePtr f = OpenForRead(path, &info);
  CheckHeader(path, info);
  info_ = AudioInfo{info.samplerate, info.channels, static_cast<int64_t>(info.frames), FormatName(info.format)};
  file_ = f.release();
}

AudioReader::~AudioReader() {
  if (file_) sf_close(static_cast<SNDFILE*>(file_));
}

int64_t AudioReader::Read(int64_t frames, std::vector<float>* out) {
  out->resize(static_cast<size_t>(frames) * info_.channels);
  const sf_count_t got = sf_readf_float(static_cast<SNDFILE*>(file_), out->data(), frames);
  if (got < 0) throw InputError(path_.string() + ": cannot decode samples (" + sf_strerror(static_cast<SNDFILE*>(file_)) + ")");
  out->resize(static_cast<size_t>(got) * info_.channels);
  for (size_t i = 0; i < out->size(); ++i)
    if (!std::isfinite((*out)[i]))
      throw InputError(path_.string() + ": sample " + std::to_string(position_ + static_cast<int64_t>(i) / info_.channels) +
                       " channel " + std::to_string(i % info_.channels) + " is NaN or infinite, expected finite samples");
  if (got < frames && position_ + got < info_.frames && !warned_truncated_) {
    warned_truncated_ = true;
    spdlog::warn("{}: truncated: the header promises {} frames, the file ends after {}", path_.string(), info_.frames,
                 position_ + got);
  }
  position_ += got;
  return got;
}

void WriteAudio(const fs::path& path, const AudioBuffer& audio, SampleEncoding encoding) {
  if (audio.channels <= 0 || audio.sample_rate <= 0)
    throw OutputError(path.string() + ": cannot write audio with " + std::to_string(audio.channels) +
                      " channels at " + std::to_string(audio.sample_rate) + " Hz");
  const std::string ext = path.extension().string();
  int major;
  if (ext == ".wav" || ext == ".WAV") major = SF_FORMAT_WAV;
  else if (ext == ".flac" || ext == ".FLAC") major = SF_FORMAT_FLAC;
  else throw OutputError(path.string() + ": unsupported output extension '" + ext + "', expected .wav or .flac");
  int sub = encoding == SampleEncoding::kFloat32 ? SF_FORMAT_FLOAT
            : encoding == SampleEncoding::kPcm16 ? SF_FORMAT_PCM_16 : SF_FORMAT_PCM_24;
  if (major == SF_FORMAT_FLAC && sub == SF_FORMAT_FLOAT) sub = SF_FORMAT_PCM_24;
  SF_INFO info{};
  info.samplerate = audio.sample_rate;
  info.channels = audio.channels;
  info.format = major | sub;
  AtomicFile file(path);
  {
    SNDFILE* raw = sf_open(file.temp_path().c_str(), SFM_WRITE, &info);
    if (!raw) throw OutputError(path.string() + ": cannot open for writing (" + sf_strerror(nullptr) + ")");
    SndfilePtr f(raw);
    if (sub != SF_FORMAT_FLOAT) sf_command(f.get(), SFC_SET_CLIPPING, nullptr, SF_TRUE);
    const sf_count_t n = audio.frames();
    if (sf_writef_float(f.get(), audio.samples.data(), n) != n)
      throw OutputError(path.string() + ": short write (" + sf_strerror(f.get()) + ")");
  }
  file.Commit();
}

std::vector<float> ExtractChannel(const AudioBuffer& audio, int channel) {
  if (channel < 0 || channel >= audio.channels)
    throw InputError("channel " + std::to_string(channel) + " requested, the audio has " +
                     std::to_string(audio.channels));
  const int64_t n = audio.frames();
  std::vector<float> out(n);
  for (int64_t i = 0; i < n; ++i) out[i] = audio.samples[i * audio.channels + channel];
  return out;
}

std::vector<float> DownmixToMono(const AudioBuffer& audio) {
  if (audio.channels == 1) return audio.samples;
  const int64_t n = audio.frames();
  std::vector<float> out(n);
  for (int64_t i = 0; i < n; ++i) {
    double s = 0;
    for (int c = 0; c < audio.channels; ++c) s += audio.samples[i * audio.channels + c];
    out[i] = static_cast<float>(s / audio.channels);
  }
  return out;
}

}  // namespace skyear
