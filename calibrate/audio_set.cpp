// Test-audio sets (see audio_set.h).
#include "calibrate/audio_set.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/logging.h"
#include "core/rng.h"

namespace skyear {
namespace fs = std::filesystem;

void AudioSetSpec::Validate() const {
  if (victim_free < 1) throw ConfigError(purpose + " set: expected >= 1 victim-free audio, got " + std::to_string(victim_free));
  if (victims_per_height < 0) throw ConfigError(purpose + " set: negative victim count");
  if (lead_in_windows < 0) throw ConfigError(purpose + " set: negative lead-in");
  for (double h : heights_m)
    if (!(h > 0)) throw ConfigError(purpose + " set: heights must be > 0 m, got " + std::to_string(h));
  if (!heights_m.empty() && !snr_db.empty())
    throw ConfigError(purpose + " set: heights and span SNRs are mutually exclusive (victims are attenuated for a height or "
                      "scaled to an SNR, not both)");
  for (size_t i = 0; i < snr_db.size(); ++i) {
    if (!std::isfinite(snr_db[i])) throw ConfigError(purpose + " set: span SNRs must be finite numbers of dB");
    for (size_t k = 0; k < i; ++k)
      if (snr_db[k] == snr_db[i]) throw ConfigError(purpose + " set: span SNR " + std::to_string(snr_db[i]) + " dB given twice");
  }
}

uint64_t AudioSetSeed(const AudioSetSpec& spec, double height_m, bool victim_free, int index) {
  uint64_t h_bits;
  std::memcpy(&h_bits, &height_m, sizeof h_bits);
  return DeriveSeed(spec.seed, {HashString(spec.purpose), h_bits, victim_free ? 1u : 0u, static_cast<uint64_t>(index)});
}

uint64_t AudioSetSnrSeed(const AudioSetSpec& spec, double snr_db, int index) {
  static const uint64_t kSnr = HashString("span-snr");
  uint64_t s_bits;
  std::memcpy(&s_bits, &snr_db, sizeof s_bits);
  return DeriveSeed(spec.seed, {HashString(spec.purpose), kSnr, s_bits, static_cast<uint64_t>(index)});
}

std::vector<AudioSetItem> AudioSetItems(const AudioSetSpec& spec) {
  std::vector<AudioSetItem> items;
  if (spec.snr_mode()) {
    for (double s : spec.snr_db)
      for (int i = 0; i < spec.victims_per_height; ++i) items.push_back({AudioSetSnrSeed(spec, s, i), true, 0.0, s, i});
  } else {
    for (double h : spec.heights_m)
      for (int i = 0; i < spec.victims_per_height; ++i) items.push_back({AudioSetSeed(spec, h, false, i), true, h, NAN, i});
  }
  for (int i = 0; i < spec.victim_free; ++i) items.push_back({AudioSetSeed(spec, 0.0, true, i), false, 0.0, NAN, i});
  return items;
}

std::vector<uint64_t> AudioSetSeeds(const AudioSetSpec& spec) {
  std::vector<uint64_t> seeds;
  for (const auto& it : AudioSetItems(spec)) seeds.push_back(it.seed);
  return seeds;
}

std::string CanonicalFile(const CorpusEntry& entry) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(entry.path), ec);
  return ec ? fs::absolute(entry.path).lexically_normal().string() : p.string();
}

std::set<std::string> CanonicalFiles(const std::vector<CorpusEntry>& entries) {
  std::set<std::string> out;
  for (const auto& e : entries) out.insert(CanonicalFile(e));
  return out;
}

std::vector<CorpusEntry> Excluding(const std::vector<CorpusEntry>& entries, const std::set<std::string>& exclude) {
  std::vector<CorpusEntry> out;
  for (const auto& e : entries)
    if (!exclude.count(CanonicalFile(e))) out.push_back(e);
  return out;
}

std::vector<CorpusEntry> EntriesIn(const std::vector<CorpusEntry>& entries, const std::set<std::string>& keep) {
  std::vector<CorpusEntry> out;
  for (const auto& e : entries)
    if (keep.count(CanonicalFile(e))) out.push_back(e);
  return out;
}

BackgroundPools HeldOutBackground(const Corpus& corpus, const std::set<std::string>& training, const std::string& where) {
  BackgroundPools b{Excluding(corpus.OfRole(Role::kUav), training), Excluding(corpus.OfRole(Role::kAmbience), training)};
  if (b.uav.empty() || b.ambience.empty())
    throw InputError(where + ": every UAV or ambience recording of the scenario was used to train the model; calibration and evaluation need held-out ones");
  return b;
}

BackgroundShares SplitHeldOutBackground(const Corpus& corpus, const std::set<std::string>& training, double fraction,
                                        int64_t seed, const std::string& group_regex, const std::string& where) {
  const BackgroundPools held_out = HeldOutBackground(corpus, training, where);
  SplitOptions split;
  split.validation_fraction = fraction;
  split.seed = static_cast<int64_t>(DeriveSeed(static_cast<uint64_t>(seed), {HashString("calibration-background")}));
  split.group_regex = group_regex;
  BackgroundShares shares;
  auto share = [&](const std::vector<CorpusEntry>& pool, const char* role, std::vector<CorpusEntry>* calibration,
                   std::vector<CorpusEntry>* evaluation) {
    CorpusSplit s = SplitByRecording(pool, split);
    if (s.validation.empty() || s.train.empty())
      throw InputError(where + ": the held-out " + role + " recordings (" + std::to_string(pool.size()) +
                       " files outside the model's training split) form fewer than 2 recording groups; calibration and "
                       "evaluation each need their own (raise corpus.split.validation_fraction and retrain, or add recordings)");
    *calibration = std::move(s.validation);
    *evaluation = std::move(s.train);
  };
  share(held_out.uav, "UAV", &shares.calibration.uav, &shares.evaluation.uav);
  share(held_out.ambience, "ambience", &shares.calibration.ambience, &shares.evaluation.ambience);
  return shares;
}

UnseenPools UnseenRecordings(const Corpus& corpus, const std::set<std::string>& training,
                             const std::set<std::string>& calibration_background,
                             const std::set<std::string>& calibration_victims, const std::string& where) {
  const BackgroundPools held_out = HeldOutBackground(corpus, training, where);
  UnseenPools p{Excluding(held_out.uav, calibration_background), Excluding(held_out.ambience, calibration_background),
                Excluding(corpus.OfRole(Role::kVictim), calibration_victims)};
  if (p.uav.empty() || p.ambience.empty())
    throw InputError(where + ": no held-out UAV or ambience recording is left once calibration's " +
                     std::to_string(calibration_background.size()) + " are excluded");
  return p;
}

std::vector<CorpusEntry> CalibrationVictims(const std::vector<CorpusEntry>& victims, double fraction, int64_t seed,
                                            const std::string& group_regex) {
  SplitOptions split;
  split.validation_fraction = fraction;
  split.seed = static_cast<int64_t>(DeriveSeed(static_cast<uint64_t>(seed), {HashString("calibration-victims")}));
  split.group_regex = group_regex;
  return SplitByRecording(victims, split).validation;
}

std::vector<int64_t> WindowRecordings(const std::vector<SegmentPiece>& pieces, const WindowLayout& layout, int64_t windows) {
  std::vector<int64_t> out(static_cast<size_t>(windows), -1);
  for (int64_t w = 0; w < windows; ++w) {
    const int64_t begin = layout.Start(w), end = begin + layout.clip_samples;
    int64_t best = 0;
    for (const auto& p : pieces) {
      const int64_t covered = std::min(end, p.begin + p.length) - std::max(begin, p.begin);
      if (covered > best) {
        best = covered;
        out[static_cast<size_t>(w)] = static_cast<int64_t>(p.recording);
      }
    }
  }
  return out;
}

std::vector<std::vector<ScoredAudio>> ScoreAudioSet(const TestAudioGenerator& generator, const AudioSetSpec& spec,
                                                    const std::vector<WindowDetector*>& detectors,
                                                    const WindowLayout& layout) {
  spec.Validate();
  if (generator.lead_in_samples() != LeadInSamples(spec.lead_in_windows, layout))
    throw ConfigError(spec.purpose + " set: " + std::to_string(spec.lead_in_windows) + " lead-in windows (" +
                      std::to_string(LeadInSamples(spec.lead_in_windows, layout)) + " samples), the test-audio generator makes " +
                      std::to_string(generator.lead_in_samples()));
  const std::vector<AudioSetItem> items = AudioSetItems(spec);
  size_t outputs = 0;
  for (auto* d : detectors) outputs += d->outputs().size();
  std::vector<std::vector<ScoredAudio>> out(outputs);
  Progress progress(spec.purpose + " audio", static_cast<int64_t>(items.size()));
  for (size_t n = 0; n < items.size(); ++n) {
    const AudioSetItem& it = items[n];
    ScoredAudio a;
    a.seed = it.seed;
    const TestAudio t = spec.snr_mode() ? generator.MakeAtSnr(a.seed, it.has_victim ? it.snr_db : 0.0, it.has_victim)
                                        : generator.Make(a.seed, it.has_victim ? it.height_m : 1.0, it.has_victim);
    a.height_m = it.height_m;
    a.has_victim = t.has_victim;
    a.victim_start_s = t.victim_start_s;
    a.victim_end_s = t.victim_end_s;
    a.snr_db = t.snr_db;
    a.duration_s = static_cast<double>(t.mix.size()) / t.sample_rate;
    a.victim_files = t.victim_files;
    // With a lead-in, the lead-in and the audio are scored as one stream, so the lead-in's
    // windows lie on the audio's hop grid and the last of them run into the audio. Its size is
    // LeadInSamples(spec.lead_in_windows), checked against the generator above.
    const int64_t lead = static_cast<int64_t>(t.lead_in.size());
    const size_t lead_windows = static_cast<size_t>(spec.lead_in_windows);
    std::vector<float> stream;
    if (lead > 0) {
      stream.reserve(t.lead_in.size() + t.mix.size());
      stream.insert(stream.end(), t.lead_in.begin(), t.lead_in.end());
      stream.insert(stream.end(), t.mix.begin(), t.mix.end());
    }
    size_t k = 0;
    for (auto* d : detectors)
      for (auto& scores : d->ScoreWindowOutputs(lead > 0 ? stream : t.mix, layout)) {
        ScoredAudio scored = a;
        if (lead > 0) {
          scored.lead_in_scores.assign(scores.begin(), scores.begin() + static_cast<std::ptrdiff_t>(lead_windows));
          scores.erase(scores.begin(), scores.begin() + static_cast<std::ptrdiff_t>(lead_windows));
        }
        scored.window_scores = std::move(scores);
        scored.window_recordings =
            WindowRecordings(t.uav_pieces, layout, static_cast<int64_t>(scored.window_scores.size()));
        out[k++].push_back(std::move(scored));
      }
    progress.Update(static_cast<int64_t>(n + 1));
  }
  progress.Finish();
  return out;
}

}  // namespace skyear
