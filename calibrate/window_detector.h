// A detector that scores every sliding window of a waveform at the model rate; higher
// means "more like a victim". The MAE and the baselines all go through this interface, so
// they are calibrated and evaluated by the same harness on the same audio.
#pragma once

#include <string>
#include <vector>

#include "calibrate/scored_audio.h"

namespace skyear {

class WindowDetector {
 public:
  virtual ~WindowDetector() = default;
  virtual std::string name() const = 0;
  // One score per window of `layout` (layout.Count(audio.size()) values).
  virtual std::vector<double> ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) = 0;

  // A detector may give several scores per window from one computation (the MAE: one per
  // score space); outputs() names them, ScoreWindowOutputs returns one vector per output.
  virtual std::vector<std::string> outputs() const { return {name()}; }
  virtual std::vector<std::vector<double>> ScoreWindowOutputs(const std::vector<float>& audio, const WindowLayout& layout) {
    return {ScoreWindows(audio, layout)};
  }
};

}  // namespace skyear
