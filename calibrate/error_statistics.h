// Victim-free statistics of per-window error vectors (the MAE's log per-patch errors, the
// dense autoencoder's log per-band errors), for the normalised scores of MaeOptions::score_norm:
// each component's centre and scale, and a precision matrix from the Ledoit-Wolf shrunk
// correlation (sklearn.covariance.LedoitWolf on standardised data), so that the Mahalanobis
// distance stays well conditioned with a few thousand windows in ~100 dimensions.
// Torch-free; the MAE applies the same formulas in its TorchScript (Mae::NormalizedScores).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace skyear {

struct ErrorStatistics {
  int dims = 0;
  std::vector<double> center, scale;  // [dims]
  std::vector<double> precision;      // [dims * dims], row-major, in the units of (x - center)
  int64_t windows = 0;                // how many vectors were fitted
  double shrinkage = 0;               // Ledoit-Wolf intensity in [0, 1]

  bool empty() const { return dims == 0; }
  nlohmann::json ToJson() const;
  // Throws InputError naming `where` and the key for a malformed or inconsistent record.
  static ErrorStatistics FromJson(const nlohmann::json& j, const std::string& where);
};

// Fits the statistics of `vectors` (each of one length, already in log units), at least 2.
// Throws InputError when there are too few or they differ in length.
ErrorStatistics FitErrorStatistics(const std::vector<std::vector<double>>& vectors);

// log(max(e, 1e-8)) per component: the space the statistics live in.
std::vector<double> LogErrors(const std::vector<double>& errors);

// The mean of the top k z-scores (x - center) / scale of a log vector.
double ZScoreTopK(const std::vector<double>& log_vector, const ErrorStatistics& s, int k);
// (x - center)^T precision (x - center) / dims.
double MahalanobisPerDim(const std::vector<double>& log_vector, const ErrorStatistics& s);

}  // namespace skyear
