// Trainer options and learning-rate law (see train_options.h).
#include "train/train_options.h"

#include <cmath>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void TrainOptions::Validate() const {
  if (epochs < 1) throw ConfigError("train.epochs: expected >= 1, got " + std::to_string(epochs));
  if (batch_size < 1) throw ConfigError("train.batch_size: expected >= 1, got " + std::to_string(batch_size));
  if (samples_per_epoch < batch_size)
    throw ConfigError("train.samples_per_epoch: expected >= batch_size (" + std::to_string(batch_size) + "), got " +
                      std::to_string(samples_per_epoch));
  if (validation_samples < 1) throw ConfigError("train.validation_samples: expected >= 1");
  RequirePositive(base_lr, "train.base_lr");
  if (!(min_lr >= 0)) throw ConfigError("train.min_lr: expected >= 0");
  if (!(warmup_epochs >= 0)) throw ConfigError("train.warmup_epochs: expected >= 0");
  if (!(weight_decay >= 0)) throw ConfigError("train.weight_decay: expected >= 0");
  if (!(beta1 >= 0 && beta1 < 1 && beta2 >= 0 && beta2 < 1)) throw ConfigError("train.beta1/beta2: expected in [0, 1)");
  if (!(clip_grad_norm >= 0)) throw ConfigError("train.clip_grad_norm: expected >= 0");
  if (early_stop_patience < 0) throw ConfigError("train.early_stop_patience: expected >= 0");
  if (norm_samples < 1) throw ConfigError("train.norm_samples: expected >= 1");
  if (workers < 0) throw ConfigError("train.workers: expected >= 0");
  RequireOneOf(precision, {"auto", "fp32", "bf16"}, "train.precision");
}

double LearningRateAt(const TrainOptions& o, int64_t step) {
  const double warmup = o.warmup_epochs * o.steps_per_epoch();
  const double peak = o.peak_lr();
  if (step < warmup) return peak * (step + 1) / warmup;
  const double total = static_cast<double>(o.total_steps());
  const double progress = total > warmup ? (step - warmup) / (total - warmup) : 1.0;
  return o.min_lr + (peak - o.min_lr) * 0.5 * (1.0 + std::cos(M_PI * std::min(1.0, progress)));
}

}  // namespace skyear
