// libsndfile decoding and encoding (see audio_file.h).
#include "audio/audio_file.h"

#include <sndfile.h>

#include <cmath>
#include <memory>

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

}  // namespace

AudioInfo ProbeAudio(const fs::path& path) {
  SF_INFO info;
  auto f = OpenForRead(path, &info);
  return AudioInfo{info.samplerate, info.channels, static_cast<int64_t>(info.frames), FormatName(info.format)};
}

AudioBuffer ReadAudio(const fs::path& path) {
  SF_INFO info;
  auto f = OpenForRead(path, &info);
  if (info.frames <= 0) throw InputError(path.string() + ": no audio frames (truncated or empty data chunk)");
  if (info.channels <= 0 || info.samplerate <= 0)
    throw InputError(path.string() + ": invalid header (channels " + std::to_string(info.channels) +
                     ", sample rate " + std::to_string(info.samplerate) + ")");
  AudioBuffer audio;
  audio.sample_rate = info.samplerate;
  audio.channels = info.channels;
  audio.samples.resize(static_cast<size_t>(info.frames) * info.channels);
  const sf_count_t got = sf_readf_float(f.get(), audio.samples.data(), info.frames);
  if (got <= 0) throw InputError(path.string() + ": cannot decode samples (" + sf_strerror(f.get()) + ")");
  // A header that promises more frames than the file holds: keep what decodes.
  audio.samples.resize(static_cast<size_t>(got) * info.channels);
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
  if (info.frames <= 0) throw InputError(path.string() + ": no audio frames (truncated or empty data chunk)");
  if (info.channels <= 0 || info.samplerate <= 0)
    throw InputError(path.string() + ": invalid header (channels " + std::to_string(info.channels) +
                     ", sample rate " + std::to_string(info.samplerate) + ")");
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
