// The Sentinel's detector for calibration and evaluation: each window's log-Mel clip
// (computed exactly as the runtime computes one clip) scored by the MAE's deterministic
// D_re, in batches; optionally in several score spaces from the same score passes.
#pragma once

#include <memory>

#include "calibrate/window_detector.h"
#include "frontend/log_mel.h"
#include "model/mae.h"

namespace skyear {

class MaeDetector : public WindowDetector {
 public:
  // spaces: the score spaces to output (normalized | input); empty: the model's own.
  MaeDetector(std::unique_ptr<Mae> mae, const FrontendOptions& frontend, int batch_size = 64,
              std::vector<std::string> spaces = {});
  std::string name() const override { return "mae"; }
  std::vector<double> ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) override;
  std::vector<std::string> outputs() const override { return spaces_; }
  std::vector<std::vector<double>> ScoreWindowOutputs(const std::vector<float>& audio, const WindowLayout& layout) override;
  Mae& mae() { return *mae_; }

 private:
  std::unique_ptr<Mae> mae_;
  LogMel frontend_;
  int batch_size_;
  std::vector<std::string> spaces_;
};

}  // namespace skyear
