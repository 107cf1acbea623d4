// How D_th is chosen from a scored calibration set. Policies:
//   target-far             the lowest threshold at which victim-free audio raises at most X
//                          false alarms per hour, and at every higher threshold too
//                          (highest detection under the constraint); the default, X = 1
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

  template <class V>
  void Visit(V& v) {
    v("policy", policy);
    v("target_far_per_hour", target_far_per_hour);
    v("gamma_quantile", gamma_quantile);
  }
  void Validate() const;
};

struct ThresholdChoice {
  double threshold = 0.0;
  std::string policy;
  std::string detail;  // one line: what the policy measured to pick the threshold
};

// Throws InputError when the set lacks what the policy needs (victim-free audio for all;
// victim audio for max-balanced-accuracy).
ThresholdChoice ChooseThreshold(const std::vector<ScoredAudio>& audios, const WindowLayout& layout,
                                const ThresholdPolicyOptions& options);

}  // namespace skyear
