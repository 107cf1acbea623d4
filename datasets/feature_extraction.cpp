// Feature jobs (see feature_extraction.h).
#include "datasets/feature_extraction.h"

#include <cmath>

#include "audio/audio_file.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/logging.h"
#include "core/parallel.h"

namespace skyear {

FeatureStore FeaturesFromAudioFile(const LogMel& frontend, const std::filesystem::path& input, int channel,
                                   double hop_seconds) {
  const FrontendOptions& f = frontend.options();
  const AudioBuffer audio = ReadAudio(input);
  const std::vector<float> mono = channel < 0 ? DownmixToMono(audio) : ExtractChannel(audio, channel);
  const std::vector<float> wave = Resample(mono, 1, audio.sample_rate, f.stft.sample_rate);
  const int64_t clip = f.ClipSamples();
  const int64_t hop = hop_seconds > 0 ? static_cast<int64_t>(std::llround(hop_seconds * f.stft.sample_rate)) : clip;
  if (static_cast<int64_t>(wave.size()) < clip)
    throw InputError(input.string() + ": " + std::to_string(audio.seconds()) + " s is shorter than one clip (" +
                     std::to_string(f.ClipSeconds()) + " s)");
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
