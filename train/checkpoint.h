// Writing and loading the LibTorch parts of a checkpoint (see checkpoint_state.h for the
// layout): atomic checkpoint folders for the trainer, and a trained MAE for calibration.
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <memory>
#include <string>

#include "model/mae.h"
#include "train/checkpoint_state.h"

namespace skyear {

// Writes <dir>/<name>/ atomically: a temporary folder, then renames (the old copy is kept
// as <name>.old until the new one is in place). `optimizer` may be null (best/).
void WriteCheckpointDir(const std::filesystem::path& dir, const std::string& name, Mae& mae,
                        torch::optim::Optimizer* optimizer, const CheckpointState& state);

// torch::jit::load with an InputError naming the file for anything unreadable.
torch::jit::Module LoadModule(const std::filesystem::path& file);

// The trained MAE of `info`, scoring as `choice` says. The weights do not depend on rho or
// on the masks' shape, so only the score masks (and the encoder's visible count) change;
// the module is for scoring, not for training.
std::unique_ptr<Mae> LoadTrainedMae(const TrainedModelInfo& info, const ScoreChoice& choice = {});

}  // namespace skyear
