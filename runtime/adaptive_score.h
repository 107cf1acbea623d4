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
#include <limits>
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
  // k-of-n integration across overlapping windows: a window's final score is the k-th largest
  // of the last n (adaptive) scores, so it exceeds D_th exactly when k of the last n windows
  // do (the Sentinel's confirm rule, but calibrated). 1 of 1: the window's own score.
  int confirm_k = 1, confirm_n = 1;

  template <class V>
  void Visit(V& v) {
    v("mode", mode);
    v("cfar", cfar);
    v("confirm_k", confirm_k);
    v("confirm_n", confirm_n);
  }
  void Validate(const std::string& where = "adaptive") const;
  bool enabled() const { return mode != "none"; }
  bool confirms() const { return confirm_n > 1; }
  // The detector's score passes unchanged (mode none, 1 of 1).
  bool identity() const { return !enabled() && !confirms(); }
  // Windows a stream must have had before a window gets a score (history + guard, and n - 1
  // for k of n): the Sentinel is not armed before them, and test audio is preceded by this
  // many windows of its background.
  int warmup_windows() const {
    return (enabled() ? cfar.history_windows + cfar.guard_windows : 0) + (confirm_n - 1);
  }
  // "+cfar", "+median+2of3", "" for the identity: how candidate names show it.
  std::string Suffix() const;
  std::string Describe() const;  // one line, for results and logs
};

// {"mode": ..., "cfar": {"history_windows": ..., "guard_windows": ...}, "confirm_k": k,
// "confirm_n": n}, as calib.json and the exported model's metadata hold it (without the
// confirm keys: 1 of 1). FromJson throws InputError naming `where` and the key.
nlohmann::json AdaptiveToJson(const AdaptiveScoreOptions& options);
AdaptiveScoreOptions AdaptiveFromJson(const nlohmann::json& j, const std::string& where);
// "k/n" (a calibration candidate) -> k and n; throws ConfigError naming `key` unless
// 1 <= k <= n <= 100.
void ParseConfirm(const std::string& text, const std::string& key, int* k, int* n);

// Streaming: Accept() each window's raw score in stream order; Reset() for a new stream.
class AdaptiveScore {
 public:
  explicit AdaptiveScore(const AdaptiveScoreOptions& options);

  // The window's score: mode none, `raw` itself; median, raw - median of the history windows
  // before the guard; cfar, (raw - median) / spread, spread = 1.4826 x MAD of the history (the
  // standard deviation for Gaussian scores), floored at 1e-6 x |median| + 1e-12 so a constant
  // history does not divide by zero; then the k-th largest of the last n of these.
  // -infinity (never above a threshold) until warmup_windows() raw scores have been seen.
  double Accept(double raw);
  // The last accepted window's own score, before the k of n (the mode's score; -infinity
  // before the first window). With 1 of 1, what Accept returned.
  double last_window_score() const { return last_window_score_; }
  bool armed() const { return seen_ >= options_.warmup_windows(); }
  void Reset() {
    recent_.clear();
    confirm_.clear();
    seen_ = 0;
    last_window_score_ = -std::numeric_limits<double>::infinity();
  }
  const AdaptiveScoreOptions& options() const { return options_; }

 private:
  double Adapt(double raw);  // the mode's score of one window

  AdaptiveScoreOptions options_;
  std::deque<double> recent_;   // the last history + guard raw scores, oldest first
  std::deque<double> confirm_;  // the last n adapted scores
  int64_t seen_ = 0;
  double last_window_score_ = -std::numeric_limits<double>::infinity();
  std::vector<double> work_;
};

// Offline: the adaptive scores of `scores`, the windows of a stream whose earlier windows
// scored `lead_in` (AdaptiveScore fed lead_in then scores; only the scores' results returned).
std::vector<double> AdaptScores(const std::vector<double>& lead_in, const std::vector<double>& scores,
                                const AdaptiveScoreOptions& options);

// The median of a non-empty `v` (the mean of the two middle values for an even count), in
// linear time; reorders v.
double MedianOf(std::vector<double>& v);

}  // namespace skyear
