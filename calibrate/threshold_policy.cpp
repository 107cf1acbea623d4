// Threshold policies (see threshold_policy.h).
#include "calibrate/threshold_policy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "calibrate/gamma_fit.h"
#include "core/error.h"
#include "core/options.h"

namespace skyear {

void ThresholdPolicyOptions::Validate() const {
  RequireOneOf(policy, {"target-far", "max-balanced-accuracy", "gamma-quantile"}, "calibrate.policy");
  if (!(target_far_per_hour >= 0))
    throw ConfigError("calibrate.target_far_per_hour: expected >= 0, got " + std::to_string(target_far_per_hour));
  if (!(gamma_quantile > 0 && gamma_quantile < 1))
    throw ConfigError("calibrate.gamma_quantile: expected 0 < q < 1, got " + std::to_string(gamma_quantile));
}

namespace {

std::string Format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

ThresholdChoice TargetFar(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double target) {
  std::vector<double> candidates;
  double seconds = 0;
  for (const auto& a : audios)
    if (!a.has_victim) {
      candidates.insert(candidates.end(), a.window_scores.begin(), a.window_scores.end());
      seconds += a.duration_s;
    }
  std::sort(candidates.begin(), candidates.end(), std::greater<double>());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  // At the highest victim-free score nothing fires. Walk down while the constraint holds:
  // the false-alarm count is not monotone in the threshold (runs split and merge), so stop
  // at the first failure rather than take an isolated lower pass.
  const double allowed = target * seconds / 3600.0;
  double threshold = candidates.front();
  for (size_t i = 1; i < candidates.size(); ++i) {
    if (CountDetections(audios, layout, candidates[i]).false_alarm_events > allowed + 1e-9) break;
    threshold = candidates[i];
  }
  const DetectionCounts c = CountDetections(audios, layout, threshold);
  ThresholdChoice choice{threshold, "target-far", ""};
  choice.detail = Format("at most %.3g false alarms per hour over %.1f min of victim-free audio: %.0f allowed", target,
                         seconds / 60.0, std::floor(allowed + 1e-9)) +
                  Format(", %.0f raised (%.3g per hour)", c.false_alarm_events, c.false_alarms_per_hour());
  if (allowed < 1) choice.detail += "; too little audio to allow any, so no victim-free window may fire";
  return choice;
}

ThresholdChoice MaxBalancedAccuracy(const std::vector<ScoredAudio>& audios, const WindowLayout& layout) {
  std::vector<double> scores;
  bool pos = false;
  for (const auto& a : audios) {
    scores.push_back(AudioScore(a, layout));
    pos = pos || a.has_victim;
  }
  if (!pos) throw InputError("calibration: max-balanced-accuracy needs audio with victims, the set has none");
  std::sort(scores.begin(), scores.end());
  scores.erase(std::unique(scores.begin(), scores.end()), scores.end());
  // Candidates between consecutive audio scores, and below the lowest.
  std::vector<double> candidates = {scores.front() - 1e-6 * (std::fabs(scores.front()) + 1)};
  for (size_t i = 1; i < scores.size(); ++i) candidates.push_back(0.5 * (scores[i - 1] + scores[i]));
  double best = -1, threshold = candidates.front();
  for (double t : candidates) {  // ascending: ties go to the higher threshold (fewer false alarms)
    const double ba = CountDetections(audios, layout, t).balanced_accuracy();
    if (ba >= best) {
      best = ba;
      threshold = t;
    }
  }
  return {threshold, "max-balanced-accuracy", Format("audio-level balanced accuracy %.4f on the calibration set", best)};
}

ThresholdChoice GammaQuantileThreshold(const std::vector<ScoredAudio>& audios, double q) {
  std::vector<double> scores;
  for (const auto& a : audios)
    if (!a.has_victim) scores.insert(scores.end(), a.window_scores.begin(), a.window_scores.end());
  const GammaFit fit = FitGamma(scores);
  return {GammaQuantile(fit, q), "gamma-quantile",
          Format("gamma fit to %.0f victim-free window scores (shape %.4g, scale %.4g)", scores.size(), fit.shape,
                 fit.scale) +
              Format(", quantile %.4g", q)};
}

}  // namespace

ThresholdChoice ChooseThreshold(const std::vector<ScoredAudio>& audios, const WindowLayout& layout,
                                const ThresholdPolicyOptions& options) {
  options.Validate();
  bool any_free = false;
  for (const auto& a : audios) any_free = any_free || (!a.has_victim && !a.window_scores.empty());
  if (!any_free) throw InputError("calibration: the set has no scored victim-free audio");
  if (options.policy == "target-far") return TargetFar(audios, layout, options.target_far_per_hour);
  if (options.policy == "max-balanced-accuracy") return MaxBalancedAccuracy(audios, layout);
  return GammaQuantileThreshold(audios, options.gamma_quantile);
}

}  // namespace skyear
