// SNR at a detection rate (see snr_curve.h).
#include "evaluation/snr_curve.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace skyear {

namespace {
std::string Db(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g dB", v);
  return buf;
}
}  // namespace

SnrCrossing SnrAtDetectionRate(std::vector<std::pair<double, double>> curve, double level) {
  if (curve.empty()) return {std::nullopt, "no SNR points"};
  std::sort(curve.begin(), curve.end());
  for (size_t i = 1; i < curve.size(); ++i)
    if (curve[i].first == curve[i - 1].first) throw std::invalid_argument("SnrAtDetectionRate: SNR " + Db(curve[i].first) + " given twice");
  if (curve.front().second >= level) return {std::nullopt, "at or below " + Db(curve.front().first)};
  for (size_t i = 1; i < curve.size(); ++i) {
    const auto [x1, y1] = curve[i];
    if (y1 < level) continue;
    const auto [x0, y0] = curve[i - 1];  // y0 < level <= y1
    return {x0 + (level - y0) * (x1 - x0) / (y1 - y0), ""};
  }
  const auto best = std::max_element(curve.begin(), curve.end(),
                                     [](const auto& a, const auto& b) { return a.second < b.second; });
  char buf[128];
  std::snprintf(buf, sizeof buf, "not reached (highest detection rate %.3f at %g dB)", best->second, best->first);
  return {std::nullopt, buf};
}

}  // namespace skyear
