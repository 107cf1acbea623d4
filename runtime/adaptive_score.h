// Background-adaptive scoring (a CFAR detector in radar terms): each window's detector score
// is measured against the windows that came just before it in the same stream, as
// (score - median) / spread of the recent scores, so that a shift of the whole score
// distribution (another airframe, another recording, a louder wind) does not move the false
// alarms. One class serves the flying Sentinel (window by window) and calibration and
// evaluation (a scored test audio continuing a lead-in of the same background), so the
// threshold is set on exactly the numbers the runtime compares with it. Torch-free.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace skyear {

struct CfarOptions {
  // Windows the background's median and spread come from: 16 at the 0.5 s hop is 8 s, long
  // enough that a 2 s cry (about 5 windows) stays a minority of them, so the median and the
  // MAD barely move while a victim is heard.
  int history_windows = 16;
  // The most recent windows left out: they overlap the current clip (0.96 s clips every
  // 0.5 s), so a victim's onset would already raise the background it is compared with.
  int guard_windows = 2;

  template <class V>
  void Visit(V& v) {
    v("history_windows", history_windows);
    v("guard_windows", guard_windows);
  }
  void Validate(const std::string& where) const;
};

struct AdaptiveScoreOptions {
  // none: the detector's score as is; median: minus the median of the history (a shift of the
  // scores cancels, their spread is left to D_th); cfar: (score - median) / spread, so a
  // scaling cancels too, at the price of a 16-window spread estimate's noise.
  std::string mode = "none";
  CfarOptions cfar;

  template <class V>
  void Visit(V& v) {
    v("mode", mode);
    v("cfar", cfar);
  }
  void Validate(const std::string& where = "adaptive") const;
  bool enabled() const { return mode != "none"; }
  // Windows a stream must have had before a window gets a score (history + guard; 0 for
  // none): the Sentinel is not armed before them, and test audio is preceded by this many
  // windows of its background.
  int warmup_windows() const { return enabled() ? cfar.history_windows + cfar.guard_windows : 0; }
  std::string Describe() const;  // one line, for results and logs
};

// {"mode": ..., "cfar": {"history_windows": ..., "guard_windows": ...}}, as calib.json and
// the exported model's metadata hold it. FromJson throws InputError naming `where` and the key.
nlohmann::json AdaptiveToJson(const AdaptiveScoreOptions& options);
AdaptiveScoreOptions AdaptiveFromJson(const nlohmann::json& j, const std::string& where);
// How a candidate scoring's name shows the adaptive mode: "" for none, "+median", "+cfar".
inline std::string AdaptiveSuffix(const std::string& mode) { return mode == "none" ? std::string() : "+" + mode; }

// Streaming: Accept() each window's raw score in stream order; Reset() for a new stream.
class AdaptiveScore {
 public:
  explicit AdaptiveScore(const AdaptiveScoreOptions& options);

  // The window's adaptive score: mode none, `raw` itself; median, raw - median of the history
  // windows before the guard; cfar, (raw - median) / spread, spread = 1.4826 x MAD of the
  // history (the standard deviation for Gaussian scores), floored at 1e-6 x |median| + 1e-12
  // so a constant history does not divide by zero. -infinity (never above a threshold) until
  // warmup_windows() raw scores have been seen.
  double Accept(double raw);
  bool armed() const { return static_cast<int>(recent_.size()) >= options_.warmup_windows(); }
  void Reset() { recent_.clear(); }
  const AdaptiveScoreOptions& options() const { return options_; }

 private:
  AdaptiveScoreOptions options_;
  std::deque<double> recent_;  // the last warmup_windows() raw scores, oldest first
  std::vector<double> work_;
};

// Offline: the adaptive scores of `scores`, the windows of a stream whose earlier windows
// scored `lead_in` (AdaptiveScore fed lead_in then scores; only the scores' results returned).
std::vector<double> AdaptScores(const std::vector<double>& lead_in, const std::vector<double>& scores,
                                const AdaptiveScoreOptions& options);

}  // namespace skyear
