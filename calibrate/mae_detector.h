// The Sentinel's detector for calibration and evaluation: each window's log-Mel clip
// (computed exactly as the runtime computes one clip) scored by the MAE in batches. One
// detector gives several scorings from the same score passes: every requested score space
// (normalized | input) with every requested score norm (raw D_re | zscore | mahalanobis,
// MaeOptions::score_norm), the normalised ones against victim-free statistics per space.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "calibrate/error_statistics.h"
#include "calibrate/window_detector.h"
#include "frontend/log_mel.h"
#include "model/mae.h"
#include "runtime/score_precision.h"

namespace skyear {

// One scoring of a window: its score space and norm.
struct MaeScoring {
  std::string space = "normalized";
  std::string norm = "raw";
  std::string name() const { return space + "/" + norm; }  // "normalized/zscore"
  // band-zscore | band-mahalanobis: the error map first averaged over time, one value per
  // frequency row of patches, as the dense AE's per-band error vector.
  bool band() const { return norm.rfind("band-", 0) == 0; }
  // mel-zscore | mel-mahalanobis: each mel bin's pixel errors averaged over the frames.
  bool mel() const { return norm.rfind("mel-", 0) == 0; }
  // The statistics it is scored against: "normalized", "input", "<space>/band", "<space>/mel".
  std::string statistics_key() const { return band() ? space + "/band" : mel() ? space + "/mel" : space; }
};

// A patch error map [N] (n = freq_row * time_patches + time_col) averaged over time: [freq_rows].
std::vector<double> BandMeans(const std::vector<double>& map, int freq_patches, int time_patches);

class MaeDetector : public WindowDetector {
 public:
  // scorings: the outputs, in order; empty: the model's own space and norm. A normalised
  // scoring needs the statistics of its space (SetStatistics) before scoring.
  MaeDetector(std::unique_ptr<Mae> mae, const FrontendOptions& frontend, int batch_size = 64,
              std::vector<MaeScoring> scorings = {});
  std::string name() const override { return "mae"; }
  std::vector<double> ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) override;
  std::vector<std::string> outputs() const override;
  std::vector<std::vector<double>> ScoreWindowOutputs(const std::vector<float>& audio, const WindowLayout& layout) override;
  Mae& mae() { return *mae_; }
  // The numerics of the score passes (fp32 until set); the statistics' norms always run in
  // fp32 / fp64. Calibration sets the precision it records, evaluation the recorded one.
  void set_precision(ScorePrecision precision) { precision_ = precision; }
  ScorePrecision precision() const { return precision_; }

  // Per-window error maps of every window of `audio`, in both score spaces: [space][window][patch].
  std::vector<std::vector<std::vector<double>>> ErrorMaps(const std::vector<float>& audio, const WindowLayout& layout);
  // Per-window mel profiles (Mae::MelMaps) likewise: [space][window][mel bin].
  std::vector<std::vector<std::vector<double>>> MelProfiles(const std::vector<float>& audio, const WindowLayout& layout);
  // Both from one set of score passes (mels empty unless with_mels).
  struct WindowVectors {
    std::vector<std::vector<std::vector<double>>> maps, mels;
  };
  WindowVectors MapsAndProfiles(const std::vector<float>& audio, const WindowLayout& layout, bool with_mels);
  // key: MaeScoring::statistics_key(); the statistics of N patches, of the freq rows for
  // "/band", of the F mel bins for "/mel".
  void SetStatistics(const std::string& key, const ErrorStatistics& stats);

 private:
  torch::Tensor Clips(const std::vector<float>& audio, const WindowLayout& layout, int64_t first, int64_t count);
  // The patch maps and/or the mel profiles of every window.
  WindowVectors PerWindowVectors(const std::vector<float>& audio, const WindowLayout& layout, bool patch, bool mel);

  std::unique_ptr<Mae> mae_;
  LogMel frontend_;
  int batch_size_;
  ScorePrecision precision_ = ScorePrecision::kFp32;
  std::vector<MaeScoring> scorings_;
  std::map<std::string, Mae::ScoreStatistics> statistics_;  // by MaeScoring::statistics_key()
};

// The statistics as the model's buffers take them (float tensors).
Mae::ScoreStatistics ToScoreStatistics(const ErrorStatistics& stats);

}  // namespace skyear
