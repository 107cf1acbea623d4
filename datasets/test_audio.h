// Test audio by the paper's protocol: `duration` seconds of background (UAV + ambience at
// the scenario's levels) with, optionally, a victim segment made of `victim_clips` clips of
// `victim_clip_seconds` from different victim recordings, attenuated for the distance by
// the scenario's propagation law, at a uniformly random position. Components are returned
// separately so that labels can be checked against them.
//
// SNR mode (MakeAtSnr): the same background, clips and position as Make at that seed, but
// the victim is scaled so that its victim-span SNR (SpanSnrDb) equals the asked value
// instead of being attenuated for a distance; no propagation law is involved and
// distance_m is NaN.
//
// Lead-in: a generator built with lead_in_samples > 0 draws that much more background first
// and returns it as `lead_in`, the victim-free stretch the same flight heard just before the
// audio (a background-adaptive score measures each window against the windows before it);
// the audio itself and its victim are as before. Without a lead-in every draw is unchanged.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/audio_pool.h"
#include "datasets/scenario.h"

namespace skyear {

struct TestAudioOptions {
  double duration_seconds = 12.0;
  double victim_clip_seconds = 1.0;
  int victim_clips = 2;
  // A victim clip is taken from a window whose RMS is within this many dB of the
  // recording's active level, so a clip is not a pause between cries.
  double victim_window_range_db = 10.0;
  double level_jitter_db = 0.0;  // background level jitter; the paper uses fixed levels

  template <class V>
  void Visit(V& v) {
    v("duration_seconds", duration_seconds);
    v("victim_clip_seconds", victim_clip_seconds);
    v("victim_clips", victim_clips);
    v("victim_window_range_db", victim_window_range_db);
    v("level_jitter_db", level_jitter_db);
  }
  void Validate() const;
  double victim_seconds() const { return victim_clip_seconds * victim_clips; }
};

struct TestAudio {
  std::vector<float> mix;         // background + victim
  std::vector<float> background;  // UAV + ambience
  std::vector<float> victim;      // attenuated victim, zero outside its span
  std::vector<float> lead_in;     // the background just before `mix` (empty without a lead-in)
  int sample_rate = 0;
  bool has_victim = false;
  double victim_start_s = 0.0;
  double victim_end_s = 0.0;
  double distance_m = 0.0;  // NaN in SNR mode
  double snr_db = 0.0;      // victim power over background power across the victim span
  double target_snr_db = NAN;  // SNR mode: the asked victim-span SNR; NaN for distance mode
  std::vector<std::string> victim_files;
  // The UAV recordings the background is made of, in order (pieces of AudioPool::DrawSegment,
  // `begin` counted from the audio's first sample, so lead-in pieces start below 0): which
  // recording each window heard, for thresholds that must hold across recordings.
  std::vector<SegmentPiece> uav_pieces;

  bool snr_mode() const { return !std::isnan(target_snr_db); }
};

// Power ratio in dB of a over b across samples [begin, end).
double SpanSnrDb(const std::vector<float>& a, const std::vector<float>& b, int64_t begin, int64_t end);

class TestAudioGenerator {
 public:
  // `victims` may be empty when only victim-free audio is made. Pools must outlive this.
  TestAudioGenerator(const AudioPool& uav, const AudioPool& ambience, const AudioPool& victims,
                     const ScenarioConfig& scenario, double full_scale_db_spl, const TestAudioOptions& options,
                     int64_t lead_in_samples = 0);
  int64_t lead_in_samples() const { return lead_in_samples_; }

  // Deterministic per seed. Throws if a victim is asked for and the victim pool has fewer
  // than two recordings (clips must come from different recordings).
  TestAudio Make(uint64_t seed, double distance_m, bool with_victim) const;

  // SNR mode: as Make(seed, d, with_victim) (same background, clips and victim position),
  // with the victim scaled so that SpanSnrDb(victim, background, span) == snr_db (to float
  // rounding); distance_m is NaN, target_snr_db = snr_db. Without a victim it is Make's
  // victim-free audio. Throws InputError when the victim or the background is silent
  // across the span (no gain reaches the SNR), ConfigError when snr_db is not finite.
  TestAudio MakeAtSnr(uint64_t seed, double snr_db, bool with_victim = true) const;

 private:
  // Distance mode when target_snr_db is NaN, SNR mode otherwise.
  TestAudio MakeScaled(uint64_t seed, bool with_victim, double distance_m, double target_snr_db) const;
  std::vector<float> VictimClip(Rng& rng, size_t recording, int64_t length) const;

  const AudioPool& uav_;
  const AudioPool& ambience_;
  const AudioPool& victims_;
  ScenarioConfig scenario_;
  double full_scale_db_spl_;
  TestAudioOptions options_;
  int64_t lead_in_samples_ = 0;
};

}  // namespace skyear
