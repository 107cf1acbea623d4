// Threshold policies (see threshold_policy.h).
#include "calibrate/threshold_policy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <numeric>

#include "calibrate/gamma_fit.h"
#include "core/error.h"
#include "core/options.h"
#include "runtime/adaptive_score.h"

namespace skyear {

void ThresholdPolicyOptions::Validate() const {
  RequireOneOf(policy, {"target-far", "max-balanced-accuracy", "gamma-quantile"}, "calibrate.policy");
  if (!(target_far_per_hour >= 0))
    throw ConfigError("calibrate.target_far_per_hour: expected >= 0, got " + std::to_string(target_far_per_hour));
  RequireOneOf(tail, {"empirical", "exponential", "gpd", "recording-shift"}, "calibrate.tail");
  if (!(tail_fraction > 0 && tail_fraction < 1))
    throw ConfigError("calibrate.tail_fraction: expected 0 < f < 1, got " + std::to_string(tail_fraction));
  if (!(gamma_quantile > 0 && gamma_quantile < 1))
    throw ConfigError("calibrate.gamma_quantile: expected 0 < q < 1, got " + std::to_string(gamma_quantile));
}

namespace {

std::string Format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

}  // namespace

double StudentTSurvival(double t, int nu) {
  if (nu < 1) throw ConfigError("StudentTSurvival: expected >= 1 degree of freedom, got " + std::to_string(nu));
  // A(x) = P(|T| < x), Abramowitz & Stegun 26.7.3 (nu odd) and 26.7.4 (nu even): finite sums
  // of positive terms in cos(theta), theta = atan(x / sqrt(nu)).
  const double x = std::fabs(t);
  const double theta = std::atan(x / std::sqrt(static_cast<double>(nu)));
  const double c2 = std::cos(theta) * std::cos(theta), sn = std::sin(theta);
  double a;
  if (nu % 2 == 0) {
    double term = 1.0, sum = 1.0;
    for (int k = 2; k <= nu - 2; k += 2) {
      term *= c2 * (k - 1.0) / k;
      sum += term;
    }
    a = sn * sum;
  } else {
    double sum = 0.0;
    if (nu > 1) {
      double term = std::cos(theta);
      sum = term;
      for (int k = 3; k <= nu - 2; k += 2) {
        term *= c2 * (k - 1.0) / k;
        sum += term;
      }
    }
    a = 2.0 / M_PI * (theta + sn * sum);
  }
  const double upper = 0.5 * (1.0 - a);
  return t >= 0 ? upper : 1.0 - upper;
}

namespace {

// Every window score of the set's victim-free audio, and how long that audio is.
struct VictimFreeWindows {
  std::vector<double> scores;
  double seconds = 0;
};
VictimFreeWindows GatherVictimFree(const std::vector<ScoredAudio>& audios) {
  VictimFreeWindows v;
  for (const auto& a : audios)
    if (!a.has_victim) {
      v.scores.insert(v.scores.end(), a.window_scores.begin(), a.window_scores.end());
      v.seconds += a.duration_s;
    }
  return v;
}

// The victim-free window scores of each background recording, and how long that audio is;
// labelled is false when any victim-free window's recording is unknown.
struct VictimFreeByRecording {
  std::map<int64_t, std::vector<double>> scores;
  double seconds = 0;
  bool labelled = true;
};
VictimFreeByRecording GatherVictimFreeByRecording(const std::vector<ScoredAudio>& audios) {
  VictimFreeByRecording v;
  for (const auto& a : audios) {
    if (a.has_victim) continue;
    v.seconds += a.duration_s;
    if (a.window_recordings.size() != a.window_scores.size()) {
      v.labelled = false;
      continue;
    }
    for (size_t w = 0; w < a.window_scores.size(); ++w) {
      if (a.window_recordings[w] < 0) v.labelled = false;
      v.scores[a.window_recordings[w]].push_back(a.window_scores[w]);
    }
  }
  return v;
}

}  // namespace

double TailFit::LevelAtRate(double rate) const {
  if (!(rate < rate_per_hour)) return base;
  if (rate <= 0) return shape < 0 ? base - scale / shape : HUGE_VAL;
  const double ratio = rate / rate_per_hour;  // survival probability above base
  if (std::fabs(shape) < 1e-9) return base - scale * std::log(ratio);
  return base + scale / shape * (std::pow(ratio, -shape) - 1.0);
}

TailFit FitFalseAlarmTail(const std::vector<ScoredAudio>& audios, double tail_fraction, bool exponential) {
  auto [all, seconds] = GatherVictimFree(audios);
  if (all.empty()) throw InputError("calibration: the set has no scored victim-free audio to fit a tail to");
  std::sort(all.begin(), all.end());
  TailFit fit;
  const size_t above = std::max<size_t>(1, static_cast<size_t>(std::llround(tail_fraction * all.size())));
  fit.base = all[all.size() - std::min(above, all.size())];
  // Below the base level, so that the windows at it count as above.
  fit.base = std::nextafter(fit.base, -HUGE_VAL);
  std::vector<double> excess;
  for (const auto& a : audios) {
    if (a.has_victim) continue;
    double peak = 0;
    bool in_run = false;
    for (double s : a.window_scores) {
      if (s > fit.base) {
        peak = in_run ? std::max(peak, s) : s;
        in_run = true;
      } else if (in_run) {
        excess.push_back(peak - fit.base);
        in_run = false;
      }
    }
    if (in_run) excess.push_back(peak - fit.base);
  }
  fit.peaks = static_cast<int>(excess.size());
  if (fit.peaks < TailFit::kMinPeaks) return fit;  // too few to fit: scale 0, the caller says so
  fit.rate_per_hour = fit.peaks / (seconds / 3600.0);
  std::sort(excess.begin(), excess.end());
  const double n = static_cast<double>(excess.size());
  if (exponential) {  // shape 0: the scale's maximum-likelihood estimate is the mean excess
    fit.scale = std::accumulate(excess.begin(), excess.end(), 0.0) / n;
    return fit;
  }
  double a0 = 0, a1 = 0;
  for (size_t i = 0; i < excess.size(); ++i) {
    const double p = (static_cast<double>(i + 1) - 0.35) / n;  // plotting position
    a0 += excess[i];
    a1 += (1.0 - p) * excess[i];
  }
  a0 /= n;
  a1 /= n;
  const double d = a0 - 2.0 * a1;
  if (!(d > 0) || !(a0 > 0)) {  // no spread among the peaks: nothing lies beyond the highest
    fit.shape = -1.0;
    fit.scale = excess.back();
    return fit;
  }
  fit.scale = 2.0 * a0 * a1 / d;
  fit.shape = 2.0 - a0 / d;
  return fit;
}

RecordingShiftFit FitRecordingShift(const std::vector<ScoredAudio>& audios, double target_per_hour) {
  RecordingShiftFit fit;
  fit.level = NAN;
  VictimFreeByRecording by_recording = GatherVictimFreeByRecording(audios);
  if (by_recording.seconds <= 0)
    throw InputError("calibration: the set has no scored victim-free audio to measure recordings on");
  fit.labelled = by_recording.labelled;
  fit.recordings = static_cast<int>(by_recording.scores.size());
  if (!fit.labelled || fit.recordings < RecordingShiftFit::kMinRecordings) return fit;

  std::map<int64_t, double> offset;
  for (auto& [recording, scores] : by_recording.scores) {
    offset[recording] = MedianOf(scores);
    fit.offset_mean += offset[recording];
  }
  const double g = fit.recordings;
  fit.offset_mean /= g;
  for (const auto& [recording, o] : offset) fit.offset_sd += (o - fit.offset_mean) * (o - fit.offset_mean);
  fit.offset_sd = std::sqrt(fit.offset_sd / (g - 1));

  // f(x): false-alarm runs of the residuals above x. Windows are switched on from the highest
  // residual down; each one opens a run, or joins (and may merge) its neighbours' runs.
  struct Window {
    double residual;
    size_t audio, index;
  };
  std::vector<Window> windows;
  std::vector<std::vector<char>> active;
  for (const auto& a : audios) {
    if (a.has_victim) continue;
    for (size_t w = 0; w < a.window_scores.size(); ++w)
      windows.push_back({a.window_scores[w] - offset.at(a.window_recordings[w]), active.size(), w});
    active.emplace_back(a.window_scores.size(), 0);
  }
  std::sort(windows.begin(), windows.end(), [](const Window& x, const Window& y) { return x.residual > y.residual; });
  fit.residual_max = windows.front().residual;
  // f is a step function: at each distinct residual level (descending) it rises by `step`
  // runs per hour (the run count made non-increasing in the level first).
  std::vector<double> levels, step;
  const double hours = by_recording.seconds / 3600.0;
  double events = 0, envelope = 0;
  for (size_t i = 0; i < windows.size(); ++i) {
    std::vector<char>& on = active[windows[i].audio];
    const size_t k = windows[i].index;
    const bool left = k > 0 && on[k - 1], right = k + 1 < on.size() && on[k + 1];
    events += 1.0 - (left ? 1.0 : 0.0) - (right ? 1.0 : 0.0);
    on[k] = 1;
    if (i + 1 == windows.size() || windows[i + 1].residual < windows[i].residual) {
      if (events > envelope) {
        levels.push_back(windows[i].residual);
        step.push_back((events - envelope) / hours);
        envelope = events;
      }
    }
  }
  // So E[f(T - offset)] = sum_j step_j P(offset > T - level_j), with the offset
  // mean + spread * t(G - 1): a finite sum, no integration grid to truncate the t's tails.
  const int nu = fit.recordings - 1;
  const double spread = fit.offset_sd * std::sqrt(1.0 + 1.0 / g);
  auto expected_rate = [&](double t) {
    double r = 0;
    for (size_t j = 0; j < levels.size(); ++j) {
      const double gap = t - fit.offset_mean - levels[j];
      r += step[j] * (spread > 0 ? StudentTSurvival(gap / spread, nu) : (gap < 0 ? 1.0 : 0.0));
    }
    return r;
  };
  // Bisection on [the lowest residual at the mean offset, far enough that the t's survival is
  // below the target over every run of the calibration audio]; the rate falls with the level.
  double lo = fit.offset_mean + windows.back().residual, hi = fit.offset_mean + fit.residual_max + 1e-9;
  for (int grow = 0; expected_rate(hi) > target_per_hour && grow < 200; ++grow) hi += std::max(spread, 1e-9) * (grow + 1);
  if (expected_rate(lo) <= target_per_hour) {
    fit.level = lo;
    return fit;
  }
  for (int it = 0; it < 200 && hi - lo > 1e-12 * (std::fabs(hi) + 1.0); ++it) {
    const double mid = 0.5 * (lo + hi);
    (expected_rate(mid) > target_per_hour ? lo : hi) = mid;
  }
  fit.level = hi;
  return fit;
}

namespace {

ThresholdChoice TargetFar(const std::vector<ScoredAudio>& audios, const WindowLayout& layout, double target,
                          const ThresholdPolicyOptions& options) {
  auto [candidates, seconds] = GatherVictimFree(audios);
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
  const VictimFreeByRecording by_recording = GatherVictimFreeByRecording(audios);
  const int heard = by_recording.labelled ? static_cast<int>(by_recording.scores.size()) : 0;
  if (heard > 0 && heard < RecordingShiftFit::kMinRecordings)
    choice.detail += Format("; the victim-free audio heard only %.0f background recording(s): nothing in it shows how far "
                            "other recordings move the scores, so the rate may not hold on them (calibrate on more recordings)",
                            heard);
  if (options.tail == "empirical") return choice;
  auto raise_to = [&](double level) {
    if (level > choice.threshold) {
      choice.detail += Format(", above the empirical %.6g: the threshold", choice.threshold);
      choice.threshold = level;
    } else {
      choice.detail += Format(", not above the empirical %.6g, which stays the threshold", choice.threshold);
    }
  };
  if (options.tail == "recording-shift") {
    const RecordingShiftFit shift = FitRecordingShift(audios, target);
    if (shift.labelled && shift.recordings >= RecordingShiftFit::kMinRecordings) {
      choice.detail += Format("; recording shift over %.0f background recordings: offsets (medians) mean %.4g, sd %.3g",
                              shift.recordings, shift.offset_mean, shift.offset_sd) +
                       Format(", residual peak %.4g: %.3g per hour from new recordings at %.6g", shift.residual_max,
                              target, shift.level);
      raise_to(shift.level);
      return choice;
    }
    choice.detail += shift.labelled
                         ? Format("; %.0f background recording(s), too few to measure a shift (3 needed): exponential tail instead",
                                  shift.recordings)
                         : std::string("; the windows' background recordings are unknown: exponential tail instead");
  }
  const bool exponential = options.tail != "gpd";
  const TailFit fit = FitFalseAlarmTail(audios, options.tail_fraction, exponential);
  if (fit.peaks < TailFit::kMinPeaks) {
    choice.detail += Format("; %.0f false-alarm peaks above the top %.3g%% of victim-free windows, too few for a tail "
                            "fit (10 needed): the empirical threshold stands, use more victim-free audio",
                            fit.peaks, 100.0 * options.tail_fraction);
    return choice;
  }
  const double level = fit.LevelAtRate(target);
  choice.detail += std::string(exponential ? "; exponential" : "; GPD") +
                   Format(" tail of %.0f false-alarm peaks above %.6g", fit.peaks, fit.base) +
                   Format(" (%.3g per hour), shape %.3g, scale %.4g", fit.rate_per_hour, fit.shape, fit.scale) +
                   Format(": %.3g per hour at %.6g", target, level);
  raise_to(level);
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
  const std::vector<double> scores = GatherVictimFree(audios).scores;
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
  if (options.policy == "target-far") return TargetFar(audios, layout, options.target_far_per_hour, options);
  if (options.policy == "max-balanced-accuracy") return MaxBalancedAccuracy(audios, layout);
  return GammaQuantileThreshold(audios, options.gamma_quantile);
}

}  // namespace skyear
