// Threshold calibration (`skyear calibrate`): a seeded calibration set of test audio with
// and without victims at the scenario's heights (or at victim-span SNRs), built from
// recordings the model never trained on, scored window by window with each candidate
// scoring (score mask shape x ratio x mode x space x norm x adaptive score); the one that
// does best at its own policy threshold (or, with choose_by auc, by window AUC) is kept with
// that D_th. Writes calib.json, the window scores and labels as HDF5 (calib_scores.h5) and
// calib.png, all atomically.
#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "calibrate/audio_set.h"
#include "calibrate/calibrate_options.h"
#include "calibrate/error_statistics.h"
#include "datasets/audio_pool.h"
#include "datasets/corpus.h"
#include "datasets/data_config.h"
#include "datasets/test_audio.h"
#include "runtime/score_precision.h"
#include "train/checkpoint_state.h"

namespace skyear {

// The config file with its calibrate section read and validated.
struct HarnessConfig {
  LoadedConfig config;
  CalibrateOptions calibrate;
};
HarnessConfig LoadHarnessConfig(const std::filesystem::path& file, const std::vector<std::string>& overrides);

// Throws ConfigError when the model's frontend or patch grid differ from the config's.
void CheckModelMatchesConfig(const TrainedModelInfo& model, const LoadedConfig& config);

// Canonical paths of the files the model trained on (its manifest, scenario and split), and
// for a fine-tuned model those its parent runs trained on.
// Throws InputError when the training manifest cannot be read: without it nothing proves
// that calibration audio is held out.
std::set<std::string> TrainingFiles(const TrainedModelInfo& model);

// Victim-free test audio of a model's training recordings, from which the normalised
// scores' statistics are fitted (MAE and dense AE alike). Not of the calibration recordings:
// fitted there, the statistics would hold only on the recordings the threshold is set on
// (measured: the dense AE's Mahalanobis score then raised 1185 false alarms per hour on the
// evaluation recordings), while from the training recordings every step crosses recordings
// (statistics -> threshold -> evaluation), so the candidate AUCs and the threshold see the
// shift the evaluation will see.
class StatisticsAudio {
 public:
  StatisticsAudio(const TrainedModelInfo& model, const TestAudioOptions& protocol, int threads);
  // Audio `index` of the statistics set of calibration seed `seed`:
  // DeriveSeed(seed, "statistics", index).
  TestAudio Make(int64_t seed, int index) const;
  // The training recordings' pools (the dense AE trains on mixes of them).
  const AudioPool& uav_pool() const { return uav_; }
  const AudioPool& ambience_pool() const { return amb_; }
  static constexpr const char* kSeedRule = "DeriveSeed(seed, \"statistics\", i), victim-free, the model's training recordings";

 private:
  CorpusSplit split_;
  AudioPool uav_, amb_, none_;
  TestAudioGenerator generator_;
};

struct CalibrateRequest {
  std::filesystem::path checkpoint;
  std::filesystem::path config_file;
  std::vector<std::string> overrides;
  std::string manifest;           // the corpus to build calibration audio from
  std::string scenario;           // optional: must equal the checkpoint's
  std::optional<std::string> policy;
  std::optional<double> target_far_per_hour;
  std::optional<std::string> tail;  // target-far tail rule: empirical | exponential | gpd
  std::filesystem::path out;      // calib.json; empty: <run>/calib.json
  int threads = 0;
};

// What evaluation needs from a calib.json.
struct CalibrationRecord {
  std::filesystem::path file;
  std::filesystem::path checkpoint;  // the weights folder it calibrated
  std::string config_hash, scenario, score_mode, score_space, policy;
  std::string score_norm = "raw";  // raw | zscore | mahalanobis
  AdaptiveScoreOptions adaptive;   // the chosen adaptive score (mode none before the key existed)
  std::vector<AdaptiveScoreOptions> adaptive_candidates = {AdaptiveScoreOptions{}};  // what calibration chose from (the baselines' too)
  std::string choose_by = "auc";   // how it chose (CalibrateOptions::choose_by); the baselines choose alike
  ErrorStatistics statistics;      // of the chosen scoring (empty for raw)
  std::string manifest;  // the corpus the calibration audio was built from
  double mask_ratio = 0, threshold = 0;  // the training rho
  double score_mask_ratio = 0;           // the rho of the score masks (the training rho unless a candidate won)
  std::string score_mask_shape = "random";  // which patches a score pass hides together (random before the key)
  ScorePrecision precision = ScorePrecision::kFp32;  // of the score passes D_th was set on (fp32 before the key)
  ScoreChoice scoring() const { return {score_mode, score_space, score_norm, score_mask_ratio, score_mask_shape}; }
  AudioSetSpec set;
  double hop_seconds = 0.5, window_overlap = 0.5, pauc_max_fpr = 0.1;
  ThresholdPolicyOptions threshold_options;
  std::set<std::string> victim_files;      // canonical paths of the victim recordings calibration used
  std::set<std::string> background_files;  // and of its UAV and ambience recordings
};

struct CalibrationResult {
  CalibrationRecord record;
  std::string summary;  // a few lines for the console: provenance and metrics
};

CalibrationResult Calibrate(const CalibrateRequest& request);

// Throws InputError naming the file and key for anything missing or malformed.
CalibrationRecord ReadCalibration(const std::filesystem::path& file);

}  // namespace skyear
