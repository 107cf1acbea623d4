// Microphone array description: geometry, sample rate and sensitivity (configs/arrays/).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace skyear {

struct ArrayConfig {
  std::string name = "circular7";
  int sample_rate = 48000;           // rate of the array's ADCs
  double full_scale_db_spl = 120.0;  // dB SPL that reads as 0 dBFS RMS
  double speed_of_sound = 343.0;     // m/s
  // Mic positions in the body frame (metres, x forward, y left, z up). Mic 0 is the centre.
  std::vector<std::array<double, 3>> mics;

  template <class V>
  void Visit(V& v) {
    v("name", name);
    v("sample_rate", sample_rate);
    v("full_scale_db_spl", full_scale_db_spl);
    v("speed_of_sound", speed_of_sound);
    v("mics", mics);
  }
  void Validate() const;
  int num_mics() const { return static_cast<int>(mics.size()); }
};

}  // namespace skyear
