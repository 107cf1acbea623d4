// Detection against SNR (`skyear evaluate --snr-db`): the SNR at which a detector's
// detection rate first reaches a level (SNR50, SNR90), read off the measured curve by
// linear interpolation between the bracketing SNR points. Pure; torch-free.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace skyear {

struct SnrCrossing {
  std::optional<double> snr_db;  // the interpolated SNR, or none (see note)
  std::string note;              // empty when snr_db is set; else why it is none
};

// `curve`: (SNR dB, detection rate) points in any order, sorted here by SNR. The result is
// the first crossing from below: with i the first point whose rate is >= level,
// SNR_{i-1} + (level - rate_{i-1}) (SNR_i - SNR_{i-1}) / (rate_i - rate_{i-1}). None, with
// note "not reached (highest detection rate R at S dB)" when no point reaches the level,
// "at or below X dB" when the lowest point X already does (the crossing lies below the
// measured range), "no SNR points" for an empty curve. Throws std::invalid_argument when
// two points share an SNR.
SnrCrossing SnrAtDetectionRate(std::vector<std::pair<double, double>> curve, double level);

}  // namespace skyear
