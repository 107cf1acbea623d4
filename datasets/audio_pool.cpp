// In-memory pool of prepared recordings (see audio_pool.h).
#include "datasets/audio_pool.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "audio/audio_file.h"
#include "audio/level.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/parallel.h"

namespace skyear {

AudioPool::AudioPool(const std::vector<CorpusEntry>& entries, int sample_rate, const CorpusOptions& options,
                     int threads)
    : sample_rate_(sample_rate),
      crossfade_samples_(static_cast<int64_t>(std::lround(options.crossfade_seconds * sample_rate))) {
  std::vector<PooledRecording> loaded(entries.size());
  ParallelFor(static_cast<int64_t>(entries.size()), threads, [&](int64_t i) {
    const AudioBuffer audio = ReadAudio(entries[i].path);
    std::vector<float> mono = options.downmix == "first" ? ExtractChannel(audio, 0) : DownmixToMono(audio);
    loaded[i].entry = entries[i];
    loaded[i].samples = Resample(mono, 1, audio.sample_rate, sample_rate_);
    loaded[i].active_dbfs =
        ActiveLevelDbfs(loaded[i].samples.data(), loaded[i].samples.size(), sample_rate_, options.active_level);
  });
  for (auto& r : loaded) {
    if (r.active_dbfs <= -200.0 || r.samples.empty()) {
      spdlog::warn("{}: silent recording, left out", r.entry.path.string());
      continue;
    }
    total_samples_ += static_cast<int64_t>(r.samples.size());
    cumulative_.push_back(total_samples_);
    recordings_.push_back(std::move(r));
  }
}

double AudioPool::GainOf(size_t i, double target_db_spl, double full_scale_db_spl) const {
  return GainToLevel(recordings_[i].active_dbfs, target_db_spl, full_scale_db_spl);
}

size_t AudioPool::DrawRecording(Rng& rng, int64_t exclude) const {
  if (recordings_.empty()) throw Error("AudioPool: no recordings to draw from");
  if (exclude < 0 || recordings_.size() < 2) return rng.Below(recordings_.size());
  const size_t pick = rng.Below(recordings_.size() - 1);
  return pick >= static_cast<size_t>(exclude) ? pick + 1 : pick;
}

std::vector<float> AudioPool::DrawSegment(Rng& rng, int64_t length, double target_db_spl,
                                          double full_scale_db_spl) const {
  if (recordings_.empty()) throw Error("AudioPool: no recordings to draw from");
  std::vector<float> out(length, 0.0f);
  // Duration-weighted start: a uniform sample index over the whole pool.
  const int64_t global = static_cast<int64_t>(rng.Below(static_cast<uint64_t>(total_samples_)));
  size_t rec = std::upper_bound(cumulative_.begin(), cumulative_.end(), global) - cumulative_.begin();
  int64_t offset = global - (rec == 0 ? 0 : cumulative_[rec - 1]);
  int64_t pos = 0;  // next output sample to fill
  while (pos < length) {
    const auto& r = recordings_[rec];
    const float gain = static_cast<float>(GainOf(rec, target_db_spl, full_scale_db_spl));
    const int64_t n = static_cast<int64_t>(r.samples.size());
    // The first sample of a continuation overlaps the previous piece's tail by a crossfade.
    const int64_t avail = n - offset;
    const int64_t fade = (pos == 0 || avail <= 2 * crossfade_samples_) ? 0 : std::min(crossfade_samples_, pos);
    const int64_t begin = pos - fade;
    const int64_t take = std::min<int64_t>(avail, length - begin);
    for (int64_t i = 0; i < take; ++i) {
      const float v = gain * r.samples[offset + i];
      if (i < fade) {
        // Equal-power crossfade: the two pieces are uncorrelated noise.
        const double a = (i + 0.5) / fade;
        out[begin + i] = static_cast<float>(out[begin + i] * std::cos(a * M_PI / 2) + v * std::sin(a * M_PI / 2));
      } else {
        out[begin + i] = v;
      }
    }
    pos = begin + take;
    if (pos < length) {
      rec = DrawRecording(rng, recordings_.size() > 1 ? static_cast<int64_t>(rec) : -1);
      offset = 0;
    }
  }
  return out;
}

}  // namespace skyear
