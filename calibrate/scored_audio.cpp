// Window labels and detection counts (see scored_audio.h).
#include "calibrate/scored_audio.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace skyear {

std::vector<ScoredAudio> WithAdaptiveScores(const std::vector<ScoredAudio>& audios, const AdaptiveScoreOptions& adaptive) {
  if (adaptive.identity()) return audios;
  std::vector<ScoredAudio> out = audios;
  for (auto& a : out) {
    if (static_cast<int>(a.lead_in_scores.size()) < adaptive.warmup_windows())
      throw ConfigError("adaptive score " + adaptive.Describe() + ": test audio seed " + std::to_string(a.seed) + " has " +
                        std::to_string(a.lead_in_scores.size()) + " lead-in windows, the score needs " +
                        std::to_string(adaptive.warmup_windows()) + " (make the set with a lead-in of that many hops)");
    a.window_scores = AdaptScores(a.lead_in_scores, a.window_scores, adaptive);
  }
  return out;
}

double VictimOverlapSeconds(const ScoredAudio& audio, const WindowLayout& layout, int64_t w) {
  if (!audio.has_victim) return 0.0;
  const double begin = std::max(audio.victim_start_s, layout.StartSeconds(w));
  const double end = std::min(audio.victim_end_s, layout.EndSeconds(w));
  return std::max(0.0, end - begin);
}

double AudioScore(const ScoredAudio& audio, const WindowLayout& layout) {
  double best = -INFINITY;
  for (size_t w = 0; w < audio.window_scores.size(); ++w)
    if (!audio.has_victim || VictimOverlapSeconds(audio, layout, static_cast<int64_t>(w)) > 0)
      best = std::max(best, audio.window_scores[w]);
  return best;
}

void WindowLabels(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double min_overlap,
                  std::vector<double>* scores, std::vector<int>* labels) {
  scores->clear();
  labels->clear();
  const double needed = min_overlap * layout.ClipSeconds();
  for (const auto& a : audios)
    for (size_t w = 0; w < a.window_scores.size(); ++w) {
      if (!a.has_victim) {
        scores->push_back(a.window_scores[w]);
        labels->push_back(0);
      } else if (VictimOverlapSeconds(a, layout, static_cast<int64_t>(w)) >= needed - 1e-9) {
        scores->push_back(a.window_scores[w]);
        labels->push_back(1);
      }
    }
}

DetectionCounts CountDetections(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double threshold) {
  DetectionCounts c;
  for (const auto& a : audios) {
    if (a.has_victim) {
      ++c.victim_audios;
      if (AudioScore(a, layout) > threshold) ++c.detected;
      continue;
    }
    ++c.victim_free_audios;
    c.victim_free_seconds += a.duration_s;
    bool in_run = false, any = false;
    for (double s : a.window_scores) {
      const bool fires = s > threshold;
      if (fires && !in_run) ++c.false_alarm_events;
      in_run = fires;
      any = any || fires;
    }
    if (any) ++c.false_alarm_audios;
  }
  return c;
}

std::vector<ScoredAudio> AtHeight(const std::vector<ScoredAudio>& audios, double height_m) {
  std::vector<ScoredAudio> out;
  for (const auto& a : audios)
    if (!a.has_victim || std::fabs(a.height_m - height_m) < 1e-9) out.push_back(a);
  return out;
}

}  // namespace skyear
