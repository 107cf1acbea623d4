// Level measurement and propagation laws (see level.h).
#include "audio/level.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void ActiveLevelOptions::Validate() const {
  RequirePositive(frame_seconds, "active_level.frame_seconds");
  RequirePositive(active_range_db, "active_level.active_range_db");
}

double RmsDbfs(const float* samples, size_t n) {
  if (n == 0) return -300.0;
  double acc = 0;
  for (size_t i = 0; i < n; ++i) acc += static_cast<double>(samples[i]) * samples[i];
  const double ms = acc / n;
  return ms > 1e-30 ? 10.0 * std::log10(ms) : -300.0;
}

double ActiveLevelDbfs(const float* samples, size_t n, int sample_rate, const ActiveLevelOptions& options) {
  const size_t frame = std::max<size_t>(1, static_cast<size_t>(options.frame_seconds * sample_rate));
  if (n <= frame) return RmsDbfs(samples, n);
  std::vector<double> energy;  // mean square per frame; the last partial frame joins the previous one
  const size_t frames = n / frame;
  for (size_t f = 0; f < frames; ++f) {
    const size_t begin = f * frame;
    const size_t end = (f + 1 == frames) ? n : begin + frame;
    double acc = 0;
    for (size_t i = begin; i < end; ++i) acc += static_cast<double>(samples[i]) * samples[i];
    energy.push_back(acc / (end - begin));
  }
  const double loudest = *std::max_element(energy.begin(), energy.end());
  if (loudest <= 1e-30) return -300.0;
  const double floor = loudest * std::pow(10.0, -options.active_range_db / 10.0);
  double acc = 0;
  size_t count = 0;
  for (size_t f = 0; f < frames; ++f) {
    if (energy[f] >= floor) {
      const size_t len = (f + 1 == frames) ? n - f * frame : frame;
      acc += energy[f] * len;
      count += len;
    }
  }
  return 10.0 * std::log10(acc / count);
}

double GainToLevel(double current_dbfs, double target_db_spl, double full_scale_db_spl) {
  if (current_dbfs <= -299.0) return 0.0;  // silence stays silent rather than exploding
  return std::pow(10.0, (target_db_spl - full_scale_db_spl - current_dbfs) / 20.0);
}

void PropagationOptions::Validate() const {
  RequireOneOf(law, {"amplitude", "intensity"}, "propagation.law");
  if (!(alpha >= 0)) throw ConfigError("propagation.alpha: expected >= 0, got " + std::to_string(alpha));
  RequirePositive(reference_distance_m, "propagation.reference_distance_m");
}

std::string PropagationOptions::Describe() const {
  char buf[160];
  if (law == "amplitude")
    std::snprintf(buf, sizeof buf, "amplitude law, waveform x d^-%.3g (alpha %.3g)", alpha, alpha);
  else
    std::snprintf(buf, sizeof buf, "intensity law, waveform x d^-%.3g (intensity x d^-%.3g)", alpha / 2, alpha);
  return buf;
}

double PropagationGain(const PropagationOptions& options, double distance_m) {
  const double d = std::max(distance_m, options.reference_distance_m) / options.reference_distance_m;
  const double exponent = options.law == "amplitude" ? options.alpha : options.alpha / 2.0;
  return std::pow(d, -exponent);
}

}  // namespace skyear
