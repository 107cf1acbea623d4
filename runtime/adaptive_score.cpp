// Background-adaptive (CFAR) scoring (see adaptive_score.h).
#include "runtime/adaptive_score.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void CfarOptions::Validate(const std::string& where) const {
  if (history_windows < 3)
    throw ConfigError(where + ".history_windows: expected >= 3 (a median and a spread need a few windows), got " +
                      std::to_string(history_windows));
  if (history_windows > 10000)
    throw ConfigError(where + ".history_windows: expected <= 10000, got " + std::to_string(history_windows));
  if (guard_windows < 0 || guard_windows > 1000)
    throw ConfigError(where + ".guard_windows: expected 0 to 1000, got " + std::to_string(guard_windows));
}

void AdaptiveScoreOptions::Validate(const std::string& where) const {
  RequireOneOf(mode, {"none", "median", "cfar"}, where + ".mode");
  cfar.Validate(where + ".cfar");
}

std::string AdaptiveScoreOptions::Describe() const {
  if (!enabled()) return "none (the detector's score as is)";
  const std::string of = " of the " + std::to_string(cfar.history_windows) + " windows before the last " +
                         std::to_string(cfar.guard_windows);
  if (mode == "median") return "median: score - median" + of;
  return "cfar: (score - median) / (1.4826 MAD)" + of;
}

nlohmann::json AdaptiveToJson(const AdaptiveScoreOptions& o) {
  return {{"mode", o.mode}, {"cfar", {{"history_windows", o.cfar.history_windows}, {"guard_windows", o.cfar.guard_windows}}}};
}

AdaptiveScoreOptions AdaptiveFromJson(const nlohmann::json& j, const std::string& where) {
  AdaptiveScoreOptions o;
  try {
    o.mode = j.at("mode").get<std::string>();
    o.cfar.history_windows = j.at("cfar").at("history_windows").get<int>();
    o.cfar.guard_windows = j.at("cfar").at("guard_windows").get<int>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": key 'adaptive' malformed: expected {\"mode\": \"none\", \"median\" or \"cfar\", \"cfar\": "
                     "{\"history_windows\": N, \"guard_windows\": N}} (" + std::string(e.what()) + ")");
  }
  try {
    o.Validate(where + ": adaptive");
  } catch (const ConfigError& e) {
    throw InputError(e.what());
  }
  return o;
}

AdaptiveScore::AdaptiveScore(const AdaptiveScoreOptions& options) : options_(options) { options_.Validate(); }

namespace {
double MedianOf(std::vector<double>& v) {  // reorders v
  const size_t n = v.size(), mid = n / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (n % 2) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}
}  // namespace

double AdaptiveScore::Accept(double raw) {
  if (!options_.enabled()) return raw;
  const int warmup = options_.warmup_windows();
  double out = -std::numeric_limits<double>::infinity();
  if (static_cast<int>(recent_.size()) >= warmup) {
    // recent_ holds exactly `warmup` scores: the history first, then the guard.
    work_.assign(recent_.begin(), recent_.begin() + options_.cfar.history_windows);
    const double median = MedianOf(work_);
    if (options_.mode == "median") {
      out = raw - median;
    } else {
      for (double& x : work_) x = std::abs(x - median);
      const double spread = std::max(1.4826 * MedianOf(work_), 1e-6 * std::abs(median) + 1e-12);
      out = (raw - median) / spread;
    }
  }
  recent_.push_back(raw);
  if (static_cast<int>(recent_.size()) > warmup) recent_.pop_front();
  return out;
}

std::vector<double> AdaptScores(const std::vector<double>& lead_in, const std::vector<double>& scores,
                                const AdaptiveScoreOptions& options) {
  AdaptiveScore adaptive(options);
  for (double s : lead_in) adaptive.Accept(s);
  std::vector<double> out;
  out.reserve(scores.size());
  for (double s : scores) out.push_back(adaptive.Accept(s));
  return out;
}

}  // namespace skyear
