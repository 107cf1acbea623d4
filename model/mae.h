// The masked autoencoder of the Sentinel, after He et al. (facebookresearch/mae
// models_mae.py) for one-channel, non-square log-Mel input. It is a TorchScript module built
// from C++: parameters and buffers are registered from C++, and the methods are TorchScript
// source generated from the options (constants inlined). The same module is trained,
// checkpointed and exported, so there is one definition of the math.
//
// Methods of the module (imgs: [B, F, T] log-Mel in dB; noise: [B, N]):
//   loss(imgs, noise) -> scalar        per-patch MSE on masked patches (all when rho = 0)
//   denoise_loss(imgs, target, noise)  the same with the encoder seeing imgs and the errors
//                                      measured against target (train.foreground)
//   run(imgs, noise) -> (errors [B, N], mask [B, N] 1 = masked, pred [B, N, P*P])
//   error_parts(imgs) -> ([B, N], [B, N])  deterministic normalised-target errors (score
//                                      masks; -1 where no pass masks) and target variances
//   space_maps(imgs) -> (normalized [B, N], input [B, N])   per-patch errors in both score
//                                      spaces (input = normalized x (variance + 1e-6))
//   space_scores(imgs) -> ([B], [B])   D_re in both score spaces
//   error_map(imgs) -> [B, N]          per-patch errors in the options' score space
//   normalized_scores(maps, center, scale, precision) -> ([B], [B])   top-K% mean of the
//                                      log errors' z-scores, and their Mahalanobis distance / N
//   forward(imgs) -> [B]               the window score: D_re (score_norm raw, the top-K% mean
//                                      of error_map) or the normalised score of error_map
//                                      against the score_center/scale/precision buffers
//   band_scores(maps, center, scale, precision) -> ([B], [B])   the same of the band profile:
//                                      maps averaged over time, one value per frequency row
//   mel_maps(imgs) -> ([B, F], [B, F]) each mel bin's squared pixel error from the score
//                                      passes, averaged over frames, in both score spaces
//   mel_scores(profiles, center, scale, precision) -> ([B], [B])   the normalised scores of
//                                      mel profiles (score_norm mel-*)
//   maps_and_mels(imgs) -> (space_maps..., mel_maps...)   both from one set of score passes
//   patchify / unpatchify              [B, F, T] <-> [B, N, P*P]
#pragma once

#include <torch/script.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "frontend/frontend_options.h"
#include "model/mae_options.h"

namespace skyear {

class Mae {
 public:
  // A freshly initialised model (MAE initialisation, seeded). norm_mean/std: the input
  // normalisation statistics of the training corpus (dB).
  Mae(const MaeOptions& options, const PatchGrid& grid, double norm_mean, double norm_std, uint64_t init_seed);

  torch::jit::Module& module() { return module_; }
  const torch::jit::Module& module() const { return module_; }
  const MaeOptions& options() const { return options_; }
  const PatchGrid& grid() const { return grid_; }
  const MaeSizes& sizes() const { return sizes_; }

  torch::Tensor Loss(const torch::Tensor& imgs, const torch::Tensor& noise);
  // Encoder input imgs, errors against targets (same shape): the denoising loss.
  torch::Tensor Loss(const torch::Tensor& imgs, const torch::Tensor& targets, const torch::Tensor& noise);
  torch::Tensor ErrorMap(const torch::Tensor& imgs);
  // D_re in the normalized and the input score space, from one set of score passes.
  std::pair<torch::Tensor, torch::Tensor> SpaceScores(const torch::Tensor& imgs);
  torch::Tensor Score(const torch::Tensor& imgs);
  // Per-patch errors in the normalized and the input score space.
  std::pair<torch::Tensor, torch::Tensor> SpaceMaps(const torch::Tensor& imgs);

  // Victim-free statistics of the log error map (MaeOptions::score_norm): per-patch centre
  // and scale [N], and the precision matrix [N, N]. Identity until set.
  struct ScoreStatistics {
    torch::Tensor center, scale, precision;
  };
  // (z-score top-K mean, Mahalanobis / N) of error maps [B, N] against `stats`.
  std::pair<torch::Tensor, torch::Tensor> NormalizedScores(const torch::Tensor& maps, const ScoreStatistics& stats);
  // The same of the band profile (maps averaged over time, [B, freq_patches]) against
  // statistics of freq_patches dimensions (MaeOptions::score_norm band-*).
  std::pair<torch::Tensor, torch::Tensor> BandScores(const torch::Tensor& maps, const ScoreStatistics& stats);
  // Per-window mel profiles [B, F] in the normalized and the input score space: each mel
  // bin's squared pixel error from the score passes, averaged over the frames.
  std::pair<torch::Tensor, torch::Tensor> MelMaps(const torch::Tensor& imgs);
  // SpaceMaps and MelMaps from one set of score passes (half the cost of calling both), with
  // the same numbers as each.
  struct AllMaps {
    std::pair<torch::Tensor, torch::Tensor> patch, mel;
  };
  AllMaps MapsAndMels(const torch::Tensor& imgs);
  // (z-score top-K mean, Mahalanobis / F) of mel profiles against statistics of F dimensions
  // (MaeOptions::score_norm mel-*).
  std::pair<torch::Tensor, torch::Tensor> MelScores(const torch::Tensor& profiles, const ScoreStatistics& stats);
  // Throws InputError when the shapes do not fit the patch grid or a scale is not positive.
  void SetScoreStatistics(const ScoreStatistics& stats);
  ScoreStatistics GetScoreStatistics() const;

  // Trainable parameters split for AdamW: weight decay on weight matrices only; none on
  // biases and norms (as MAE's main_pretrain.py) and none on the cls and mask tokens (Sky-Ear's
  // choice: MAE pre-training does decay its tokens).
  std::vector<torch::Tensor> DecayParameters() const;
  std::vector<torch::Tensor> NoDecayParameters() const;
  int64_t NumParameters() const;

  // Copies parameter and buffer values from another module with the same layout (the
  // score masks excepted: they follow this model's options).
  void LoadStateFrom(const torch::jit::Module& other);

  // The TorchScript source of the top-level module (for docs and tests).
  const std::string& source() const { return source_; }

 private:
  std::vector<torch::Tensor> ParametersWhere(bool decayed) const;

  MaeOptions options_;
  PatchGrid grid_;
  MaeSizes sizes_;
  torch::jit::Module module_;
  std::string source_;
};

// MAE's fixed 2-D sin-cos positional embedding for a freq_patches x time_patches grid, with
// a zero row for the cls token: [1, 1 + N, dim]. The first dim/2 values encode the time
// index, the rest the frequency index.
torch::Tensor SinCosPositionalEmbedding(int dim, int freq_patches, int time_patches);

// The deterministic score masks: [passes, N] noise whose argsort keeps len_keep patches.
// complementary: a seeded order of the patches (MaeOptions::score_mask_shape: random, or
// whole time columns or frequency rows) cut into consecutive masked sets so every patch is
// masked once (the last pass wraps around); fixed: the first such set.
torch::Tensor ScoreNoise(const MaeOptions& options, const MaeSizes& sizes, const PatchGrid& grid);

}  // namespace skyear
