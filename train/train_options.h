// Options of the trainer (the `train:` section of a config), and the learning-rate law.
#pragma once

#include <cstdint>
#include <string>

#include "datasets/foreground.h"

namespace skyear {

struct TrainOptions {
  std::string manifest;                // corpus manifest, relative to the config file; --manifest wins
  std::string scenario;                // --scenario wins
  std::string model_preset = "small";  // configs/model/<preset>.yaml; --model wins
  int epochs = 20;
  int batch_size = 64;
  int samples_per_epoch = 2048;   // fresh mixer samples per epoch
  int validation_samples = 256;   // fixed held-out mixes (validation recordings), same every epoch
  double base_lr = 1.5e-4;        // lr = base_lr * batch_size / 256
  double min_lr = 0.0;
  double warmup_epochs = 2.0;
  double weight_decay = 0.05;
  double beta1 = 0.9;
  double beta2 = 0.95;
  double clip_grad_norm = 1.0;    // 0: off
  int early_stop_patience = 0;    // epochs without a better validation loss; 0: off
  int norm_samples = 256;         // training mixes used for the input normalisation statistics
  int workers = 2;                // data-loader threads
  int64_t seed = 0;
  // Numerics of the training steps: auto (bf16 where the CPU has bf16 matrix products, else
  // fp32), fp32 or bf16. bf16 is LibTorch's CPU autocast around the forward pass (matrix
  // products in bfloat16); weights, gradients and the AdamW state stay fp32, and the
  // validation loss is computed in fp32 so that runs of either precision compare.
  std::string precision = "auto";
  // Synthetic sounds added to the encoder's input, the clean clip kept as the target
  // (datasets/foreground.h); probability 0 trains on background alone, as the paper.
  ForegroundOptions foreground;

  template <class V>
  void Visit(V& v) {
    v("manifest", manifest);
    v("scenario", scenario);
    v("model_preset", model_preset);
    v("epochs", epochs);
    v("batch_size", batch_size);
    v("samples_per_epoch", samples_per_epoch);
    v("validation_samples", validation_samples);
    v("base_lr", base_lr);
    v("min_lr", min_lr);
    v("warmup_epochs", warmup_epochs);
    v("weight_decay", weight_decay);
    v("beta1", beta1);
    v("beta2", beta2);
    v("clip_grad_norm", clip_grad_norm);
    v("early_stop_patience", early_stop_patience);
    v("norm_samples", norm_samples);
    v("workers", workers);
    v("seed", seed);
    v("precision", precision);
    v("foreground", foreground);
  }
  // The foreground's frequencies are checked against the sample rate by the trainer.
  void Validate() const;

  int steps_per_epoch() const { return samples_per_epoch / batch_size; }
  int64_t total_steps() const { return static_cast<int64_t>(epochs) * steps_per_epoch(); }
  double peak_lr() const { return base_lr * batch_size / 256.0; }
};

// MAE's schedule per iteration: linear warm-up to peak_lr over warmup_epochs, then a half
// cosine down to min_lr at the last step.
double LearningRateAt(const TrainOptions& options, int64_t step);

}  // namespace skyear
