// Feature jobs (see feature_extraction.h).
#include "datasets/feature_extraction.h"

#include <algorithm>
#include <cmath>

#include "audio/audio_file.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/logging.h"
#include "core/parallel.h"

namespace skyear {

AudioClipStream::AudioClipStream(const FrontendOptions& f, const std::filesystem::path& input, int channel,
                                 double hop_seconds, int64_t block_frames)
    : input_(input), reader_(input), channel_(channel), block_frames_(std::max<int64_t>(1, block_frames)),
      clip_(f.ClipSamples()), out_rate_(f.stft.sample_rate) {
  hop_ = hop_seconds > 0 ? static_cast<int64_t>(std::llround(hop_seconds * out_rate_)) : clip_;
  if (hop_ < 1) throw ConfigError("--hop: " + std::to_string(hop_seconds) + " s is less than one sample at " +
                                  std::to_string(out_rate_) + " Hz");
  const AudioInfo& in = reader_.info();
  if (channel_ >= in.channels)
    throw InputError(input.string() + ": channel " + std::to_string(channel_) + " requested, the audio has " +
                     std::to_string(in.channels));
  if (in.sample_rate != out_rate_) resampler_ = std::make_unique<StreamResampler>(in.sample_rate, out_rate_);
}

AudioClipStream::~AudioClipStream() = default;

void AudioClipStream::Drop() {
  const int64_t held = static_cast<int64_t>(wave_.size());
  const int64_t k = std::clamp<int64_t>(next_ - base_, 0, held);
  if (k == 0) return;
  wave_.erase(wave_.begin(), wave_.begin() + k);
  base_ += k;
}

bool AudioClipStream::Fill() {
  const AudioInfo& in = reader_.info();
  const int64_t got = reader_.Read(block_frames_, &block_);
  if (got > 0) {
    const float* x = block_.data();
    mono_.resize(static_cast<size_t>(got));
    if (in.channels == 1) {
      std::copy(x, x + got, mono_.begin());
    } else if (channel_ >= 0) {
      for (int64_t i = 0; i < got; ++i) mono_[i] = x[i * in.channels + channel_];
    } else {  // as DownmixToMono
      for (int64_t i = 0; i < got; ++i) {
        double s = 0;
        for (int c = 0; c < in.channels; ++c) s += x[i * in.channels + c];
        mono_[i] = static_cast<float>(s / in.channels);
      }
    }
    frames_read_ += got;
    if (resampler_) {
      resampler_->Process(mono_.data(), mono_.size(), &wave_);
      // Resample's length for what is read so far; the whole file's is no shorter.
      final_ = std::min<int64_t>(base_ + static_cast<int64_t>(wave_.size()),
                                 std::llround(static_cast<double>(frames_read_) * out_rate_ / in.sample_rate));
    } else {
      wave_.insert(wave_.end(), mono_.begin(), mono_.end());
      final_ = base_ + static_cast<int64_t>(wave_.size());
    }
  } else {
    ended_ = true;
    if (frames_read_ == 0) throw InputError(input_.string() + ": cannot decode samples (no frames)");
    if (resampler_) {
      resampler_->Flush(&wave_);
      // Resample's length for the whole file: libsoxr's extra tail cut, a short one zero-padded.
      const int64_t total = std::llround(static_cast<double>(frames_read_) * out_rate_ / in.sample_rate);
      wave_.resize(static_cast<size_t>(std::max<int64_t>(0, total - base_)), 0.0f);
    }
    final_ = base_ + static_cast<int64_t>(wave_.size());
  }
  max_held_ = std::max<int64_t>(max_held_, static_cast<int64_t>(wave_.size()));
  Drop();
  return !ended_;
}

int64_t AudioClipStream::Next(int64_t max_clips, std::vector<float>* clips) {
  int64_t n = 0;
  while (n < max_clips) {
    if (next_ + clip_ <= final_) {
      const auto from = wave_.begin() + (next_ - base_);
      clips->insert(clips->end(), from, from + clip_);
      next_ += hop_;
      ++n;
      continue;
    }
    if (ended_) break;
    Drop();
    Fill();
  }
  Drop();
  return n;
}

AudioFeatureSummary WriteFeaturesFromAudioFile(const LogMel& frontend, const std::filesystem::path& input, int channel,
                                               double hop_seconds, const std::filesystem::path& output,
                                               const std::string& provenance_json, int threads, int64_t block_frames) {
  const FrontendOptions& f = frontend.options();
  AudioClipStream stream(f, input, channel, hop_seconds, block_frames);
  FeatureStoreWriter writer(output, f);
  const int64_t values = static_cast<int64_t>(f.mel.n_mels) * f.n_frames;
  // A batch: enough clips for every thread, a multiple of the store's chunk.
  const int64_t batch = writer.chunk_clips() * std::max<int64_t>(1, (64 + writer.chunk_clips() - 1) / writer.chunk_clips());
  std::vector<float> waves, logmel;
  std::vector<int64_t> index;
  NormStats stats;
  int64_t clips = 0;
  for (;;) {
    waves.clear();
    const int64_t n = stream.Next(batch, &waves);
    if (n == 0) break;
    logmel.resize(static_cast<size_t>(n * values));
    ParallelFor(n, threads, [&](int64_t i) {
      frontend.ComputeClip(waves.data() + i * stream.clip_samples(), logmel.data() + i * values);
    });
    index.resize(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
      stats.Add(logmel.data() + i * values, static_cast<size_t>(values));  // clip order: independent of threads
      index[i] = clips + i;
    }
    writer.Append(logmel.data(), index.data(), n);
    clips += n;
  }
  const double seconds = static_cast<double>(stream.frames_read()) / stream.info().sample_rate;
  if (clips == 0)
    throw InputError(input.string() + ": " + std::to_string(seconds) + " s is shorter than one clip (" +
                     std::to_string(f.ClipSeconds()) + " s)");
  AudioFeatureSummary summary;
  summary.clips = clips;
  summary.norm_mean = stats.mean();
  summary.norm_std = stats.std();
  summary.input_seconds = seconds;
  summary.max_samples_held = stream.max_samples_held();
  writer.Finish(summary.norm_mean, summary.norm_std, provenance_json);
  return summary;
}

FeatureStore FeaturesFromMixer(const LogMel& frontend, const TrainingMixer& mixer, int64_t first_index,
                               int64_t count, int threads) {
  if (count < 1) throw ConfigError("--count: expected >= 1, got " + std::to_string(count));
  FeatureStore store;
  store.frontend = frontend.options();
  store.clips = count;
  store.logmel.resize(static_cast<size_t>(count) * store.clip_values());
  store.clip_index.resize(count);
  Progress progress("features", count);
  ParallelFor(count, threads, [&](int64_t i) {
    const auto wave = mixer.Sample(static_cast<uint64_t>(first_index + i));
    frontend.ComputeClip(wave.data(), store.logmel.data() + i * store.clip_values());
    store.clip_index[i] = first_index + i;
  }, &progress);
  NormStats stats;  // summed in index order, so the statistics do not depend on threads
  for (int64_t i = 0; i < count; ++i) stats.Add(store.logmel.data() + i * store.clip_values(), store.clip_values());
  store.norm_mean = stats.mean();
  store.norm_std = stats.std();
  return store;
}

}  // namespace skyear
