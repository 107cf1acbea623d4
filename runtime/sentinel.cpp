// The streaming Sentinel (see sentinel.h).
#include "runtime/sentinel.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void SentinelOptions::Validate() const {
  // Below a millisecond a stream would be scored at nearly every sample: a hang, not a choice.
  if (!(hop_seconds == 0 || (hop_seconds >= 0.001 && hop_seconds <= 3600)))
    throw ConfigError("sentinel.hop_seconds (--hop): expected 0 (the model's calibration hop) or seconds in [0.001, 3600], "
                      "got " + std::to_string(hop_seconds));
  if (!(refractory_seconds >= 0)) throw ConfigError("sentinel.refractory_seconds: expected >= 0");
  if (confirm_n < 1 || confirm_k < 1 || confirm_k > confirm_n)
    throw ConfigError("sentinel.confirm_k/confirm_n: expected 1 <= k <= n, got k " + std::to_string(confirm_k) + ", n " +
                      std::to_string(confirm_n));
  if (!(threshold >= 0)) throw ConfigError("sentinel.threshold: expected >= 0 (0: the model's D_th)");
}

Sentinel::Sentinel(ExportedModel& model, const SentinelOptions& options)
    : model_(model), options_(options), frontend_(model.metadata().frontend), adaptive_(model.metadata().adaptive) {
  options_.Validate();
  threshold_ = options_.threshold > 0 ? options_.threshold : model.metadata().threshold;
  model_rate_ = model.metadata().frontend.stft.sample_rate;
  clip_ = model.metadata().frontend.ClipSamples();
  const double calibrated = model.metadata().calibration_hop_seconds > 0 ? model.metadata().calibration_hop_seconds : 0.5;
  hop_seconds_ = options_.hop_seconds > 0 ? options_.hop_seconds : calibrated;
  hop_ = std::max<int64_t>(1, std::llround(hop_seconds_ * model_rate_));
  if (hop_ != std::max<int64_t>(1, std::llround(calibrated * model_rate_)))
    spdlog::warn("Sentinel: clips every {} s, but the model was calibrated at a hop of {} s{}: its false-alarm rate at D_th "
                 "{} (and a calibrated k of n) is not the calibrated one at this hop",
                 hop_seconds_, calibrated, model.metadata().calibration_hop_seconds > 0 ? "" : " (assumed: older export)",
                 threshold_);
}

void Sentinel::AcceptWaveform(int sample_rate, const float* samples, int64_t n) {
  if (n < 0) throw ConfigError("Sentinel: negative sample count");
  if (sample_rate != model_rate_) {
    if (!resampler_) resampler_ = std::make_unique<StreamResampler>(sample_rate, model_rate_);
    if (resampler_->in_rate() != sample_rate)
      throw InputError("Sentinel: the stream's sample rate changed from " + std::to_string(resampler_->in_rate()) + " to " +
                       std::to_string(sample_rate) + " Hz");
    const size_t before = buffer_.size();
    resampler_->Process(samples, static_cast<size_t>(n), &buffer_);
    received_ += static_cast<int64_t>(buffer_.size() - before);
  } else {
    if (resampler_) throw InputError("Sentinel: the stream's sample rate changed to " + std::to_string(sample_rate) + " Hz");
    buffer_.insert(buffer_.end(), samples, samples + n);
    received_ += n;
  }
}

void Sentinel::InputFinished() {
  if (!resampler_) return;
  const size_t before = buffer_.size();
  resampler_->Flush(&buffer_);
  received_ += static_cast<int64_t>(buffer_.size() - before);
}

bool Sentinel::IsReady() const { return next_window_ * hop_ + clip_ <= received_; }

std::vector<SentinelTrigger> Sentinel::Decode(std::vector<SentinelWindow>* scored) {
  std::vector<SentinelTrigger> triggers;
  const int F = frontend_.options().mel.n_mels, T = frontend_.options().n_frames;
  while (IsReady()) {
    const int64_t start = next_window_ * hop_;
    torch::Tensor clip = torch::empty({1, F, T});
    frontend_.ComputeClip(buffer_.data() + (start - buffer_start_), clip.data_ptr<float>());
    SentinelWindow w;
    w.index = next_window_;
    w.start_s = static_cast<double>(start) / model_rate_;
    w.end_s = static_cast<double>(start + clip_) / model_rate_;
    w.d_re = model_.Score(clip)[0].item<double>();
    w.score = adaptive_.Accept(w.d_re);
    if (scored) scored->push_back(w);
    recent_.push_back(w.score > threshold_);
    if (static_cast<int>(recent_.size()) > options_.confirm_n) recent_.erase(recent_.begin());
    const int above = static_cast<int>(std::count(recent_.begin(), recent_.end(), true));
    // A calibrated k of n (the model's adaptive confirm) stays above D_th for up to n - k
    // windows after a call ends; a trigger there, once the refractory time has passed, would
    // point the Responder at the silence after the call. So the newest window's own score must
    // be above D_th too, which every first crossing of the k of n satisfies.
    const bool newest_above = adaptive_.last_window_score() > threshold_;
    if (recent_.back() && newest_above && above >= options_.confirm_k &&
        w.end_s - last_trigger_s_ >= options_.refractory_seconds) {
      triggers.push_back({w.end_s, w.d_re, threshold_, w.score, w.start_s, w.end_s, w.index,
                          std::vector<float>(clip.data_ptr<float>(), clip.data_ptr<float>() + clip.numel())});
      last_trigger_s_ = w.end_s;
    }
    ++next_window_;
  }
  // Drop samples no future window needs.
  const int64_t keep_from = next_window_ * hop_;
  if (keep_from > buffer_start_) {
    const int64_t drop = std::min<int64_t>(keep_from - buffer_start_, static_cast<int64_t>(buffer_.size()));
    buffer_.erase(buffer_.begin(), buffer_.begin() + drop);
    buffer_start_ += drop;
  }
  return triggers;
}

void Sentinel::Reset() {
  resampler_.reset();
  buffer_.clear();
  buffer_start_ = received_ = next_window_ = 0;
  last_trigger_s_ = -1e300;
  recent_.clear();
  adaptive_.Reset();
}

double Sentinel::seconds_accepted() const { return static_cast<double>(received_) / model_rate_; }

}  // namespace skyear
