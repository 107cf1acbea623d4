// Audio sources of the onboard chain (see audio_source.h).
#include "runtime/audio_source.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "audio/audio_file.h"
#include "core/error.h"

#ifdef SKYEAR_HAVE_ALSA
#include <alsa/asoundlib.h>
#endif

namespace skyear {
namespace {

class FileSource : public AudioSource {
 public:
  explicit FileSource(const std::filesystem::path& path) : path_(path), reader_(path) {}
  int sample_rate() const override { return reader_.info().sample_rate; }
  int channels() const override { return reader_.info().channels; }
  int64_t Read(int64_t frames, std::vector<float>* out) override { return reader_.Read(frames, out); }
  std::string Describe() const override { return "file " + path_.string(); }

 private:
  std::filesystem::path path_;
  AudioReader reader_;
};

class RawPcmSource : public AudioSource {
 public:
  RawPcmSource(int fd, std::string name, int rate, int channels, PcmFormat format)
      : fd_(fd), name_(std::move(name)), rate_(rate), channels_(channels), format_(format),
        sample_bytes_(format == PcmFormat::kS16Le ? 2 : 4) {}
  int sample_rate() const override { return rate_; }
  int channels() const override { return channels_; }
  std::string Describe() const override {
    return name_ + " (" + (format_ == PcmFormat::kS16Le ? "s16le" : "f32le") + ", " + std::to_string(channels_) + " ch at " +
           std::to_string(rate_) + " Hz)";
  }
  int64_t truncated_bytes() const override { return truncated_; }

  int64_t Read(int64_t frames, std::vector<float>* out) override {
    const size_t frame_bytes = static_cast<size_t>(channels_) * sample_bytes_;
    const size_t want = static_cast<size_t>(frames) * frame_bytes;
    // Bytes of a frame split across two reads stay in bytes_ for the next call.
    while (!ended_ && bytes_.size() < want) {
      const size_t have = bytes_.size();
      bytes_.resize(want);
      const ssize_t got = ::read(fd_, bytes_.data() + have, want - have);
      if (got < 0) {
        bytes_.resize(have);
        if (errno == EINTR) continue;
        throw InputError(name_ + ": cannot read audio (" + std::strerror(errno) + ")");
      }
      bytes_.resize(have + static_cast<size_t>(got));
      if (got == 0) ended_ = true;
    }
    if (ended_ && bytes_.size() % frame_bytes != 0) {
      truncated_ = static_cast<int64_t>(bytes_.size() % frame_bytes);
      spdlog::warn("{}: the stream ended inside a frame: its last {} byte(s) of a {}-byte frame are dropped", name_, truncated_,
                   frame_bytes);
      bytes_.resize(bytes_.size() - static_cast<size_t>(truncated_));
    }
    const size_t whole = std::min(want, bytes_.size() / frame_bytes * frame_bytes);
    const int64_t n = static_cast<int64_t>(whole / frame_bytes);
    out->resize(static_cast<size_t>(n) * channels_);
    for (size_t i = 0; i < out->size(); ++i) {
      const unsigned char* b = bytes_.data() + i * sample_bytes_;
      if (format_ == PcmFormat::kS16Le) {
        const int16_t v = static_cast<int16_t>(static_cast<uint16_t>(b[0]) | (static_cast<uint16_t>(b[1]) << 8));
        (*out)[i] = static_cast<float>(v) / 32768.0f;
      } else {
        const uint32_t u = static_cast<uint32_t>(b[0]) | (static_cast<uint32_t>(b[1]) << 8) | (static_cast<uint32_t>(b[2]) << 16) |
                           (static_cast<uint32_t>(b[3]) << 24);
        float v;
        std::memcpy(&v, &u, sizeof v);
        (*out)[i] = v;
      }
    }
    bytes_.erase(bytes_.begin(), bytes_.begin() + static_cast<std::ptrdiff_t>(whole));
    return n;
  }

 private:
  int fd_;
  std::string name_;
  int rate_, channels_;
  PcmFormat format_;
  size_t sample_bytes_;
  std::vector<unsigned char> bytes_;
  bool ended_ = false;
  int64_t truncated_ = 0;
};

#ifdef SKYEAR_HAVE_ALSA
class AlsaSource : public AudioSource {
 public:
  AlsaSource(const std::string& device, int rate, int channels) : device_(device), rate_(rate), channels_(channels) {
    auto check = [&](int rc, const char* what) {
      if (rc < 0) {
        if (pcm_) snd_pcm_close(pcm_);
        pcm_ = nullptr;
        throw InputError("ALSA device '" + device_ + "': " + what + " failed (" + snd_strerror(rc) + ")");
      }
    };
    check(snd_pcm_open(&pcm_, device_.c_str(), SND_PCM_STREAM_CAPTURE, 0), "opening it for capture");
    // 16-bit interleaved at exactly the asked rate and channel count; 0.5 s of latency lets
    // the chain pause (a slow window) without an overrun.
    check(snd_pcm_set_params(pcm_, SND_PCM_FORMAT_S16_LE, SND_PCM_ACCESS_RW_INTERLEAVED, static_cast<unsigned>(channels_),
                             static_cast<unsigned>(rate_), 0, 500000),
          ("setting S16_LE, " + std::to_string(channels_) + " channels at " + std::to_string(rate_) + " Hz").c_str());
  }
  ~AlsaSource() override {
    if (pcm_) snd_pcm_close(pcm_);
  }
  int sample_rate() const override { return rate_; }
  int channels() const override { return channels_; }
  std::string Describe() const override {
    return "ALSA " + device_ + " (s16, " + std::to_string(channels_) + " ch at " + std::to_string(rate_) + " Hz)";
  }
  int64_t lost_frames() const override { return lost_; }

  int64_t Read(int64_t frames, std::vector<float>* out) override {
    samples_.resize(static_cast<size_t>(frames) * channels_);
    int64_t done = 0;
    while (done < frames) {
      if (silence_due_ > 0) {  // what an overrun lost comes first, in its place in time
        const int64_t fill = std::min<int64_t>(silence_due_, frames - done);
        std::fill(samples_.begin() + done * channels_, samples_.begin() + (done + fill) * channels_, 0);
        done += fill;
        silence_due_ -= fill;
        continue;
      }
      const snd_pcm_sframes_t got = snd_pcm_readi(pcm_, samples_.data() + done * channels_, frames - done);
      if (got == -EPIPE) {
        // Overrun: the device's buffer filled while the chain was busy. ALSA does not say how
        // much was lost; the buffer's 0.5 s is what it held, so that much silence, spread over
        // this and the next reads, keeps the stream's clock near the pose clock.
        snd_pcm_prepare(pcm_);
        const int64_t lost = std::max<int64_t>(1, rate_ / 2);
        lost_ += lost;
        silence_due_ += lost;
        spdlog::warn("ALSA {}: capture overrun (the chain fell behind); about {} frames lost, replaced by silence", device_, lost);
        continue;
      }
      if (got == -EINTR || got == -EAGAIN) continue;
      if (got < 0) throw InputError("ALSA device '" + device_ + "': capture failed (" + snd_strerror(static_cast<int>(got)) + ")");
      done += got;
    }
    out->resize(samples_.size());
    for (size_t i = 0; i < samples_.size(); ++i) (*out)[i] = static_cast<float>(samples_[i]) / 32768.0f;
    return frames;
  }

 private:
  std::string device_;
  int rate_, channels_;
  snd_pcm_t* pcm_ = nullptr;
  std::vector<int16_t> samples_;
  int64_t lost_ = 0;          // frames counted lost (lost_frames())
  int64_t silence_due_ = 0;   // of those, frames of silence not yet handed out
};
#endif

void CheckFormat(const std::string& name, int sample_rate, int channels) {
  if (sample_rate < 1000 || sample_rate > 384000)
    throw ConfigError(name + ": sample rate " + std::to_string(sample_rate) + " Hz: expected 1000..384000");
  if (channels < 1 || channels > 64) throw ConfigError(name + ": " + std::to_string(channels) + " channels: expected 1..64");
}

}  // namespace

std::unique_ptr<AudioSource> OpenAudioFile(const std::filesystem::path& path) { return std::make_unique<FileSource>(path); }

PcmFormat ParsePcmFormat(const std::string& text, const std::string& key) {
  if (text == "s16le") return PcmFormat::kS16Le;
  if (text == "f32le") return PcmFormat::kF32Le;
  throw ConfigError(key + ": expected s16le or f32le, got '" + text + "'");
}

std::unique_ptr<AudioSource> OpenRawPcm(int fd, const std::string& name, int sample_rate, int channels, PcmFormat format) {
  CheckFormat(name, sample_rate, channels);
  return std::make_unique<RawPcmSource>(fd, name, sample_rate, channels, format);
}

bool HaveAlsaCapture() {
#ifdef SKYEAR_HAVE_ALSA
  return true;
#else
  return false;
#endif
}

std::unique_ptr<AudioSource> OpenAlsaCapture(const std::string& device, int sample_rate, int channels) {
  CheckFormat("ALSA device '" + device + "'", sample_rate, channels);
#ifdef SKYEAR_HAVE_ALSA
  return std::make_unique<AlsaSource>(device, sample_rate, channels);
#else
  throw ConfigError("ALSA device '" + device + "': this build has no ALSA capture (install libasound2-dev and reconfigure)");
#endif
}

}  // namespace skyear
