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
#include "train/distributed_env.h"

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
  // Fine-tune: start from this trained run's weights (its best/, or the folder given) and
  // input normalisation instead of a fresh initialisation; recorded in the checkpoint.
  std::filesystem::path init_from;
  int threads = 0;                      // data threads for loading pools
  // Data-parallel: join the job described by the torchrun/Slurm environment (see
  // distributed_env.h). train.batch_size is the global batch, split evenly over the ranks.
  bool distributed = false;
  DistributedOptions distributed_options;
};

struct TrainResult {
  std::filesystem::path out;
  std::vector<EpochRecord> history;
  int best_epoch = 0;
  double best_val_loss = 0;
  bool early_stopped = false;
  bool already_complete = false;
  std::string describe;  // how the result was obtained (config, seed, data, model)
  int rank = 0;          // this process's rank (0 unless distributed)
  int world_size = 1;
  bool loss_plot_written = false;  // loss.png is up to date (false: gnuplot missing or failed, warned)
};

// Throws ConfigError / InputError naming the culprit (DistributedError when a peer is
// lost); never replaces a good checkpoint with a partial one. Distributed, every rank
// returns the same history; only rank 0 writes the run folder.
TrainResult Train(const TrainRequest& request);

// Whether the run in `run_dir` was trained as `request` would train it: compares what makes the
// model (the resolved model and trainer options, epochs and numerics left out; the data sections
// that make its training audio: frontend, patch, corpus, mixer, array, scenario; the corpus and
// any parent run) between its config.yaml and the request's resolved configuration. Later
// stages' sections (calibrate, evaluate, search) are not compared: a changed calibration default
// does not make a trained model another one. Returns the first key path that differs (e.g.
// "train_resolved.foreground.probability"), "" when none does. Throws InputError when the run
// has no readable config.yaml, ConfigError as Train would for a bad request.
std::string TrainingDifference(const std::filesystem::path& run_dir, const TrainRequest& request);

}  // namespace skyear
