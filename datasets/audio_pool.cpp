// In-memory pool of prepared recordings (see audio_pool.h).
#include "datasets/audio_pool.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "audio/audio_file.h"
#include "audio/crossfade.h"
#include "audio/level.h"
#include "audio/resample.h"
#include "core/error.h"
#include "core/parallel.h"

namespace skyear {

namespace {

// The last run of digits in a file's stem (its slice number), or -1 when it has none.
int64_t SliceNumber(const CorpusEntry& entry) {
  const std::string stem = std::filesystem::path(entry.file).stem().string();
  size_t end = stem.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(stem[end - 1]))) --end;
  size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  if (begin == end || end - begin > 18) return -1;
  return std::stoll(stem.substr(begin, end - begin));
}

}  // namespace

size_t PooledRecording::MemberAt(int64_t i) const {
  if (member_starts.empty()) return 0;
  const auto it = std::upper_bound(member_starts.begin(), member_starts.end(), i);
  return it == member_starts.begin() ? 0 : static_cast<size_t>(it - member_starts.begin()) - 1;
}

AudioPool::AudioPool(const std::vector<CorpusEntry>& entries, int sample_rate, const CorpusOptions& options,
                     int threads)
    : sample_rate_(sample_rate),
      crossfade_samples_(static_cast<int64_t>(std::lround(options.crossfade_seconds * sample_rate))) {
  std::vector<PooledRecording> loaded;
  if (!options.join_groups) {
    // One pooled recording per file, levelled on its own.
    loaded.resize(entries.size());
    ParallelFor(static_cast<int64_t>(entries.size()), threads, [&](int64_t i) {
      const AudioBuffer audio = ReadAudio(entries[i].path);
      std::vector<float> mono = options.downmix == "first" ? ExtractChannel(audio, 0) : DownmixToMono(audio);
      loaded[i].entry = entries[i];
      loaded[i].members = {entries[i]};
      loaded[i].member_starts = {0};
      loaded[i].samples = Resample(mono, 1, audio.sample_rate, sample_rate_);
      loaded[i].active_dbfs =
          ActiveLevelDbfs(loaded[i].samples.data(), loaded[i].samples.size(), sample_rate_, options.active_level);
    });
  } else {
    // Decoded and made mono file by file; then each recording group is joined in slice order
    // at the files' own rate, resampled (a run of equal-rate files as one signal, so the filter
    // sees no edge at a slice boundary) and levelled once as a whole.
    std::vector<std::vector<float>> mono(entries.size());
    std::vector<int> rate(entries.size(), 0);
    std::vector<char> silent(entries.size(), 0);
    ParallelFor(static_cast<int64_t>(entries.size()), threads, [&](int64_t i) {
      const AudioBuffer audio = ReadAudio(entries[i].path);
      mono[i] = options.downmix == "first" ? ExtractChannel(audio, 0) : DownmixToMono(audio);
      rate[i] = audio.sample_rate;
      silent[i] = mono[i].empty() ||
                  ActiveLevelDbfs(mono[i].data(), mono[i].size(), audio.sample_rate, options.active_level) <= -200.0;
    });
    for (size_t i = 0; i < entries.size(); ++i)
      if (silent[i]) spdlog::warn("{}: silent recording, left out", entries[i].path.string());
    const std::vector<RecordingGroupMembers> groups = GroupByRecording(entries, options.split.group_regex);
    loaded.resize(groups.size());
    ParallelFor(static_cast<int64_t>(groups.size()), threads, [&](int64_t g) {
      PooledRecording& r = loaded[g];
      std::vector<size_t> kept;
      for (size_t i : groups[g].members)
        if (!silent[i]) kept.push_back(i);
      for (size_t k = 0; k < kept.size();) {
        // A run of consecutive members at one sample rate.
        size_t end = k + 1;
        while (end < kept.size() && rate[kept[end]] == rate[kept[k]]) ++end;
        const int in_rate = rate[kept[k]];
        std::vector<float> run;
        std::vector<int64_t> starts;  // at in_rate, from the run's start
        for (size_t m = k; m < end; ++m) {
          starts.push_back(static_cast<int64_t>(run.size()));
          run.insert(run.end(), mono[kept[m]].begin(), mono[kept[m]].end());
          std::vector<float>().swap(mono[kept[m]]);
        }
        const int64_t base = static_cast<int64_t>(r.samples.size());
        for (size_t m = k; m < end; ++m) {
          r.members.push_back(entries[kept[m]]);
          r.member_starts.push_back(
              base + static_cast<int64_t>(std::llround(static_cast<double>(starts[m - k]) * sample_rate_ / in_rate)));
        }
        const std::vector<float> resampled = Resample(run, 1, in_rate, sample_rate_);
        r.samples.insert(r.samples.end(), resampled.begin(), resampled.end());
        k = end;
      }
      if (!r.members.empty()) {
        r.entry = r.members.front();
        r.active_dbfs = ActiveLevelDbfs(r.samples.data(), r.samples.size(), sample_rate_, options.active_level);
      } else {
        r.active_dbfs = -300.0;  // every member silent (each already warned about)
      }
    });
    // What was joined across a discontinuity, for anyone checking the grouping.
    size_t joined = 0;
    for (size_t g = 0; g < groups.size(); ++g) {
      const PooledRecording& r = loaded[g];
      if (r.members.size() > 1) ++joined;
      if (r.members.size() < groups[g].members.size() && !r.members.empty())
        spdlog::debug("{}: {} of {} slices silent, the rest joined", groups[g].name,
                      groups[g].members.size() - r.members.size(), groups[g].members.size());
      for (size_t m = 1; m < r.members.size(); ++m) {
        const int64_t a = SliceNumber(r.members[m - 1]), b = SliceNumber(r.members[m]);
        if (a >= 0 && b >= 0 && b != a + 1)
          spdlog::debug("{}: slices {} and {} are not consecutive, joined in order", groups[g].name,
                        r.members[m - 1].file, r.members[m].file);
      }
    }
    spdlog::debug("audio pool: {} files in {} recordings ({} of them joined from numbered slices)", entries.size(),
                  groups.size(), joined);
  }
  for (auto& r : loaded) {
    if (r.members.empty()) continue;  // a joined group whose every slice was silent
    if (r.active_dbfs <= -200.0 || r.samples.empty()) {
      spdlog::warn("{}: silent recording, left out", r.entry.path.string());
      continue;
    }
    total_samples_ += static_cast<int64_t>(r.samples.size());
    cumulative_.push_back(total_samples_);
    files_ += r.members.size();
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

std::vector<float> AudioPool::DrawSegment(Rng& rng, int64_t length, double target_db_spl, double full_scale_db_spl,
                                          std::vector<SegmentPiece>* pieces) const {
  if (recordings_.empty()) throw Error("AudioPool: no recordings to draw from");
  if (pieces) pieces->clear();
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
    if (pieces) pieces->push_back({rec, offset, begin, take, fade, gain});
    // The first `fade` samples (fewer than `take`: avail > 2 fade) fade over the previous piece's tail.
    std::vector<float> incoming(static_cast<size_t>(fade));
    for (int64_t i = 0; i < fade; ++i) incoming[i] = gain * r.samples[offset + i];
    EqualPowerCrossfade(out.data() + begin, incoming.data(), fade);
    for (int64_t i = fade; i < take; ++i) out[begin + i] = gain * r.samples[offset + i];
    pos = begin + take;
    if (pos < length) {
      rec = DrawRecording(rng, recordings_.size() > 1 ? static_cast<int64_t>(rec) : -1);
      offset = 0;
    }
  }
  return out;
}

}  // namespace skyear
