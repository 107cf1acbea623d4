// What a training run folder records, readable without LibTorch: the per-epoch history and
// resume state (state.json), and the trained model's identity and options (config.yaml) for
// calibration, evaluation and export.
//
// Run folder: config.yaml (resolved config), metrics.jsonl, train.log, loss.png, and
// last/ and best/, each {model.pt, state.json[, optimizer.pt]}.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "datasets/corpus.h"
#include "datasets/scenario.h"
#include "frontend/frontend_options.h"
#include "model/mae_options.h"

namespace skyear {

struct EpochRecord {
  int epoch = 0;
  int64_t step = 0;
  double lr = 0, train_loss = 0, val_loss = 0, samples_per_s = 0, seconds = 0;
  // Of `seconds`, the time inside the training steps (forward, backward, all-reduce, clip,
  // AdamW); the rest is waiting for the data loader's mixes and log-Mels.
  double step_seconds = 0;
};

struct CheckpointState {
  int epoch = 0;
  int64_t step = 0;
  int best_epoch = 0;
  double best_val_loss = INFINITY;
  int epochs_without_improvement = 0;
  double norm_mean = 0, norm_std = 1;
  std::string config_hash;
  std::string parent_run;          // fine-tuned from this weights folder (--init-from); empty: trained from scratch
  std::string parent_config_hash;  // and that run's config hash
  std::string precision = "fp32";  // the training steps' numerics (train.precision resolved); older runs: fp32
  std::vector<EpochRecord> history;
};

// One line of metrics.jsonl (and of state.json's history).
std::string EpochRecordJson(const EpochRecord& record);

inline constexpr const char* kCheckpointFormat = "skyear-checkpoint-1";

// Reads <dir>/state.json. A non-empty `expected_hash` must match the checkpoint's config
// hash (a resume of another run is refused). Throws InputError naming the file.
CheckpointState ReadCheckpointState(const std::filesystem::path& dir, const std::string& expected_hash = "");

// A trained model as calibration and export see it.
struct TrainedModelInfo {
  std::filesystem::path run_dir;      // holds config.yaml
  std::filesystem::path weights_dir;  // best/ (or the folder given)
  CheckpointState state;
  std::string manifest;               // the training corpus
  std::string model_preset;
  int planned_epochs = 0;    // train_resolved.epochs
  int completed_epochs = 0;  // of last/ (a run still training has fewer than planned)
  FrontendOptions frontend;
  PatchOptions patch;
  CorpusOptions corpus;               // includes the train/validation split
  ScenarioConfig scenario;
  MaeOptions model;
  double full_scale_db_spl = 120.0;

  bool complete() const { return completed_epochs >= planned_epochs; }
  std::string Describe() const;  // one line: run, scenario, preset, rho, epoch, hash
};

// `dir` is a run folder (its best/ is used) or one of its best/ or last/ folders. Throws
// InputError naming the file and field that is missing or wrong.
TrainedModelInfo ReadTrainedModelInfo(const std::filesystem::path& dir);

// How a trained MAE scores, where it differs from its training options (calibration's
// choice): empty strings keep the trained option, a negative ratio the training rho.
struct ScoreChoice {
  std::string mode, space, norm;
  double mask_ratio = -1;  // the share of patches each score pass hides
  std::string mask_shape;  // random | time | frequency (MaeOptions::score_mask_shape)
};

}  // namespace skyear
