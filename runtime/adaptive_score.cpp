// Background-adaptive (CFAR) scoring (see adaptive_score.h).
#include "runtime/adaptive_score.h"

#include <algorithm>
#include <cmath>
#include <functional>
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
  if (confirm_n < 1 || confirm_n > 100 || confirm_k < 1 || confirm_k > confirm_n)
    throw ConfigError(where + ".confirm_k/confirm_n: expected 1 <= k <= n <= 100, got k " + std::to_string(confirm_k) +
                      ", n " + std::to_string(confirm_n));
}

std::string AdaptiveScoreOptions::Suffix() const {
  std::string s = enabled() ? "+" + mode : std::string();
  if (confirms()) s += "+" + std::to_string(confirm_k) + "of" + std::to_string(confirm_n);
  return s;
}

void ParseConfirm(const std::string& text, const std::string& key, int* k, int* n) {
  const size_t slash = text.find('/');
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size() &&
            text.find_first_not_of("0123456789/") == std::string::npos && text.find('/', slash + 1) == std::string::npos &&
            slash <= 3 && text.size() - slash - 1 <= 3;
  if (ok) {
    *k = std::stoi(text.substr(0, slash));
    *n = std::stoi(text.substr(slash + 1));
    ok = *k >= 1 && *k <= *n && *n <= 100;
  }
  if (!ok) throw ConfigError(key + ": expected k/n with 1 <= k <= n <= 100 (e.g. 2/3), got '" + text + "'");
}

std::string AdaptiveScoreOptions::Describe() const {
  const std::string of = " of the " + std::to_string(cfar.history_windows) + " windows before the last " +
                         std::to_string(cfar.guard_windows);
  std::string s = !enabled()          ? "none (the detector's score as is)"
                  : mode == "median" ? "median: score - median" + of
                                     : "cfar: (score - median) / (1.4826 MAD)" + of;
  if (confirms())
    s += "; " + std::to_string(confirm_k) + " of the last " + std::to_string(confirm_n) + " windows (the " +
         std::to_string(confirm_k) + "-th largest)";
  return s;
}

nlohmann::json AdaptiveToJson(const AdaptiveScoreOptions& o) {
  return {{"mode", o.mode},
          {"cfar", {{"history_windows", o.cfar.history_windows}, {"guard_windows", o.cfar.guard_windows}}},
          {"confirm_k", o.confirm_k},
          {"confirm_n", o.confirm_n}};
}

AdaptiveScoreOptions AdaptiveFromJson(const nlohmann::json& j, const std::string& where) {
  AdaptiveScoreOptions o;
  try {
    o.mode = j.at("mode").get<std::string>();
    o.cfar.history_windows = j.at("cfar").at("history_windows").get<int>();
    o.cfar.guard_windows = j.at("cfar").at("guard_windows").get<int>();
    o.confirm_k = j.value("confirm_k", 1);
    o.confirm_n = j.value("confirm_n", 1);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": key 'adaptive' malformed: expected {\"mode\": \"none\", \"median\" or \"cfar\", \"cfar\": "
                     "{\"history_windows\": N, \"guard_windows\": N}, \"confirm_k\": k, \"confirm_n\": n} (" + std::string(e.what()) + ")");
  }
  try {
    o.Validate(where + ": adaptive");
  } catch (const ConfigError& e) {
    throw InputError(e.what());
  }
  return o;
}

AdaptiveScore::AdaptiveScore(const AdaptiveScoreOptions& options) : options_(options) { options_.Validate(); }

double MedianOf(std::vector<double>& v) {
  const size_t n = v.size(), mid = n / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (n % 2) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

double AdaptiveScore::Adapt(double raw) {
  if (!options_.enabled()) return raw;
  const int window = options_.cfar.history_windows + options_.cfar.guard_windows;
  double out = -std::numeric_limits<double>::infinity();
  if (static_cast<int>(recent_.size()) >= window) {
    // recent_ holds exactly history + guard scores: the history first, then the guard.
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
  if (static_cast<int>(recent_.size()) > window) recent_.pop_front();
  return out;
}

double AdaptiveScore::Accept(double raw) {
  ++seen_;
  const double adapted = Adapt(raw);
  last_window_score_ = adapted;
  if (!options_.confirms()) return adapted;
  confirm_.push_back(adapted);
  if (static_cast<int>(confirm_.size()) > options_.confirm_n) confirm_.pop_front();
  if (static_cast<int>(confirm_.size()) < options_.confirm_n) return -std::numeric_limits<double>::infinity();
  // The k-th largest of the last n: above D_th exactly when k of them are.
  work_.assign(confirm_.begin(), confirm_.end());
  std::nth_element(work_.begin(), work_.begin() + (options_.confirm_k - 1), work_.end(), std::greater<double>());
  return work_[options_.confirm_k - 1];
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
