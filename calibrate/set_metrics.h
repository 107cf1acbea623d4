// Every metric of a scored set at a threshold, overall and per height: detection rate,
// false-alarm rate (per audio and per hour), balanced accuracy, window-level ROC AUC and
// standardised pAUC. Torch-free.
#pragma once

#include <map>
#include <vector>

#include "calibrate/audio_set.h"
#include "calibrate/scored_audio.h"

namespace skyear {

struct HeightMetrics {
  DetectionCounts counts;
  double auc = 0, pauc = 0;  // window level: this height's victim windows vs all victim-free windows
  double mean_snr_db = 0;
};

struct SetMetrics {
  double threshold = 0;
  DetectionCounts counts;    // all heights
  double auc = 0, pauc = 0;  // window level, all heights
  double audio_auc = 0;      // audio level (AudioScore)
  int positive_windows = 0, negative_windows = 0;
  std::map<double, HeightMetrics> by_height;
};

// Throws InputError when the set lacks victim or victim-free audio.
SetMetrics MeasureSet(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double threshold,
                      double window_overlap, double pauc_max_fpr);

// Per SNR of an SNR-mode set: the victim audios made at that SNR with every victim-free
// audio, measured at the threshold. `items` is AudioSetItems(spec), in the set's order.
std::map<double, HeightMetrics> MeasureBySnr(const std::vector<ScoredAudio>& audios, const std::vector<AudioSetItem>& items,
                                             const std::vector<double>& snrs, const WindowLayout& layout, double threshold,
                                             double window_overlap, double pauc_max_fpr);

}  // namespace skyear
