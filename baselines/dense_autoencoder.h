// Baseline: the DCASE 2020 Task 2 dense autoencoder. Input: `context_frames` consecutive
// log-Mel frames stacked (5 x 64 = 320 values), normalised by the training statistics;
// `hidden_layers` Linear-BatchNorm-ReLU layers of `hidden` units, a `bottleneck`, the
// mirror image, and a linear output. Trained with Adam on the MSE over the scenario's
// training mixes; a window's score is the mean MSE over the stacked vectors of its clip.
#pragma once

#include <cstdint>
#include <memory>

#include "calibrate/error_statistics.h"
#include "calibrate/window_detector.h"
#include "datasets/foreground.h"
#include "datasets/mixer.h"
#include "frontend/log_mel.h"

namespace skyear {

struct DenseAutoencoderOptions {
  int context_frames = 5;
  int hidden = 128;
  int hidden_layers = 4;
  int bottleneck = 8;
  int epochs = 10;
  int training_mixes = 512;  // 0.96 s training mixes; each gives n_frames - context + 1 vectors
  int batch_size = 512;
  double learning_rate = 1e-3;
  int64_t seed = 0;
  // The MAE's denoising target (train.foreground), offered to this baseline too so that the
  // comparison stays fair: the sound is added to the input vectors, the clean ones are the
  // target. probability 0: the DCASE baseline as published.
  ForegroundOptions foreground;

  template <class V>
  void Visit(V& v) {
    v("context_frames", context_frames);
    v("hidden", hidden);
    v("hidden_layers", hidden_layers);
    v("bottleneck", bottleneck);
    v("epochs", epochs);
    v("training_mixes", training_mixes);
    v("batch_size", batch_size);
    v("learning_rate", learning_rate);
    v("seed", seed);
    v("foreground", foreground);
  }
  void Validate(int n_frames) const;
};

class DenseAutoencoderDetector : public WindowDetector {
 public:
  // Trains on `mixer` samples [0, training_mixes) (the scenario's training recordings).
  DenseAutoencoderDetector(const FrontendOptions& frontend, const DenseAutoencoderOptions& options,
                           const TrainingMixer& mixer, int threads);
  ~DenseAutoencoderDetector() override;
  std::string name() const override { return "dense-ae"; }
  // The DCASE score: the mean squared error over the window's stacked vectors.
  std::vector<double> ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) override;
  double final_training_loss() const { return final_loss_; }

  // The same normalised scorings the MAE is offered (MaeOptions::score_norm), on the window's
  // per-mel-band error vector (squared error of each band, averaged over frames and context
  // positions) against victim-free statistics: with SetStatistics, outputs() are
  // dense-ae (raw), dense-ae/zscore (top-K% z-score mean, K = top_k_percent) and
  // dense-ae/mahalanobis, as DCASE 2023's baseline offers a Mahalanobis mode, until
  // ChooseScoring keeps one (calibration picks by window AUC, as for the MAE); then
  // ScoreWindows gives that one.
  std::vector<std::vector<double>> ErrorVectors(const std::vector<float>& audio, const WindowLayout& layout);
  void SetStatistics(const ErrorStatistics& stats, double top_k_percent);
  void ChooseScoring(const std::string& norm);  // raw | zscore | mahalanobis
  const std::string& scoring() const { return scoring_; }
  std::vector<std::string> outputs() const override;
  std::vector<std::vector<double>> ScoreWindowOutputs(const std::vector<float>& audio, const WindowLayout& layout) override;

 private:
  struct Net;
  LogMel frontend_;
  DenseAutoencoderOptions options_;
  std::unique_ptr<Net> net_;
  double mean_ = 0, std_ = 1, final_loss_ = 0;
  ErrorStatistics statistics_;
  int top_k_ = 1;
  std::string scoring_ = "raw";
  bool choosing_ = false;  // statistics set, no scoring chosen yet: every norm is an output
  // Per window: the DCASE score and the per-band error vector.
  void Errors(const std::vector<float>& audio, const WindowLayout& layout, std::vector<double>* scores,
              std::vector<std::vector<double>>* vectors);
};

}  // namespace skyear
