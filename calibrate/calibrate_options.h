// Options of calibration (the `calibrate:` section of a config): how the labelled
// test-audio sets are built and scored, the candidate scorings and the threshold policy.
// The detection experiment's own options are evaluation/evaluate_options.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "calibrate/threshold_policy.h"

namespace skyear {

struct CalibrateOptions {
  ThresholdPolicyOptions threshold;  // policy, target_far_per_hour, gamma_quantile
  int victims_per_height = 50;       // test audios with a victim, per scenario height
  int victim_free = 100;             // test audios without
  double hop_seconds = 0.5;          // sliding-clip hop when scoring a test audio
  double victim_fraction = 0.5;      // share of victim recording groups reserved for calibration
  double background_fraction = 0.5;  // share of held-out UAV / ambience recording groups, likewise
  double window_overlap = 0.5;       // window-level positives: at least this share inside the span
  double pauc_max_fpr = 0.1;
  // Candidate scorings (every mode x space); the highest window AUC wins.
  std::vector<std::string> score_modes = {"complementary", "fixed"};
  std::vector<std::string> score_spaces = {"normalized", "input"};
  // Score norms (MaeOptions::score_norm); zscore and mahalanobis only where every patch is
  // scored, against statistics of `statistics_audios` victim-free test audios of the
  // calibration recordings at seeds of their own.
  std::vector<std::string> score_norms = {"raw", "zscore", "mahalanobis"};
  int statistics_audios = 50;
  int64_t seed = 0;
  int batch_size = 64;               // windows per MAE call

  template <class V>
  void Visit(V& v) {
    threshold.Visit(v);
    v("victims_per_height", victims_per_height);
    v("victim_free", victim_free);
    v("hop_seconds", hop_seconds);
    v("victim_fraction", victim_fraction);
    v("background_fraction", background_fraction);
    v("window_overlap", window_overlap);
    v("pauc_max_fpr", pauc_max_fpr);
    v("score_modes", score_modes);
    v("score_spaces", score_spaces);
    v("score_norms", score_norms);
    v("statistics_audios", statistics_audios);
    v("seed", seed);
    v("batch_size", batch_size);
  }
  void Validate() const;
};

}  // namespace skyear
