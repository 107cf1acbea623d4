// The Sentinel: the always-on single-channel detector. Mono audio at any rate is resampled to the
// model rate, cut into 0.96 s clips every `hop_seconds` (calibration's unless set), turned into
// log-Mel exactly as calibration did, and scored by the exported MAE; the window's score is D_re
// or, when calibration chose a background-adaptive score (the model's metadata says), D_re against
// the median and spread of the windows before it (the Sentinel is then not armed for the first
// warm-up windows of a stream), and, when calibration chose k of n, the k-th largest of the last n
// of these. A trigger fires when the score > D_th and the newest window's own score is too,
// optionally only when k of the last n windows' scores exceed it (the options' k of n), and then
// not again within the refractory period. Streaming API in the style of sherpa-onnx:
// AcceptWaveform() any chunk, Decode() while IsReady(), InputFinished() at the end, Reset() for a
// new stream. The scores do not depend on how the stream was chunked; memory stays flat with its
// length.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "audio/resample.h"
#include "frontend/log_mel.h"
#include "runtime/adaptive_score.h"
#include "runtime/exported_model.h"

namespace skyear {

struct SentinelOptions {
  // 0: the hop the model was calibrated at (its metadata; 0.5 s for exports that predate the
  // key), so that D_th's false-alarm rate and a calibrated k of n hold. Another hop is allowed
  // and logged as a warning: more windows per second give more chances to cross D_th.
  double hop_seconds = 0;
  double refractory_seconds = 2.0;   // no new trigger within this time of the last one
  int confirm_k = 1;                 // trigger when k of the last n windows exceed D_th
  int confirm_n = 1;
  double threshold = 0.0;            // 0: the model's calibrated D_th

  template <class V>
  void Visit(V& v) {
    v("hop_seconds", hop_seconds);
    v("refractory_seconds", refractory_seconds);
    v("confirm_k", confirm_k);
    v("confirm_n", confirm_n);
    v("threshold", threshold);
  }
  void Validate() const;
};

struct SentinelWindow {
  int64_t index = 0;
  double start_s = 0, end_s = 0;  // stream time at the model rate
  double d_re = 0;
  double score = 0;  // what D_th applies to: d_re, or its adaptive score (-inf while not armed)
};

struct SentinelTrigger {
  double t_trig = 0;  // when the Sentinel knows: the end of the triggering clip
  double d_re = 0, d_th = 0;
  double score = 0;  // the window's score (d_re unless the score is adaptive)
  double clip_start_s = 0, clip_end_s = 0;
  int64_t window = 0;
  std::vector<float> logmel;  // the triggering clip's log-Mel, [F x T] row-major, for plots
};

class Sentinel {
 public:
  // The model must outlive the Sentinel.
  Sentinel(ExportedModel& model, const SentinelOptions& options);

  // Mono samples at `sample_rate` (resampled to the model rate when it differs; the rate
  // must stay the same within a stream).
  void AcceptWaveform(int sample_rate, const float* samples, int64_t n);
  // No more input: flushes the resampler so the last windows can be scored.
  void InputFinished();
  bool IsReady() const;
  // Scores every window that is ready; returns the triggers they raised and appends the
  // scored windows to *scored when given. The Sentinel keeps no window history of its own
  // (only the last confirm_n flags and the adaptive score's recent scores), so memory stays
  // flat over an hour-long stream; a caller that wants the windows keeps them.
  std::vector<SentinelTrigger> Decode(std::vector<SentinelWindow>* scored = nullptr);
  void Reset();

  // Windows scored since the stream began (Reset starts again at 0).
  int64_t windows_scored() const { return next_window_; }
  double threshold() const { return threshold_; }
  const AdaptiveScoreOptions& adaptive() const { return adaptive_.options(); }
  int64_t hop_samples() const { return hop_; }
  double hop_seconds() const { return hop_seconds_; }  // as resolved (options or the model's calibration hop)
  int64_t clip_samples() const { return clip_; }
  // Seconds of model-rate audio accepted so far.
  double seconds_accepted() const;
  // Model-rate samples held for windows still to come (at most about one clip plus a chunk).
  int64_t buffered_samples() const { return static_cast<int64_t>(buffer_.size()); }

 private:
  ExportedModel& model_;
  SentinelOptions options_;
  LogMel frontend_;
  double threshold_;
  AdaptiveScore adaptive_;
  int model_rate_;
  int64_t clip_, hop_;
  double hop_seconds_ = 0;
  std::unique_ptr<StreamResampler> resampler_;
  std::vector<float> buffer_;  // model-rate samples from absolute index buffer_start_
  int64_t buffer_start_ = 0;
  int64_t received_ = 0;       // model-rate samples received
  int64_t next_window_ = 0;
  double last_trigger_s_ = -1e300;
  std::vector<bool> recent_;   // above-threshold flags of the last confirm_n windows
};

}  // namespace skyear
