// Set metrics (see set_metrics.h).
#include "calibrate/set_metrics.h"

#include <set>

#include "calibrate/metrics.h"
#include "core/error.h"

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

// Per SNR of an SNR-mode set: the victim audios made at that SNR with every victim-free
// audio, measured at the threshold. `items` is AudioSetItems(spec), in the set's order.
std::map<double, HeightMetrics> MeasureBySnr(const std::vector<ScoredAudio>& audios, const std::vector<AudioSetItem>& items,
                                             const std::vector<double>& snrs, const WindowLayout& layout, double threshold,
                                             double window_overlap, double pauc_max_fpr) {
  std::map<double, HeightMetrics> out;
  for (double snr : snrs) {
    std::vector<ScoredAudio> at;
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i < audios.size(); ++i)
      if (!items[i].has_victim || items[i].snr_db == snr) {
        at.push_back(audios[i]);
        if (items[i].has_victim) {
          sum += audios[i].snr_db;
          ++n;
        }
      }
    const SetMetrics m = MeasureSet(at, layout, threshold, window_overlap, pauc_max_fpr);
    HeightMetrics hm;
    hm.counts = m.counts;
    hm.auc = m.auc;
    hm.pauc = m.pauc;
    hm.mean_snr_db = n ? sum / n : 0.0;
    out[snr] = hm;
  }
  return out;
}

CandidateMeasure MeasureCandidate(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double window_overlap,
                                  const ThresholdPolicyOptions& policy) {
  CandidateMeasure c;
  std::vector<double> scores;
  std::vector<int> labels;
  WindowLabels(audios, layout, window_overlap, &scores, &labels);
  c.auc = RocAuc(scores, labels);
  c.threshold = ChooseThreshold(audios, layout, policy).threshold;
  c.counts = CountDetections(audios, layout, c.threshold);
  return c;
}

nlohmann::json OperatingPointJson(const CandidateMeasure& measure) {
  return {{"threshold", measure.threshold},
          {"detection_rate", measure.counts.detection_rate()},
          {"false_alarms_per_hour", measure.counts.false_alarms_per_hour()},
          {"balanced_accuracy", measure.balanced_accuracy()}};
}

bool BetterCandidate(const CandidateMeasure& a, const CandidateMeasure& b, const std::string& choose_by) {
  if (choose_by == "auc") return a.auc > b.auc;
  if (choose_by != "operating-point")
    throw ConfigError("calibrate.choose_by: expected operating-point or auc, got '" + choose_by + "'");
  // Balanced accuracy moves in steps of one audio; within a step the AUC decides.
  constexpr double kSameAccuracy = 1e-12;
  if (a.balanced_accuracy() > b.balanced_accuracy() + kSameAccuracy) return true;
  if (a.balanced_accuracy() < b.balanced_accuracy() - kSameAccuracy) return false;
  return a.auc > b.auc;
}

double ChoiceCriterion(const CandidateMeasure& measure, const std::string& choose_by) {
  if (choose_by == "auc") return measure.auc;
  if (choose_by != "operating-point")
    throw ConfigError("calibrate.choose_by: expected operating-point or auc, got '" + choose_by + "'");
  return measure.balanced_accuracy();
}

size_t ChooseCandidate(const std::vector<CandidateMeasure>& measures, const std::vector<double>& costs,
                       const std::string& choose_by, double cost_tolerance) {
  if (measures.empty()) throw ConfigError("ChooseCandidate: no candidates");
  if (costs.size() != measures.size())
    throw ConfigError("ChooseCandidate: " + std::to_string(costs.size()) + " costs for " + std::to_string(measures.size()) +
                      " candidates");
  if (!(cost_tolerance >= 0)) throw ConfigError("calibrate.cost_tolerance: expected >= 0");
  size_t best = 0;
  for (size_t i = 1; i < measures.size(); ++i)
    if (BetterCandidate(measures[i], measures[best], choose_by)) best = i;
  if (cost_tolerance == 0) return best;
  const double floor = ChoiceCriterion(measures[best], choose_by) - cost_tolerance - 1e-12;
  size_t chosen = best;
  for (size_t i = 0; i < measures.size(); ++i) {
    if (ChoiceCriterion(measures[i], choose_by) < floor) continue;
    if (costs[i] < costs[chosen] || (costs[i] == costs[chosen] && BetterCandidate(measures[i], measures[chosen], choose_by)))
      chosen = i;
  }
  return chosen;
}

}  // namespace skyear
