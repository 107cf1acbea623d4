// The whole onboard chain on one multi-channel stream: the Sentinel listens to channel 0;
// each trigger wakes the Responder, which waits until the ring buffer holds its window,
// estimates the direction of arrival and turns it into a world-frame ray with the pose log;
// a usable ray that points above the horizon is refused; every other new usable ray joins
// the hypotheses of consistent rays (runtime/ray_consensus.h), and the best-supported one
// is localised from its agreeing rays (or the position is refused with why). Events come
// out as they are raised (a DoA once its post window is in); their values do not depend on
// how the stream is chunked. Streaming API as the Sentinel's:
// AcceptWaveform() any chunk of interleaved frames, InputFinished(), TakeEvents().
//
// Which windows the Responder observes (`observe`): "anomalous-windows" (default) every
// Sentinel window scored above D_th, the triggering ones and those the refractory period
// keeps from raising a new trigger alike: each is another ray from where the UAV was then,
// and the localiser needs rays from many places; "triggers" only the triggers. And, once a
// trigger has woken it, every window from `awake_seconds` before the trigger (as far back as
// the ring buffer still holds: the paper's retroactive ring buffer, since the victim was
// calling before the Sentinel was sure) to `awake_seconds` after it, scored above D_th or
// not: near a victim the Sentinel's score hovers around the threshold, and the Responder's
// own quality figure, not D_re, decides whether a DoA is usable. The windows scored at or
// below D_th outside those periods are background: the Responder's noise estimate learns
// the ego-noise from them (ResponderOptions::noise_source "background"). Background is held
// back as long as a later trigger could still reach it retroactively.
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
#include "runtime/ray_consensus.h"
#include "runtime/responder.h"
#include "runtime/ring_buffer.h"
#include "runtime/sentinel.h"

namespace skyear {

struct SearchOptions {
  SentinelOptions sentinel;
  ResponderOptions responder;
  LocalizerOptions localizer;
  // Which rays make a position: hypotheses of consistent rays (runtime/ray_consensus.h),
  // and the sky-side test every usable ray passes first.
  RayConsensusOptions consensus;
  // tau_b: the ring buffer's length. It must hold the Responder's history (window, gap and
  // noise stretch) plus the Sentinel's latency (one clip and one hop); what it holds beyond
  // that, a quarter of itself (the most written between two Sentinel decisions) and a clip is
  // how far back a trigger can reach (retro_seconds(): 3.1 s of the default 8 s with the default 0.5 s Responder window).
  double ring_seconds = 8.0;
  std::string observe = "anomalous-windows";  // "anomalous-windows" | "triggers" (see above)
  double awake_seconds = 10.0;  // see above; 0: only the windows `observe` names
  // Also run the Responder on every Sentinel hop (results discarded), to measure the cost of
  // an always-on full-array system against the gated one.
  bool always_on_responder = false;

  template <class V>
  void Visit(V& v) {
    v("sentinel", sentinel);
    v("responder", responder);
    v("localizer", localizer);
    v("consensus", consensus);
    v("ring_seconds", ring_seconds);
    v("observe", observe);
    v("awake_seconds", awake_seconds);
    v("always_on_responder", always_on_responder);
  }
  void Validate() const;
};

struct SearchEvent {
  enum class Type { kWindow, kTrigger, kDoa, kPosition, kNoFix, kNoPose };
  Type type = Type::kWindow;
  double t = 0;  // stream seconds at which the event is known

  SentinelWindow window;           // kWindow
  SentinelTrigger trigger;         // kTrigger
  Observation observation;         // kDoa
  // kDoa: why the window was observed: "trigger", "window" (anomalous), "awake" (after a
  // trigger) or "retro" (before it, from the ring buffer).
  std::string from;
  LocalizationResult position;     // kPosition, kNoFix (reason); position.rays_used: the agreeing rays
  ConsensusFix evidence;           // kPosition, kNoFix: its support, outliers, spread, runner-up
  int rays_total = 0;              // kPosition, kNoFix: observations so far (usable or not)
  // kNoPose: a window the Responder would have observed, but the pose log has no pose at its
  // centre (a streamed log that lags or stopped): no DoA, no ray. t is the window's end.
  double window_centre_s = 0;
  double poses_end_s = 0;          // the pose log's last row then (NaN if it has none)
};

// The event as one line of JSON (no newline), with a `type` of window, trigger, doa,
// position, no_fix or no_pose.
std::string SearchEventJson(const SearchEvent& event);

// What a run's summary counts of its events (skyear run, skyear-onboard).
struct SearchEventCounts {
  int triggers = 0, doas = 0, usable_doas = 0, positions = 0, no_pose = 0;
  std::string last_position;  // the latest position event as JSON (empty before the first fix)
  // `json` is SearchEventJson(event).
  void Add(const SearchEvent& event, const std::string& json);
};

struct SearchCompute {
  double sentinel_cpu_s = 0, responder_cpu_s = 0, localizer_cpu_s = 0;
  double background_cpu_s = 0;  // the Responder's noise estimate from cleared windows
  double always_on_responder_cpu_s = 0;  // with always_on_responder
  int always_on_observations = 0;
};

// What becomes of each observation after the Responder: a usable ray that points above
// consensus.max_elevation_deg is refused (Observation::refused says why), every observation
// joins the hypotheses of consistent rays (with weight 0 unless it is usable and not refused),
// and each new usable, unrefused ray gives a position or a no_fix event. SearchPipeline runs
// one; `skyear localize` runs one over the directions of another DoA system, so that both are
// held to the same checks and the same localiser.
class RayLocalization {
 public:
  // Throws ConfigError for invalid options.
  RayLocalization(const RayConsensusOptions& consensus, const LocalizerOptions& localizer);
  // Appends the doa event (known at t; `from`: why the window was observed) and, for a ray the
  // localiser uses, the position or no_fix event to *events; returns the observation with
  // `refused` set. Adds the localiser's CPU seconds to *localizer_cpu_s when given. Throws
  // InputError for a ray the localiser cannot take (runtime/localizer.h, CheckRay).
  Observation Add(Observation observation, double t, const std::string& from, std::vector<SearchEvent>* events,
                  double* localizer_cpu_s = nullptr);
  // Observations added so far.
  int rays() const { return consensus_.rays(); }

 private:
  RayConsensusOptions consensus_options_;
  LocalizerOptions localizer_;
  RayConsensus consensus_;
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
  // Input samples that were NaN or infinite, replaced by 0 (a logger or ADC glitch must not
  // turn every later score and DoA into NaN); the first is logged with its time and channel.
  int64_t non_finite_samples() const { return non_finite_samples_; }
  // Windows not observed for want of a pose (kNoPose events).
  int no_pose_windows() const { return no_pose_windows_; }
  double seconds_accepted() const { return static_cast<double>(ring_.end_sample()) / array_.sample_rate; }
  double threshold() const { return sentinel_.threshold(); }
  double sentinel_hop_seconds() const { return sentinel_.hop_seconds(); }  // resolved (0 in the options: calibration's)
  // How far before a trigger its retroactive observations reach (seconds of window end).
  double retro_seconds() const { return retro_s_; }
  const std::vector<Observation>& observations() const { return observations_; }
  // Seconds of Sentinel-cleared audio in the Responder's noise estimate so far.
  double background_seconds() const { return responder_.background_seconds(); }

 private:
  void RunSentinel();
  void RunResponder();
  // A window the Sentinel scored: background for the Responder's noise estimate or not (a
  // triggering one also takes back the background its retroactive reach covers).
  void NoteWindow(const SentinelWindow& window, bool background, bool triggering);
  // Notes the held background clips ending by this sample, oldest first.
  void ReleaseBackground(int64_t clips_ending_by);
  void AlwaysOnResponder();

  const ArrayConfig& array_;
  const PoseLog& poses_;
  SearchOptions options_;
  Sentinel sentinel_;
  Responder responder_;
  std::unique_ptr<Responder> always_on_;
  RingBuffer ring_;
  std::vector<float> channel0_;
  struct Pending {
    double t = 0;  // the window's end: the trigger time it is observed at
    std::string from;
  };
  std::deque<Pending> pending_;
  bool observe_anomalous_ = true;
  struct HeldBackground {
    int64_t begin = 0, end = 0;  // samples; end trimmed by later anomalous windows
    int64_t clip_end = 0;        // the clip's own end
  };
  std::deque<HeldBackground> held_background_;
  int64_t anomalous_end_ = 0;  // end of the latest window that is not background
  double retro_s_ = 0;         // retro_seconds()
  int64_t step_samples_ = 1;   // the most AcceptWaveform writes between two Sentinel decisions
  double awake_until_s_ = -1;  // windows ending up to here are observed (awake)
  double last_queued_s_ = -1;  // end of the latest window queued for the Responder
  std::deque<double> recent_window_ends_s_;  // the Sentinel's windows within retro_s_ of the latest
  // Queues the window ending at t for the Responder unless it is already.
  void Queue(double t, const char* from);
  std::vector<Observation> observations_;
  RayLocalization rays_;
  std::vector<SearchEvent> events_;
  int64_t next_always_on_end_ = 0;
  SearchCompute compute_;
  std::vector<float> finite_;  // the chunk with non-finite samples replaced, when it has any
  int64_t non_finite_samples_ = 0;
  int no_pose_windows_ = 0;
};

}  // namespace skyear
