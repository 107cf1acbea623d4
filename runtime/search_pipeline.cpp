// Sentinel -> Responder -> localiser on one stream (see search_pipeline.h).
#include "runtime/search_pipeline.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/options.h"
#include "core/resources.h"

namespace skyear {
namespace {

// Adds the process's CPU seconds spent in its scope to *total: the components run one after
// the other on one thread, and LibTorch's own threads (if any) count towards the Sentinel
// that uses them.
class CpuClock {
 public:
  explicit CpuClock(double* total) : total_(total), start_(ProcessCpuSeconds()) {}
  ~CpuClock() { *total_ += ProcessCpuSeconds() - start_; }

 private:
  double* total_;
  double start_;
};

nlohmann::json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

void SearchOptions::Validate() const {
  sentinel.Validate();
  responder.Validate();
  localizer.Validate();
  consensus.Validate();
  RequirePositive(ring_seconds, "search.ring_seconds");
  RequireOneOf(observe, {"anomalous-windows", "triggers"}, "search.observe");
  if (!(awake_seconds >= 0) || !std::isfinite(awake_seconds))
    throw ConfigError("search.awake_seconds: expected a finite number of seconds >= 0 (0: off), got " +
                      std::to_string(awake_seconds));
}

namespace {
// An adaptive score is -inf while the Sentinel is not armed: null in JSON.
nlohmann::json JsonScore(double score) { return std::isfinite(score) ? nlohmann::json(score) : nlohmann::json(nullptr); }
// What a position (or its refusal) rests on: the hypothesis' support and geometry.
void AddEvidence(const ConsensusFix& c, nlohmann::json& j) {
  j["support"] = c.support;
  j["outliers"] = c.outliers;
  j["spread_deg"] = c.spread_deg;
  j["baseline_m"] = c.baseline_m;
  j["hypotheses"] = c.hypotheses;
  j["runner_up_support"] = c.runner_up_support;
  if (c.runner_up_support > 0) j["runner_up"] = {c.runner_up.x(), c.runner_up.y(), c.runner_up.z()};
}

}  // namespace

std::string SearchEventJson(const SearchEvent& e) {
  nlohmann::json j;
  switch (e.type) {
    case SearchEvent::Type::kWindow:
      j = {{"type", "window"}, {"t", e.t}, {"clip_start_s", e.window.start_s}, {"clip_end_s", e.window.end_s},
           {"d_re", e.window.d_re}, {"score", JsonScore(e.window.score)}};
      break;
    case SearchEvent::Type::kTrigger:
      j = {{"type", "trigger"}, {"t_trig", e.trigger.t_trig}, {"d_re", e.trigger.d_re}, {"score", e.trigger.score}, {"d_th", e.trigger.d_th},
           {"clip_start_s", e.trigger.clip_start_s}, {"clip_end_s", e.trigger.clip_end_s}};
      break;
    case SearchEvent::Type::kDoa: {
      const Observation& o = e.observation;
      constexpr double kDeg = 180.0 / M_PI;
      j = {{"type", "doa"},
           {"t", e.t},
           {"t_trig", o.t_trigger_s},
           {"window_start_s", o.t_window_start_s},
           {"window_end_s", o.t_window_end_s},
           {"azimuth_deg", o.azimuth * kDeg},
           {"elevation_deg", o.elevation * kDeg},
           {"body_direction", Vec(o.body_direction)},
           {"world_direction", Vec(o.world_direction)},
           {"world_azimuth_deg", o.world_azimuth * kDeg},
           {"world_elevation_deg", o.world_elevation * kDeg},
           {"origin", Vec(o.origin)},
           {"pose", {{"t", o.pose.t}, {"roll", o.pose.roll}, {"pitch", o.pose.pitch}, {"yaw", o.pose.yaw}}},
           {"quality", o.quality},
           {"fit_quality", o.fit_quality},
           {"sharpness", o.sharpness},
           {"residual_m", o.residual},
           {"usable", o.usable},
           {"ground_side_forced", o.ground_side_forced},
           {"from", e.from},
           {"weighting", o.weighting}};
      if (!o.note.empty()) j["note"] = o.note;
      if (!o.refused.empty()) j["refused"] = o.refused;
      break;
    }
    case SearchEvent::Type::kPosition: {
      const LocalizationResult& p = e.position;
      nlohmann::json cov = nlohmann::json::array();
      for (int r = 0; r < 3; ++r) cov.push_back({p.covariance(r, 0), p.covariance(r, 1), p.covariance(r, 2)});
      nlohmann::json axes = nlohmann::json::array();
      for (int c = 0; c < 3; ++c) axes.push_back(Vec(p.ellipsoid_axes.col(c)));
      j = {{"type", "position"},
           {"t", e.t},
           {"x", p.position.x()},
           {"y", p.position.y()},
           {"z", p.position.z()},
           {"covariance", cov},
           {"ellipsoid95_semi_axes_m", Vec(p.ellipsoid_semi_axes)},
           {"ellipsoid95_axes", axes},
           {"rays_used", p.rays_used},
           {"rays_total", e.rays_total},
           {"downweighted", p.downweighted},
           {"rms_distance_m", p.rms_distance},
           {"condition", p.condition}};
      AddEvidence(e.evidence, j);
      break;
    }
    case SearchEvent::Type::kNoFix:
      j = {{"type", "no_fix"}, {"t", e.t}, {"reason", e.position.reason}, {"rays_used", e.position.rays_used},
           {"rays_total", e.rays_total}};
      AddEvidence(e.evidence, j);
      break;
    case SearchEvent::Type::kNoPose:
      j = {{"type", "no_pose"}, {"t", e.t}, {"from", e.from}, {"window_centre_s", e.window_centre_s},
           {"poses_end_s", std::isfinite(e.poses_end_s) ? nlohmann::json(e.poses_end_s) : nlohmann::json(nullptr)}};
      break;
  }
  return j.dump();
}

void SearchEventCounts::Add(const SearchEvent& event, const std::string& json) {
  switch (event.type) {
    case SearchEvent::Type::kTrigger: ++triggers; break;
    case SearchEvent::Type::kDoa: ++doas, usable_doas += event.observation.usable ? 1 : 0; break;
    case SearchEvent::Type::kPosition: ++positions, last_position = json; break;
    case SearchEvent::Type::kNoPose: ++no_pose; break;
    default: break;
  }
}

SearchPipeline::SearchPipeline(ExportedModel& model, const ArrayConfig& array, const PoseLog& poses,
                               const SearchOptions& options)
    : array_(array),
      poses_(poses),
      options_(options),
      sentinel_(model, options.sentinel),
      responder_(array, options.responder),
      ring_(array.num_mics(), static_cast<int64_t>(std::llround(options.ring_seconds * array.sample_rate))),
      rays_(options.consensus, options.localizer) {
  options_.Validate();
  observe_anomalous_ = options_.observe == "anomalous-windows";
  // Between a trigger's post window being written and Observe() reading it lie at most the
  // Sentinel's latency (its clip, a hop, and the chunk that completed them).
  const double sentinel_latency_s =
      static_cast<double>(sentinel_.clip_samples() + sentinel_.hop_samples()) / model.metadata().frontend.stft.sample_rate;
  const double needed_s = static_cast<double>(responder_.history_samples()) / array.sample_rate + sentinel_latency_s;
  if (options_.ring_seconds < needed_s)
    throw ConfigError("search.ring_seconds: " + std::to_string(options_.ring_seconds) + " s is too short; the Responder's history (" +
                      std::to_string(static_cast<double>(responder_.history_samples()) / array.sample_rate) +
                      " s) and the Sentinel's latency (" + std::to_string(sentinel_latency_s) + " s) need " +
                      std::to_string(needed_s) + " s");
  if (options_.always_on_responder) always_on_ = std::make_unique<Responder>(array, options.responder);
  // How far back a trigger can reach. When a window is decided, the ring buffer's newest
  // sample lies up to one step of AcceptWaveform and the Sentinel's latency past the window's
  // end. A retroactive window needs its Responder window behind that; background held back
  // by the same reach needs, when released, the block it completes: up to a clip and a
  // window before the released clip's end. The second is the longer.
  step_samples_ = std::max<int64_t>(1, ring_.capacity() / 4);
  const double rate = array.sample_rate;
  const double clip_s = static_cast<double>(sentinel_.clip_samples()) / model.metadata().frontend.stft.sample_rate;
  const double behind_s = static_cast<double>(step_samples_) / rate + sentinel_latency_s + clip_s +
                          static_cast<double>(responder_.window_samples()) / rate;
  retro_s_ = std::clamp(options_.ring_seconds - behind_s, 0.0, options_.awake_seconds);
}

void SearchPipeline::AcceptWaveform(const float* interleaved, int64_t frames) {
  const int m = array_.num_mics();
  const int64_t count = frames * m;
  const int64_t first_bad = std::find_if(interleaved, interleaved + count, [](float v) { return !std::isfinite(v); }) - interleaved;
  if (first_bad < count) {
    if (non_finite_samples_ == 0)
      spdlog::warn("run: non-finite input sample ({}) at {:.3f} s, channel {}; such samples are replaced by 0 and counted",
                   interleaved[first_bad], static_cast<double>(ring_.end_sample() + first_bad / m) / array_.sample_rate,
                   first_bad % m);
    finite_.assign(interleaved, interleaved + count);
    for (float& v : finite_)
      if (!std::isfinite(v)) v = 0.0f, ++non_finite_samples_;
    interleaved = finite_.data();
  }
  // The ring buffer first: a trigger raised by this chunk may need its samples right away.
  // Chunks bigger than the ring buffer would overwrite windows before they are read.
  for (int64_t done = 0; done < frames; done += step_samples_) {
    const int64_t n = std::min(step_samples_, frames - done);
    const float* p = interleaved + done * m;
    ring_.WriteInterleaved(p, n);
    channel0_.resize(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) channel0_[static_cast<size_t>(i)] = p[i * m];
    {
      CpuClock clock(&compute_.sentinel_cpu_s);
      sentinel_.AcceptWaveform(array_.sample_rate, channel0_.data(), n);
    }
    RunSentinel();
    RunResponder();
    if (always_on_) AlwaysOnResponder();
  }
}

void SearchPipeline::InputFinished() {
  {
    CpuClock clock(&compute_.sentinel_cpu_s);
    sentinel_.InputFinished();
  }
  RunSentinel();
  RunResponder();
  // No trigger can reach back any more: the held background goes into the noise estimate
  // (for a stream that goes on after a pause, e.g. a Reset-free reconnect).
  ReleaseBackground(std::numeric_limits<int64_t>::max());
  for (const auto& t : pending_)
    spdlog::warn("run: window ({}) at {:.2f} s not observed: the stream ended before its post window ({} s)", t.from, t.t,
                 options_.responder.post_seconds);
  pending_.clear();
}

std::vector<SearchEvent> SearchPipeline::TakeEvents() {
  std::vector<SearchEvent> out;
  out.swap(events_);
  return out;
}

void SearchPipeline::RunSentinel() {
  while (sentinel_.IsReady()) {
    std::vector<SentinelWindow> windows;
    std::vector<SentinelTrigger> triggers;
    {
      CpuClock clock(&compute_.sentinel_cpu_s);
      triggers = sentinel_.Decode(&windows);
    }
    for (const SentinelWindow& window : windows) {
      SearchEvent e;
      e.type = SearchEvent::Type::kWindow;
      e.window = window;
      e.t = e.window.end_s;
      const bool anomalous = e.window.score > sentinel_.threshold();  // the Sentinel's own rule
      const bool awake = e.window.end_s <= awake_until_s_ + 1e-9;
      bool triggering = false;
      for (const auto& t : triggers) triggering = triggering || t.t_trig == e.window.end_s;
      // Only the windows a wake-up can still reach back to are kept: the history is bounded.
      while (!recent_window_ends_s_.empty() && recent_window_ends_s_.front() < e.window.end_s - retro_s_ - 1e-9)
        recent_window_ends_s_.pop_front();
      if (triggering) {
        // Wake up: the windows before it that the ring buffer still holds, then this one.
        for (double end_s : recent_window_ends_s_)
          if (end_s > last_queued_s_ + 1e-9) Queue(end_s, "retro");
        Queue(e.window.end_s, "trigger");
        awake_until_s_ = e.window.end_s + options_.awake_seconds;
      } else if (anomalous && observe_anomalous_) {
        Queue(e.window.end_s, "window");
      } else if (awake) {
        Queue(e.window.end_s, "awake");
      }
      recent_window_ends_s_.push_back(e.window.end_s);
      NoteWindow(e.window, !(anomalous || awake || triggering), triggering);
      events_.push_back(std::move(e));
      // Observe what is ready now, before the next window releases more background: how
      // many windows one chunk decodes must not change the noise estimate an observation uses.
      RunResponder();
    }
    for (auto& t : triggers) {
      SearchEvent e;
      e.type = SearchEvent::Type::kTrigger;
      e.t = t.t_trig;
      e.trigger = t;
      e.trigger.logmel.clear();  // events carry numbers, not spectrograms
      events_.push_back(std::move(e));
    }
  }
}

void SearchPipeline::Queue(double t, const char* from) {
  if (t <= last_queued_s_ + 1e-9) return;
  pending_.push_back({t, from});
  last_queued_s_ = t;
}

void SearchPipeline::NoteWindow(const SentinelWindow& window, bool background, bool triggering) {
  // Background is audio that only cleared windows cover, outside the Responder's awake
  // periods. Clips overlap, so a cleared clip is held until no later window can overlap it
  // (the newest one starts after its end) and no later trigger could reach it
  // retroactively, trimmed meanwhile to end where a window that is not background begins
  // (a trigger trims back by its retroactive reach) and to start after the last one ended.
  const int64_t begin = responder_.TriggerSample(window.start_s), end = responder_.TriggerSample(window.end_s);
  const int64_t reach = responder_.TriggerSample(retro_s_);
  if (!background) {
    const int64_t cut = triggering ? begin - reach : begin;
    for (auto& h : held_background_) h.end = std::min(h.end, cut);
    anomalous_end_ = std::max(anomalous_end_, end);
  } else {
    held_background_.push_back({std::max(begin, anomalous_end_), end, end});
  }
  ReleaseBackground(begin - reach);
}

void SearchPipeline::ReleaseBackground(int64_t clips_ending_by) {
  while (!held_background_.empty() && held_background_.front().clip_end <= clips_ending_by) {
    const HeldBackground h = held_background_.front();
    held_background_.pop_front();
    CpuClock clock(&compute_.background_cpu_s);
    responder_.NoteBackground(ring_, h.begin, h.end);
  }
}

void SearchPipeline::RunResponder() {
  while (!pending_.empty()) {
    const int64_t trigger_sample = responder_.TriggerSample(pending_.front().t);
    if (!responder_.Ready(ring_, trigger_sample)) return;
    const std::string from = pending_.front().from;
    const double t = pending_.front().t;
    pending_.pop_front();
    const ResponderWindow window = responder_.Window(trigger_sample);
    if (window.begin_sample < 0) {
      // The first clips end before a whole window has been recorded.
      spdlog::info("run: window ({}) at {:.2f} s not observed: its Responder window would start {:.2f} s before the stream",
                   from, t, -window.start_s);
      continue;
    }
    if (window.begin_sample < ring_.begin_sample()) {
      // Cannot happen with retro_seconds() as computed; a guard, not a crash, if it did.
      spdlog::warn("run: window ({}) at {:.2f} s not observed: no longer in the ring buffer", from, t);
      continue;
    }
    if (!poses_.Covers(window.centre_s)) {
      // A streamed pose log that lags the audio or has stopped: no pose, so no ray. Never a
      // guessed position: the window is reported and skipped.
      SearchEvent e;
      e.type = SearchEvent::Type::kNoPose;
      e.t = static_cast<double>(window.end_s);
      e.from = from;
      e.window_centre_s = window.centre_s;
      e.poses_end_s = poses_.t_last();
      if (no_pose_windows_++ == 0)
        spdlog::warn("run: window ({}) at {:.2f} s not observed: the pose log {} has no pose at its centre {:.3f} s (last row "
                     "at {:.3f} s); later such windows are reported as no_pose events",
                     from, t, poses_.source(), window.centre_s, poses_.t_last());
      events_.push_back(std::move(e));
      continue;
    }
    Observation o;
    {
      CpuClock clock(&compute_.responder_cpu_s);
      o = responder_.Observe(ring_, trigger_sample, poses_);
    }
    const double known_s = o.t_window_end_s;  // when its window is in, whatever the chunking
    observations_.push_back(rays_.Add(std::move(o), known_s, from, &events_, &compute_.localizer_cpu_s));
  }
}

RayLocalization::RayLocalization(const RayConsensusOptions& consensus, const LocalizerOptions& localizer)
    : consensus_options_(consensus), localizer_(localizer), consensus_(consensus) {
  consensus_options_.Validate();
  localizer_.Validate();
}

Observation RayLocalization::Add(Observation o, double t, const std::string& from, std::vector<SearchEvent>* events,
                                 double* localizer_cpu_s) {
  double unused_cpu_s = 0;
  double* cpu_s = localizer_cpu_s ? localizer_cpu_s : &unused_cpu_s;
  if (o.usable) o.refused = SkySideReason(o.world_direction, consensus_options_);
  SearchEvent doa;
  doa.type = SearchEvent::Type::kDoa;
  doa.t = t;
  doa.observation = o;
  doa.from = from;
  events->push_back(std::move(doa));
  {
    CpuClock clock(cpu_s);
    consensus_.Add(ToRay(o));
  }
  if (!o.usable || !o.refused.empty()) return o;
  SearchEvent fix;
  fix.t = t;
  fix.rays_total = consensus_.rays();
  {
    CpuClock clock(cpu_s);
    fix.evidence = consensus_.Locate(localizer_);
  }
  fix.position = fix.evidence.fix;
  fix.type = fix.position.ok ? SearchEvent::Type::kPosition : SearchEvent::Type::kNoFix;
  events->push_back(std::move(fix));
  return o;
}

void SearchPipeline::AlwaysOnResponder() {
  // One observation per Sentinel hop, ending at the newest sample, as a system without the
  // Sentinel would have to run; the rays are thrown away.
  const int64_t hop = std::llround(sentinel_.hop_seconds() * array_.sample_rate);
  if (next_always_on_end_ == 0) next_always_on_end_ = always_on_->history_samples();
  while (ring_.end_sample() >= next_always_on_end_) {
    const int64_t trigger_sample = next_always_on_end_ - always_on_->WindowEnd(0);
    if (trigger_sample >= 0 && ring_.begin_sample() <= next_always_on_end_ - always_on_->history_samples()) {
      const double t = static_cast<double>(always_on_->Window(trigger_sample).centre_s);
      if (poses_.Covers(t)) {
        CpuClock clock(&compute_.always_on_responder_cpu_s);
        always_on_->Observe(ring_, trigger_sample, poses_);
        ++compute_.always_on_observations;
      }
    }
    next_always_on_end_ += hop;
  }
}

}  // namespace skyear
