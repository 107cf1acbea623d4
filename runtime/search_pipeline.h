// The whole onboard chain on one multi-channel stream: the Sentinel listens to channel 0;
// each trigger wakes the Responder, which waits until the ring buffer holds its window,
// estimates the direction of arrival and turns it into a world-frame ray with the pose log;
// every new usable ray re-runs the continuous localisation over all rays so far. Events come
// out as they are raised (a DoA once its post window is in); their values do not depend on
// how the stream is chunked. Streaming API as the Sentinel's:
// AcceptWaveform() any chunk of interleaved frames, InputFinished(), TakeEvents().
//
// Compute accounting: the Sentinel and the Responder keep their own CPU clocks, and
// `always_on_responder` runs the Responder on every Sentinel hop as well (a full-array
// system without the Sentinel), so a run reports what gating by the Sentinel saves.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "audio/array.h"
#include "runtime/exported_model.h"
#include "runtime/localizer.h"
#include "runtime/pose_log.h"
#include "runtime/responder.h"
#include "runtime/ring_buffer.h"
#include "runtime/sentinel.h"

namespace skyear {

struct SearchOptions {
  SentinelOptions sentinel;
  ResponderOptions responder;
  LocalizerOptions localizer;
  // tau_b: the ring buffer's length. It must hold the Responder's history (window, gap and
  // noise stretch) plus the Sentinel's latency (one clip and one hop).
  double ring_seconds = 4.0;
  // Also run the Responder on every Sentinel hop (results discarded), to measure the cost of
  // an always-on full-array system against the gated one.
  bool always_on_responder = false;

  template <class V>
  void Visit(V& v) {
    v("sentinel", sentinel);
    v("responder", responder);
    v("localizer", localizer);
    v("ring_seconds", ring_seconds);
    v("always_on_responder", always_on_responder);
  }
  void Validate() const;
};

struct SearchEvent {
  enum class Type { kWindow, kTrigger, kDoa, kPosition, kNoFix };
  Type type = Type::kWindow;
  double t = 0;  // stream seconds at which the event is known

  SentinelWindow window;           // kWindow
  SentinelTrigger trigger;         // kTrigger
  Observation observation;         // kDoa
  LocalizationResult position;     // kPosition, kNoFix (reason)
  int rays_total = 0;              // kPosition, kNoFix: observations so far (usable or not)
};

// The event as one line of JSON (no newline), with a `type` of window, trigger, doa,
// position or no_fix.
std::string SearchEventJson(const SearchEvent& event);

struct SearchCompute {
  double sentinel_cpu_s = 0, responder_cpu_s = 0, localizer_cpu_s = 0;
  double always_on_responder_cpu_s = 0;  // with always_on_responder
  int always_on_observations = 0;
};

class SearchPipeline {
 public:
  // model, array and poses must outlive the pipeline. Throws ConfigError for invalid options
  // or a ring buffer shorter than the Responder's history plus the Sentinel's latency.
  SearchPipeline(ExportedModel& model, const ArrayConfig& array, const PoseLog& poses, const SearchOptions& options);

  // `frames` frames of array().num_mics() interleaved channels at the array's rate.
  void AcceptWaveform(const float* interleaved, int64_t frames);
  // End of stream: scores the last windows; triggers whose post window never arrived are
  // dropped with a warning.
  void InputFinished();
  // Events raised since the last call, in stream order.
  std::vector<SearchEvent> TakeEvents();

  const SearchCompute& compute() const { return compute_; }
  double seconds_accepted() const { return static_cast<double>(ring_.end_sample()) / array_.sample_rate; }
  double threshold() const { return sentinel_.threshold(); }
  const std::vector<Observation>& observations() const { return observations_; }

 private:
  void RunSentinel();
  void RunResponder();
  void AlwaysOnResponder();

  const ArrayConfig& array_;
  const PoseLog& poses_;
  SearchOptions options_;
  Sentinel sentinel_;
  Responder responder_;
  std::unique_ptr<Responder> always_on_;
  RingBuffer ring_;
  std::vector<float> channel0_;
  std::deque<SentinelTrigger> pending_;
  std::vector<Observation> observations_;
  std::vector<Ray> rays_;
  std::vector<SearchEvent> events_;
  int64_t next_always_on_end_ = 0;
  SearchCompute compute_;
};

}  // namespace skyear
