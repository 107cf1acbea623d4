// How D_th is chosen from a scored calibration set. Policies:
//   target-far             the lowest threshold at which victim-free audio raises at most X
//                          false alarms per hour, and at every higher threshold too
//                          (highest detection under the constraint); the default, X = 1.
//                          The calibration audio's own false alarms say little about new
//                          audio: the highest score of n audios is crossed by a new audio
//                          of the same kind with probability 1 / (n + 1), about 3 per hour
//                          at 100 x 12 s, and far more often by audio from recordings
//                          calibration never heard. So D_th is also no lower than: with
//                          tail exponential (the default) or gpd, where a tail fit to the
//                          victim-free false-alarm peaks puts the rate X; with
//                          recording-shift, where the recordings' own spread says audio
//                          from new recordings raises X (see FitRecordingShift); with
//                          empirical, the rule alone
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
  // target-far: empirical (the calibration audio's own false alarms only), or also a rule for
  // what calibration could not hear: exponential, the default (a tail fit of shape 0 to the
  // false-alarm peaks, steady on a few dozen of them; on held-out recordings the only rule
  // measured that kept 1 per hour for every model, docs/results "threshold_tail", though
  // conservative on the MAE's bounded tail), recording-shift (FitRecordingShift: audio from
  // new background recordings; on the same held-out hour it kept the target for 10 of 14
  // models, the default rho 0.1 among them, 5.8 dB more sensitive there, but not for rho
  // 0.6 and 0.75-0.9, whose held-out recordings spread wider than calibration's; falls back
  // to exponential when the windows' recordings are unknown), or gpd (shape fitted too).
  // tail_fraction: the share of victim-free windows above the tail fit's base level, whose
  // runs of consecutive windows are the fitted peaks.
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

// How high a threshold must be for audio from background recordings calibration never
// heard. A detector's scores move with the recording (the rotor and the wind of one flight
// are not another's), and calibration hears a handful of recordings, so the highest score
// it saw says little about a new one. Model: a window's score is its recording's offset
// (the median of that recording's victim-free windows) plus a residual whose distribution
// all recordings share. The residuals give the false-alarm rate f(x) of a recording at
// offset 0 as measured (runs of windows above x per hour, made non-increasing); a new
// recording's offset is drawn from the offsets' predictive distribution, Student-t with
// G - 1 degrees of freedom around their mean with scale sd * sqrt(1 + 1/G) (the spread is
// estimated from G recordings, so a new one can lie well beyond the highest). The level is
// the lowest T whose expected rate over new recordings, E[f(T - offset)], is at most the
// target. Needs each victim-free window's recording (ScoredAudio::window_recordings).
struct RecordingShiftFit {
  static constexpr int kMinRecordings = 3;  // fewer: no fit (level NaN)
  int recordings = 0;
  double offset_mean = 0.0;
  double offset_sd = 0.0;          // between the recordings' offsets (n - 1)
  double residual_max = 0.0;       // the highest window above its own recording's offset
  double level = 0.0;              // NaN when not fitted
  bool labelled = false;           // every victim-free window names its recording
};
RecordingShiftFit FitRecordingShift(const std::vector<ScoredAudio>& audios, double target_per_hour);

// P(T > t) for Student's t with nu >= 1 degrees of freedom (closed forms for integer nu).
double StudentTSurvival(double t, int nu);

// Throws InputError when the set lacks what the policy needs (victim-free audio for all;
// victim audio for max-balanced-accuracy).
ThresholdChoice ChooseThreshold(const std::vector<ScoredAudio>& audios, const WindowLayout& layout,
                                const ThresholdPolicyOptions& options);

}  // namespace skyear
