// The Sentinel's detector for calibration and evaluation: each window's log-Mel clip
// (computed exactly as the runtime computes one clip) scored by the MAE's deterministic
// D_re, in batches.
#pragma once

#include <memory>

#include "calibrate/window_detector.h"
#include "frontend/log_mel.h"
#include "model/mae.h"

namespace skyear {

class MaeDetector : public WindowDetector {
 public:
  MaeDetector(std::unique_ptr<Mae> mae, const FrontendOptions& frontend, int batch_size = 64);
  std::string name() const override { return "mae"; }
  std::vector<double> ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) override;
  Mae& mae() { return *mae_; }

 private:
  std::unique_ptr<Mae> mae_;
  LogMel frontend_;
  int batch_size_;
};

}  // namespace skyear
