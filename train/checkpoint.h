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

// The trained MAE of `info`, scoring with `score_mode`, `score_space` and `score_norm`
// (empty: the trained options') and hiding `score_mask_ratio` of the patches per score pass
// (negative: the training rho). The weights do not depend on rho, so only the score masks
// (and the encoder's visible count) change; the module is for scoring, not for training.
std::unique_ptr<Mae> LoadTrainedMae(const TrainedModelInfo& info, const std::string& score_mode = "",
                                    const std::string& score_space = "", const std::string& score_norm = "",
                                    double score_mask_ratio = -1);

}  // namespace skyear
