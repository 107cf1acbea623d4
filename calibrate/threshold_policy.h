// How D_th is chosen from a scored calibration set. Policies:
//   target-far             the lowest threshold at which victim-free audio raises at most X
//                          false alarms per hour, and at every higher threshold too
//                          (highest detection under the constraint); the default, X = 1.
//                          With tail: exponential (the default) or gpd, no lower than
//                          where a tail fit to the victim-free false-alarm peaks puts the
//                          rate X: 20 minutes of audio cannot show a rate of 1 per hour,
//                          and the highest score of n audios is crossed by a new audio of
//                          the same kind with probability 1 / (n + 1), about 3 per hour at
//                          100 x 12 s; tail: empirical, the rule alone
//   max-balanced-accuracy  the audio-level threshold maximising (TPR + TNR) / 2
//   gamma-quantile         DCASE style: a gamma fit to victim-free window scores, quantile q
// Torch-free.
#pragma once

#include <string>
#include <vector>

#include "calibrate/scored_audio.h"

namespace skyear {

struct ThresholdPolicyOptions {
  std::string policy = "target-far";  // target-far | max-balanced-accuracy | gamma-quantile
  double target_far_per_hour = 1.0;   // target-far: false alarms per hour of victim-free audio
  double gamma_quantile = 0.9;        // gamma-quantile: q (DCASE baselines use 0.9)
  // target-far: empirical (the calibration audio's own false alarms only), or also the rate
  // extrapolated by a tail fit (see above): exponential, the default (shape 0, light tails
  // such as distances and log errors; one parameter, so steady on a few dozen peaks; on
  // held-out recordings the only rule measured that kept 1 per hour, docs/results
  // "threshold_tail"), or gpd (shape fitted too). tail_fraction: the share of victim-free windows above the fit's base
  // level, whose runs of consecutive windows are the fitted peaks.
  std::string tail = "exponential";
  double tail_fraction = 0.05;

  template <class V>
  void Visit(V& v) {
    v("policy", policy);
    v("target_far_per_hour", target_far_per_hour);
    v("gamma_quantile", gamma_quantile);
    v("tail", tail);
    v("tail_fraction", tail_fraction);
  }
  void Validate() const;
};

struct ThresholdChoice {
  double threshold = 0.0;
  std::string policy;
  std::string detail;  // one line: what the policy measured to pick the threshold
};

// Peaks over a threshold in victim-free audio: every run of consecutive windows above
// `base` is one event (as target-far counts false alarms), its peak's excess over `base`
// one sample of a generalised Pareto distribution, fitted by probability-weighted moments
// (Hosking & Wallis 1987, robust for the few dozen peaks a calibration set has).
struct TailFit {
  static constexpr int kMinPeaks = 10;  // fewer: no fit (shape and scale 0)
  double base = 0.0;
  int peaks = 0;
  double rate_per_hour = 0.0;  // events above base per hour of victim-free audio
  double shape = 0.0;          // xi: < 0 a bounded tail, 0 exponential, > 0 heavy
  double scale = 0.0;          // sigma
  // The level crossed `rate` times per hour under the fit (base when rate >= rate_per_hour).
  double LevelAtRate(double rate) const;
};
// exponential: the shape held at 0 and the scale the mean excess (its maximum-likelihood
// estimate). Throws InputError without victim-free audio.
TailFit FitFalseAlarmTail(const std::vector<ScoredAudio>& audios, double tail_fraction, bool exponential = false);

// Throws InputError when the set lacks what the policy needs (victim-free audio for all;
// victim audio for max-balanced-accuracy).
ThresholdChoice ChooseThreshold(const std::vector<ScoredAudio>& audios, const WindowLayout& layout,
                                const ThresholdPolicyOptions& options);

}  // namespace skyear
