// Baseline: a band-energy detector. Frame energy in 300-4000 Hz (the mel filterbank's
// bands whose centres lie in the band, from the same log-Mel frontend) against a running
// noise floor that follows drops fast and rises slowly; a window's score is the mean ratio
// of frame energy to floor over its frames. No training. Torch-free.
#pragma once

#include "calibrate/window_detector.h"
#include "frontend/log_mel.h"

namespace skyear {

struct BandEnergyOptions {
  double f_low_hz = 300.0;
  double f_high_hz = 4000.0;
  double floor_rise_seconds = 3.0;  // time constant when the energy is above the floor
  double floor_fall_seconds = 0.1;  // time constant when it is below
  double floor_init_seconds = 0.5;  // the floor starts at the median energy of this lead-in

  template <class V>
  void Visit(V& v) {
    v("f_low_hz", f_low_hz);
    v("f_high_hz", f_high_hz);
    v("floor_rise_seconds", floor_rise_seconds);
    v("floor_fall_seconds", floor_fall_seconds);
    v("floor_init_seconds", floor_init_seconds);
  }
  void Validate() const;
};

class BandEnergyDetector : public WindowDetector {
 public:
  BandEnergyDetector(const FrontendOptions& frontend, const BandEnergyOptions& options);
  std::string name() const override { return "band-energy"; }
  std::vector<double> ScoreWindows(const std::vector<float>& audio, const WindowLayout& layout) override;

  // Per-frame band energy (dB) and its running floor (dB) over a whole waveform.
  void EnergyAndFloor(const std::vector<float>& audio, std::vector<double>* energy_db, std::vector<double>* floor_db) const;

 private:
  LogMel frontend_;
  BandEnergyOptions options_;
  std::vector<int> bands_;  // mel bins inside [f_low, f_high]
};

}  // namespace skyear
