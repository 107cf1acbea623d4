// Test audio reduced to what calibration and evaluation need: its label and victim span,
// and the detector's score for every window of a sliding 0.96 s clip. Detection and false
// alarms at a threshold, window-level labels for ROC metrics. Torch-free.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "runtime/adaptive_score.h"

namespace skyear {

// Sliding clips over a waveform: window w covers samples [w * hop, w * hop + clip).
// Every window count and position is computed here.
struct WindowLayout {
  int sample_rate = 16000;
  int64_t clip_samples = 15360;
  int64_t hop_samples = 8000;

  int64_t Count(int64_t samples) const { return samples < clip_samples ? 0 : 1 + (samples - clip_samples) / hop_samples; }
  int64_t Start(int64_t w) const { return w * hop_samples; }
  double StartSeconds(int64_t w) const { return static_cast<double>(Start(w)) / sample_rate; }
  double EndSeconds(int64_t w) const { return static_cast<double>(Start(w) + clip_samples) / sample_rate; }
  double ClipSeconds() const { return static_cast<double>(clip_samples) / sample_rate; }
};

struct ScoredAudio {
  uint64_t seed = 0;
  double height_m = 0.0;  // 0 for victim-free audio
  bool has_victim = false;
  double victim_start_s = 0.0, victim_end_s = 0.0;
  double snr_db = 0.0;
  double duration_s = 0.0;
  std::vector<std::string> victim_files;
  std::vector<double> window_scores;
  // The windows of the lead-in (the background just before the audio, on the same hop
  // grid), for a background-adaptive score; empty without one. Never counted as audio.
  std::vector<double> lead_in_scores;
  // For each window, the background UAV recording it heard longest (its index in the pool
  // the set was drawn from), so a threshold can be checked across recordings; empty when
  // the set was not made by the test-audio generator.
  std::vector<int64_t> window_recordings;
};

// Seconds of window w that fall inside the audio's victim span.
double VictimOverlapSeconds(const ScoredAudio& audio, const WindowLayout& layout, int64_t w);

// The lead-in of `windows` windows before an audio's first one (a background-adaptive
// score's warm-up), on the layout's hop grid.
inline int64_t LeadInSamples(int windows, const WindowLayout& layout) { return windows * layout.hop_samples; }

// The audios with their window scores replaced by the adaptive scores (each audio's
// lead-in windows first, as one stream); mode none returns them unchanged. Throws
// ConfigError when an audio's lead-in is shorter than the warm-up, which would leave
// windows without a score.
std::vector<ScoredAudio> WithAdaptiveScores(const std::vector<ScoredAudio>& audios, const AdaptiveScoreOptions& adaptive);

// The audio's score for detection: victim audio, the max over windows that overlap the
// victim span (a trigger elsewhere does not find the victim); victim-free audio, the max
// over all windows.
double AudioScore(const ScoredAudio& audio, const WindowLayout& layout);

// Window-level labelled scores for ROC metrics: windows of victim audio with at least
// `min_overlap` of their length inside the span are positives; every window of
// victim-free audio is a negative. Partly overlapping windows and the victim audio's
// background windows are left out.
void WindowLabels(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double min_overlap,
                  std::vector<double>* scores, std::vector<int>* labels);

// Outcomes at a threshold (a window triggers when its score > threshold).
struct DetectionCounts {
  int victim_audios = 0;
  int detected = 0;              // victim audios with a triggering window overlapping the span
  int victim_free_audios = 0;
  int false_alarm_audios = 0;    // victim-free audios with any triggering window
  int false_alarm_events = 0;    // runs of consecutive triggering windows in victim-free audio
  double victim_free_seconds = 0;

  double detection_rate() const { return victim_audios ? static_cast<double>(detected) / victim_audios : 0.0; }
  double false_alarm_rate() const {
    return victim_free_audios ? static_cast<double>(false_alarm_audios) / victim_free_audios : 0.0;
  }
  double false_alarms_per_hour() const {
    return victim_free_seconds > 0 ? false_alarm_events * 3600.0 / victim_free_seconds : 0.0;
  }
  double balanced_accuracy() const { return 0.5 * (detection_rate() + 1.0 - false_alarm_rate()); }
};

DetectionCounts CountDetections(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double threshold);

// The victim audios at one height (all victim-free audios are kept with them).
std::vector<ScoredAudio> AtHeight(const std::vector<ScoredAudio>& audios, double height_m);

}  // namespace skyear
