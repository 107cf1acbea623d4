// Options of calibration (the `calibrate:` section of a config): how the labelled
// test-audio sets are built and scored, the candidate scorings and the threshold policy.
// The detection experiment's own options are evaluation/evaluate_options.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "calibrate/threshold_policy.h"
#include "runtime/adaptive_score.h"

namespace skyear {

struct CalibrateOptions {
  ThresholdPolicyOptions threshold;  // policy, target_far_per_hour, gamma_quantile
  int victims_per_height = 50;       // test audios with a victim, per scenario height (or per SNR)
  // SNR mode (the default): the victim audios at these victim-span SNRs (dB) instead of the
  // scenario's heights, the victim scaled to each SNR (no propagation law); empty: at the
  // heights. The scoring is then chosen where detection is hard: at the desert heights under
  // the intensity law (span SNR 18 to 30 dB) every candidate reached a window AUC of 0.97 to
  // 0.99, so the choice said nothing about range (docs/calibration.md has the measurement).
  std::vector<double> snr_db = {-10, -5, 0, 5};
  int victim_free = 100;             // test audios without
  double hop_seconds = 0.5;          // sliding-clip hop when scoring a test audio
  double victim_fraction = 0.5;      // share of victim recording groups reserved for calibration
  double background_fraction = 0.5;  // share of held-out UAV / ambience recording groups, likewise
  double window_overlap = 0.5;       // window-level positives: at least this share inside the span
  double pauc_max_fpr = 0.1;
  // How the candidates below are compared (calibrate/set_metrics.h): operating-point, the
  // balanced accuracy each reaches at the threshold the policy sets on it (ties by window
  // AUC); or auc. The threshold sits in the victim-free scores' upper tail, which the AUC
  // barely sees: on the Bebop split the dense AE's AUC led the MAE's by 0.03 and its SNR90 by
  // 14 dB (docs/results: "Choosing by the operating point").
  std::string choose_by = "operating-point";
  // Cost-aware choice: among the candidates within this much of the best's choose_by
  // criterion (balanced accuracy or window AUC), the one with the cheapest score passes
  // (GFLOP per window, calibrate/scoring_cost.h); 0: the best, whatever it costs. It decides
  // only between candidates that differ in cost: score modes, and score_mask_ratios when given.
  double cost_tolerance = 0.01;
  // Candidate scorings (every shape x ratio x mode x space x norm x adaptive score).
  std::vector<std::string> score_modes = {"complementary", "fixed"};
  std::vector<std::string> score_spaces = {"normalized", "input"};
  // Score norms (MaeOptions::score_norm); zscore and mahalanobis only where every patch is
  // scored, against statistics of `statistics_audios` victim-free test audios of the
  // calibration recordings at seeds of their own.
  std::vector<std::string> score_norms = {"raw", "zscore", "mahalanobis", "mel-zscore", "mel-mahalanobis"};
  // Masking ratios to score with (candidates, each x mode x space x norm); empty: the
  // model's training rho only. The weights do not depend on rho, so a model trained at one
  // ratio can score at another: more patches hidden per pass means less of a victim's own
  // sound left visible to reconstruct it from.
  std::vector<double> score_mask_ratios = {};
  // Shapes of the score masks (MaeOptions::score_mask_shape), each x ratio x mode x space x
  // norm: random, time (whole time columns) or frequency (whole rows).
  std::vector<std::string> score_mask_shapes = {"random"};
  int statistics_audios = 50;
  // Background-adaptive scores (runtime/adaptive_score.h), each a candidate with every
  // scoring above (and with the baselines' in evaluation): none, the score as is; median, minus
  // the median of the windows before it; cfar, against their median and spread. With median
  // or cfar among them every test audio is preceded by the warm-up of its own background (a
  // lead-in).
  // Default none, 1/1: on the held-out split neither raised the calibration window AUC, and
  // the AUC choice took none, 1/1 over them (docs/results: "Background-adaptive score"); cfar
  // is what cut the false alarms on a held-out recording family, so it is the candidate to add
  // when the threshold must hold on recordings calibration never heard.
  std::vector<std::string> adaptive_modes = {"none"};
  CfarOptions cfar;
  // k-of-n candidates ("k/n"), each x adaptive mode: a window's score becomes the k-th largest
  // of the last n, as the Sentinel's confirmation, so D_th is set on what it will compare.
  std::vector<std::string> confirm = {"1/1"};
  int64_t seed = 0;
  // Windows per MAE call. Small on purpose: 64 windows x 10 score passes made activations of
  // ~115 MB, above glibc's mmap threshold (core/allocator.h), so every call faulted in fresh
  // pages: 2.7x slower per window in fp32 and 7x in bf16 than 8 windows (measured, docs/calibration.md).
  int batch_size = 8;
  // Numerics of the MAE's score passes (runtime/score_precision.h): auto (bf16 where the CPU
  // has bf16 matrix products, else fp32), fp32 or bf16. Recorded in calib.json and the
  // exported model, whose runtime scores the same way.
  std::string precision = "auto";

  template <class V>
  void Visit(V& v) {
    threshold.Visit(v);
    v("victims_per_height", victims_per_height);
    v("snr_db", snr_db);
    v("victim_free", victim_free);
    v("hop_seconds", hop_seconds);
    v("victim_fraction", victim_fraction);
    v("background_fraction", background_fraction);
    v("window_overlap", window_overlap);
    v("pauc_max_fpr", pauc_max_fpr);
    v("choose_by", choose_by);
    v("cost_tolerance", cost_tolerance);
    v("score_modes", score_modes);
    v("score_spaces", score_spaces);
    v("score_norms", score_norms);
    v("score_mask_ratios", score_mask_ratios);
    v("score_mask_shapes", score_mask_shapes);
    v("statistics_audios", statistics_audios);
    v("adaptive_modes", adaptive_modes);
    v("cfar", cfar);
    v("confirm", confirm);
    v("seed", seed);
    v("batch_size", batch_size);
    v("precision", precision);
  }
  void Validate() const;
  // Every adaptive_modes x confirm candidate, with this section's cfar options.
  std::vector<AdaptiveScoreOptions> AdaptiveCandidates() const;
  // The most warm-up windows any candidate needs (the set's lead-in).
  int LeadInWindows() const;
};

}  // namespace skyear
