// The per-scenario MAE trainer (`skyear train`): online mixes of the scenario's training
// recordings, AdamW with warm-up + cosine, validation on held-out recordings every epoch,
// atomic checkpoints (last and best) that resume exactly.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "train/checkpoint_state.h"

namespace skyear {

struct TrainRequest {
  std::filesystem::path config_file;
  std::vector<std::string> overrides;
  std::string manifest;                 // empty: train.manifest of the config
  std::string scenario;                 // empty: train.scenario of the config
  std::string model_preset;             // empty: train.model_preset
  std::optional<double> mask_ratio;     // --mask-ratio
  std::optional<int> epochs;            // --epochs
  std::optional<int64_t> seed;          // --seed
  std::filesystem::path out;            // empty: checkpoints/<scenario>_<preset>_rho<rho>
  bool resume = false;
  int threads = 0;                      // data threads for loading pools
};

struct TrainResult {
  std::filesystem::path out;
  std::vector<EpochRecord> history;
  int best_epoch = 0;
  double best_val_loss = 0;
  bool early_stopped = false;
  bool already_complete = false;
  std::string describe;  // how the result was obtained (config, seed, data, model)
};

// Throws ConfigError / InputError naming the culprit; never replaces a good checkpoint
// with a partial one.
TrainResult Train(const TrainRequest& request);

}  // namespace skyear
