// The trainer's optimiser: AdamW with MAE's two parameter groups (weight decay on weight
// matrices, none on biases, norms and tokens). Include only from torch translation units.
#pragma once

#include <torch/torch.h>

#include <memory>

#include "model/mae.h"
#include "train/train_options.h"

namespace skyear {

std::unique_ptr<torch::optim::AdamW> MakeOptimizer(const Mae& mae, const TrainOptions& options);

// Sets the learning rate of every parameter group.
void SetLearningRate(torch::optim::Optimizer& optimizer, double lr);

}  // namespace skyear
