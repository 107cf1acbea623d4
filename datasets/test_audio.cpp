// Test-audio generator (see test_audio.h).
#include "datasets/test_audio.h"

#include <cmath>

#include "audio/level.h"
#include "core/error.h"
#include "core/options.h"
#include "core/rng.h"

namespace skyear {

void TestAudioOptions::Validate() const {
  RequirePositive(duration_seconds, "test_audio.duration_seconds");
  RequirePositive(victim_clip_seconds, "test_audio.victim_clip_seconds");
  if (victim_clips < 1) throw ConfigError("test_audio.victim_clips: expected >= 1, got " + std::to_string(victim_clips));
  if (victim_seconds() > duration_seconds)
    throw ConfigError("test_audio: victim segment (" + std::to_string(victim_seconds()) +
                      " s) longer than duration_seconds (" + std::to_string(duration_seconds) + " s)");
  RequirePositive(victim_window_range_db, "test_audio.victim_window_range_db");
  if (!(level_jitter_db >= 0)) throw ConfigError("test_audio.level_jitter_db: expected >= 0");
}

double SpanSnrDb(const std::vector<float>& a, const std::vector<float>& b, int64_t begin, int64_t end) {
  double pa = 0, pb = 0;
  for (int64_t i = begin; i < end; ++i) {
    pa += static_cast<double>(a[i]) * a[i];
    pb += static_cast<double>(b[i]) * b[i];
  }
  if (pb <= 0) return 300.0;
  if (pa <= 0) return -300.0;
  return 10.0 * std::log10(pa / pb);
}

TestAudioGenerator::TestAudioGenerator(const AudioPool& uav, const AudioPool& ambience, const AudioPool& victims,
                                       const ScenarioConfig& scenario, double full_scale_db_spl,
                                       const TestAudioOptions& options, int64_t lead_in_samples)
    : uav_(uav),
      ambience_(ambience),
      victims_(victims),
      scenario_(scenario),
      full_scale_db_spl_(full_scale_db_spl),
      options_(options),
      lead_in_samples_(lead_in_samples) {
  options_.Validate();
  if (lead_in_samples_ < 0) throw ConfigError("test audio: negative lead-in");
  scenario_.Validate();
  if (uav_.empty()) throw InputError("test audio: no UAV recordings");
  if (ambience_.empty()) throw InputError("test audio: no ambience recordings for scenario " + scenario.name);
}

std::vector<float> TestAudioGenerator::VictimClip(Rng& rng, size_t recording, int64_t length) const {
  const PooledRecording& r = victims_.recording(recording);
  const int64_t n = static_cast<int64_t>(r.samples.size());
  const float gain = static_cast<float>(victims_.GainOf(recording, scenario_.levels.victim_db_spl, full_scale_db_spl_));
  std::vector<float> clip(length, 0.0f);
  if (n <= length) {  // shorter than a clip: all of it, centred
    const int64_t pad = (length - n) / 2;
    for (int64_t i = 0; i < n; ++i) clip[pad + i] = gain * r.samples[i];
    return clip;
  }
  // Candidate starts on a 10 ms grid whose window is active; uniform among them.
  const int64_t step = std::max<int64_t>(1, victims_.sample_rate() / 100);
  std::vector<int64_t> starts;
  int64_t loudest_start = 0;
  double loudest = -1e9;
  for (int64_t s = 0; s + length <= n; s += step) {
    const double db = RmsDbfs(r.samples.data() + s, length);
    if (db >= r.active_dbfs - options_.victim_window_range_db) starts.push_back(s);
    if (db > loudest) {
      loudest = db;
      loudest_start = s;
    }
  }
  const int64_t start = starts.empty() ? loudest_start : starts[rng.Below(starts.size())];
  for (int64_t i = 0; i < length; ++i) clip[i] = gain * r.samples[start + i];
  return clip;
}

TestAudio TestAudioGenerator::Make(uint64_t seed, double distance_m, bool with_victim) const {
  return MakeScaled(seed, with_victim, distance_m, NAN);
}

TestAudio TestAudioGenerator::MakeAtSnr(uint64_t seed, double snr_db, bool with_victim) const {
  if (!std::isfinite(snr_db)) throw ConfigError("test audio: the victim-span SNR must be a finite number of dB");
  return MakeScaled(seed, with_victim, NAN, snr_db);
}

// Distance mode when target_snr_db is NaN (the victim x PropagationGain(distance)), SNR
// mode otherwise. Every random draw happens before the victim is scaled, so both modes
// pick the same background, clips and position for a seed.
TestAudio TestAudioGenerator::MakeScaled(uint64_t seed, bool with_victim, double distance_m, double target_snr_db) const {
  static const uint64_t kStream = HashString("test-audio");
  Rng rng(DeriveSeed(seed, {kStream}));
  const int sr = uav_.sample_rate();
  const int64_t total = static_cast<int64_t>(std::llround(options_.duration_seconds * sr));
  TestAudio t;
  t.sample_rate = sr;
  t.distance_m = distance_m;
  t.target_snr_db = target_snr_db;
  const double j = options_.level_jitter_db;
  const double uav_db = scenario_.levels.uav_db_spl + (j > 0 ? rng.Uniform(-j, j) : 0.0);
  const double amb_db = scenario_.levels.ambience_db_spl + (j > 0 ? rng.Uniform(-j, j) : 0.0);
  // One continuous background for the lead-in and the audio.
  const int64_t lead = lead_in_samples_;
  t.background = uav_.DrawSegment(rng, lead + total, uav_db, full_scale_db_spl_, &t.uav_pieces);
  for (auto& piece : t.uav_pieces) piece.begin -= lead;
  const auto amb = ambience_.DrawSegment(rng, lead + total, amb_db, full_scale_db_spl_);
  for (int64_t i = 0; i < lead + total; ++i) t.background[i] += amb[i];
  if (lead > 0) {
    t.lead_in.assign(t.background.begin(), t.background.begin() + lead);
    t.background.erase(t.background.begin(), t.background.begin() + lead);
  }
  t.victim.assign(total, 0.0f);
  if (with_victim) {
    if (victims_.size() < 2)
      throw InputError("test audio: a victim segment needs clips from 2 different victim recordings, the victim set has " +
                       std::to_string(victims_.size()));
    const int64_t clip_len = static_cast<int64_t>(std::llround(options_.victim_clip_seconds * sr));
    const int64_t seg_len = clip_len * options_.victim_clips;
    const int64_t start = static_cast<int64_t>(rng.Below(static_cast<uint64_t>(total - seg_len + 1)));
    int64_t previous = -1;
    for (int c = 0; c < options_.victim_clips; ++c) {
      const size_t rec = victims_.DrawRecording(rng, previous);
      previous = static_cast<int64_t>(rec);
      t.victim_files.push_back(victims_.recording(rec).entry.file);
      const auto clip = VictimClip(rng, rec, clip_len);
      for (int64_t i = 0; i < clip_len; ++i) t.victim[start + c * clip_len + i] = clip[i];
    }
    double gain;
    if (std::isnan(target_snr_db)) {
      gain = PropagationGain(scenario_.propagation, distance_m);
    } else {
      // SpanSnrDb is quadratic in the victim's gain: g = 10^((target - SNR at gain 1) / 20).
      double pv = 0, pb = 0;
      for (int64_t i = start; i < start + seg_len; ++i) {
        pv += static_cast<double>(t.victim[i]) * t.victim[i];
        pb += static_cast<double>(t.background[i]) * t.background[i];
      }
      if (!(pv > 0) || !(pb > 0))
        throw InputError(std::string("test audio at a span SNR: the ") + (pv > 0 ? "background" : "victim") +
                         " is silent across the victim span (victim files " + t.victim_files.front() + ", " +
                         t.victim_files.back() + "), so no victim gain gives " + std::to_string(target_snr_db) + " dB");
      gain = std::pow(10.0, (target_snr_db - 10.0 * std::log10(pv / pb)) / 20.0);
    }
    const float g = static_cast<float>(gain);
    for (int64_t i = start; i < start + seg_len; ++i) t.victim[i] = g * t.victim[i];
    t.has_victim = true;
    t.victim_start_s = static_cast<double>(start) / sr;
    t.victim_end_s = static_cast<double>(start + seg_len) / sr;
    t.snr_db = SpanSnrDb(t.victim, t.background, start, start + seg_len);
  }
  t.mix.resize(total);
  for (int64_t i = 0; i < total; ++i) t.mix[i] = t.background[i] + t.victim[i];
  return t;
}

}  // namespace skyear
