// Options of calibration and evaluation (the `calibrate:` and `evaluate:` sections of a
// config): how the labelled test-audio sets are built and scored, the threshold policy,
// and the baselines evaluated beside the MAE.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "calibrate/band_energy.h"
#include "calibrate/dense_autoencoder.h"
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
    v("seed", seed);
    v("batch_size", batch_size);
  }
  void Validate() const;
};

struct EvaluateOptions {
  int count = 100;  // test audios with a victim per height, and victim-free audios
  int64_t seed = 0;
  std::vector<std::string> baselines = {"band-energy", "dense-ae"};
  BandEnergyOptions band_energy;
  DenseAutoencoderOptions dense_ae;

  template <class V>
  void Visit(V& v) {
    v("count", count);
    v("seed", seed);
    v("baselines", baselines);
    v("band_energy", band_energy);
    v("dense_ae", dense_ae);
  }
  void Validate() const;
};

}  // namespace skyear
