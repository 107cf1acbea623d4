// Every metric of a scored set at a threshold, overall and per height: detection rate,
// false-alarm rate (per audio and per hour), balanced accuracy, window-level ROC AUC and
// standardised pAUC. Torch-free.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <vector>

#include "calibrate/audio_set.h"
#include "calibrate/scored_audio.h"
#include "calibrate/threshold_policy.h"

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

// One candidate scoring of a calibration set, as the choice between candidates sees it.
struct CandidateMeasure {
  double auc = 0;                // window level
  double threshold = 0;          // what the threshold policy sets on this candidate
  DetectionCounts counts;        // audio level, at that threshold
  double balanced_accuracy() const { return counts.balanced_accuracy(); }
};

// The candidate's window AUC, and its detections at the threshold the policy sets on it.
CandidateMeasure MeasureCandidate(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double window_overlap,
                                  const ThresholdPolicyOptions& policy);

// {threshold, detection_rate, false_alarms_per_hour, balanced_accuracy}: calib.json's record of a candidate.
nlohmann::json OperatingPointJson(const CandidateMeasure& measure);

// How calibration chooses between candidate scorings (CalibrateOptions::choose_by):
//   operating-point  the highest balanced accuracy at the policy's own threshold, ties by
//                    window AUC: what the detector will do at D_th, which is what a user gets
//   auc              the highest window AUC (the bulk of the score distributions)
// Whether `a` is the better choice than `b`.
bool BetterCandidate(const CandidateMeasure& a, const CandidateMeasure& b, const std::string& choose_by);

// What choose_by compares: the balanced accuracy at D_th (operating-point) or the window AUC.
double ChoiceCriterion(const CandidateMeasure& measure, const std::string& choose_by);

// The candidate calibration keeps (an index into `measures`): the best by choose_by; with
// cost_tolerance > 0, the cheapest (`costs`, e.g. GFLOP per window) of those whose criterion
// lies within cost_tolerance of the best's, ties by BetterCandidate. Throws ConfigError for
// empty or mismatched inputs.
size_t ChooseCandidate(const std::vector<CandidateMeasure>& measures, const std::vector<double>& costs,
                       const std::string& choose_by, double cost_tolerance);

}  // namespace skyear
