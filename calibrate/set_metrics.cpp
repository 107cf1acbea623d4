// Set metrics (see set_metrics.h).
#include "calibrate/set_metrics.h"

#include <set>

#include "calibrate/metrics.h"

namespace skyear {

SetMetrics MeasureSet(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double threshold,
                      double window_overlap, double pauc_max_fpr) {
  SetMetrics m;
  m.threshold = threshold;
  m.counts = CountDetections(audios, layout, threshold);
  std::vector<double> scores;
  std::vector<int> labels;
  WindowLabels(audios, layout, window_overlap, &scores, &labels);
  for (int l : labels) (l ? m.positive_windows : m.negative_windows) += 1;
  m.auc = RocAuc(scores, labels);
  m.pauc = PartialRocAuc(scores, labels, pauc_max_fpr);
  std::vector<double> audio_scores;
  std::vector<int> audio_labels;
  std::set<double> heights;
  for (const auto& a : audios) {
    audio_scores.push_back(AudioScore(a, layout));
    audio_labels.push_back(a.has_victim ? 1 : 0);
    if (a.has_victim) heights.insert(a.height_m);
  }
  m.audio_auc = RocAuc(audio_scores, audio_labels);
  for (double h : heights) {
    const std::vector<ScoredAudio> at = AtHeight(audios, h);
    HeightMetrics hm;
    hm.counts = CountDetections(at, layout, threshold);
    WindowLabels(at, layout, window_overlap, &scores, &labels);
    hm.auc = RocAuc(scores, labels);
    hm.pauc = PartialRocAuc(scores, labels, pauc_max_fpr);
    double snr = 0;
    int n = 0;
    for (const auto& a : at)
      if (a.has_victim) {
        snr += a.snr_db;
        ++n;
      }
    hm.mean_snr_db = n ? snr / n : 0.0;
    m.by_height[h] = hm;
  }
  return m;
}

}  // namespace skyear
