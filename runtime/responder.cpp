// The Responder: one DoA observation per trigger (see responder.h).
#include "runtime/responder.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void ResponderOptions::Validate() const {
  if (!(retro_seconds >= 0) || !std::isfinite(retro_seconds))
    throw ConfigError("responder.retro_seconds: expected a finite number of seconds >= 0, got " +
                      std::to_string(retro_seconds));
  if (!(post_seconds >= 0) || !std::isfinite(post_seconds))
    throw ConfigError("responder.post_seconds: expected a finite number of seconds >= 0, got " +
                      std::to_string(post_seconds));
  if (!(retro_seconds + post_seconds > 0))
    throw ConfigError("responder.retro_seconds + responder.post_seconds: expected a window longer than 0 s");
  gcc.Validate();
  RequireOneOf(weighting, {"phat", "noise-aware"}, "responder.weighting");
  RequireOneOf(noise_source, {"background", "before-window"}, "responder.noise_source");
  if (!(noise_memory_seconds > 0) || !std::isfinite(noise_memory_seconds))
    throw ConfigError("responder.noise_memory_seconds: expected a finite number of seconds > 0, got " +
                      std::to_string(noise_memory_seconds));
  if (!(noise_seconds > 0) || !std::isfinite(noise_seconds))
    throw ConfigError("responder.noise_seconds: expected a finite number of seconds > 0, got " +
                      std::to_string(noise_seconds));
  if (!(noise_gap_seconds >= 0) || !std::isfinite(noise_gap_seconds))
    throw ConfigError("responder.noise_gap_seconds: expected a finite number of seconds >= 0, got " +
                      std::to_string(noise_gap_seconds));
  RequireOneOf(snr_weight, {"none", "wiener", "ml"}, "responder.snr_weight");
  if (!(noise_smoothing_hz > 0) || !std::isfinite(noise_smoothing_hz))
    throw ConfigError("responder.noise_smoothing_hz: expected a finite frequency > 0 Hz, got " +
                      std::to_string(noise_smoothing_hz));
  if (!(min_quality >= 0 && min_quality <= 1))
    throw ConfigError("responder.min_quality: expected 0 <= min_quality <= 1, got " + std::to_string(min_quality));
}

Ray ToRay(const Observation& observation) {
  Ray ray;
  ray.origin = observation.origin;
  ray.direction = observation.world_direction;
  ray.weight = observation.usable && observation.refused.empty() ? observation.quality : 0.0;
  return ray;
}

namespace {

const ResponderOptions& Validated(const ResponderOptions& options) {
  options.Validate();
  return options;
}

int64_t Samples(double seconds, int sample_rate) { return std::llround(seconds * sample_rate); }

std::string Seconds(double t) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  s << t;
  return s.str();
}

// The ring buffer's message without its "ring buffer: " prefix, which the rethrow adds again.
std::string Reason(const WindowUnavailable& e) {
  const std::string what = e.what(), prefix = "ring buffer: ";
  return what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
}

}  // namespace

Responder::Responder(const ArrayConfig& array, const ResponderOptions& options)
    : array_(array),
      options_(Validated(options)),
      retro_samples_(Samples(options.retro_seconds, array.sample_rate)),
      post_samples_(Samples(options.post_seconds, array.sample_rate)),
      noise_samples_(std::max<int64_t>(1, Samples(options.noise_seconds, array.sample_rate))),
      gap_samples_(Samples(options.noise_gap_seconds, array.sample_rate)),
      gcc_(array, static_cast<int>(retro_samples_ + post_samples_), options.gcc),
      noise_aware_(options.weighting == "noise-aware"),
      from_background_(noise_aware_ && options.noise_source == "background"),
      snr_weight_(!noise_aware_                    ? SnrWeight::kNone
                  : options.snr_weight == "wiener" ? SnrWeight::kWiener
                  : options.snr_weight == "ml"     ? SnrWeight::kMl
                                                   : SnrWeight::kNone) {
  const int bins = gcc_.num_bins(), num_mics = array_.num_mics();
  const double bin_hz = static_cast<double>(array_.sample_rate) / gcc_.fft_size();
  smoothing_half_width_ = std::max(0, static_cast<int>(std::lround(0.5 * options_.noise_smoothing_hz / bin_hz)));
  if (noise_aware_) {
    cross_sum_.assign(num_mics, std::vector<std::complex<double>>(bins, 0.0));
    noise_cross_.assign(num_mics, std::vector<std::complex<float>>(bins, 0.0f));
  }
  if (snr_weight_ != SnrWeight::kNone) {
    power_sum_.assign(num_mics, std::vector<double>(bins, 0.0));
    noise_power_.assign(num_mics, std::vector<double>(bins, 0.0));
    window_power_.assign(num_mics, std::vector<double>(bins, 0.0));
    bin_weights_.assign(num_mics, std::vector<float>(bins, 0.0f));
    prefix_.resize(bins + 1);
  }
  pointers_.resize(num_mics);
}

int64_t Responder::history_samples() const {
  return window_samples() + (noise_aware_ && !from_background_ ? gap_samples_ + noise_samples_ : 0);
}

void Responder::ClearNoiseSums() {
  for (auto& c : cross_sum_) std::fill(c.begin(), c.end(), 0.0);
  for (auto& p : power_sum_) std::fill(p.begin(), p.end(), 0.0);
}

void Responder::ResetBackground() {
  ClearNoiseSums();
  background_weight_ = 0.0;
  background_blocks_ = 0;
  cleared_begin_ = cleared_end_ = -1;
  background_until_ = 0;
}

void Responder::NoteBackground(const RingBuffer& ring, int64_t begin_sample, int64_t end_sample) {
  if (!from_background_ || end_sample <= begin_sample) return;
  if (ring.channels() != array_.num_mics())
    throw InputError("responder: the ring buffer holds " + std::to_string(ring.channels()) + " channels but array '" +
                     array_.name + "' has " + std::to_string(array_.num_mics()) + " mics");
  // Sentinel clips overlap (hop < clip) and are shorter than a 1 s window, so blocks are cut
  // from the union of consecutive cleared clips, never from across an anomalous one.
  if (cleared_end_ < 0 || begin_sample > cleared_end_) cleared_begin_ = begin_sample;
  cleared_end_ = std::max(cleared_end_, end_sample);
  const int64_t block = window_samples();
  for (int64_t start = std::max(cleared_begin_, background_until_); start + block <= cleared_end_; start += block) {
    background_until_ = start + block;
    std::vector<std::vector<float>> samples;
    try {
      samples = ring.ReadWindow(start + block, static_cast<int>(block));
    } catch (const WindowUnavailable&) {
      continue;  // overwritten already: the estimate just has one block fewer
    }
    for (int m = 0; m < array_.num_mics(); ++m) pointers_[m] = samples[m].data();
    gcc_.Transform(pointers_);
    // Forgetting: each block's weight falls by exp(-block / memory) per later block.
    const double decay = std::exp(-static_cast<double>(block) / array_.sample_rate / options_.noise_memory_seconds);
    AccumulateNoiseBlock(decay);
    background_weight_ = decay * background_weight_ + 1.0;
    ++background_blocks_;
  }
}

void Responder::AccumulateNoiseBlock(double decay) {
  const int num_mics = array_.num_mics(), lo = gcc_.first_bin(), hi = gcc_.last_bin();
  const auto& x0 = gcc_.spectrum(0);
  for (int m = 1; m < num_mics; ++m) {
    const auto& x = gcc_.spectrum(m);
    auto& c = cross_sum_[m];
    for (int k = lo; k <= hi; ++k)
      c[k] = decay * c[k] + std::complex<double>(x[k]) * std::conj(std::complex<double>(x0[k]));
  }
  if (snr_weight_ != SnrWeight::kNone)
    for (int m = 0; m < num_mics; ++m) {
      const auto& x = gcc_.spectrum(m);
      auto& p = power_sum_[m];
      for (int k = lo; k <= hi; ++k) p[k] = decay * p[k] + std::norm(x[k]);
    }
}

void Responder::SetNoiseEstimate(double scale) {
  const int num_mics = array_.num_mics(), lo = gcc_.first_bin(), hi = gcc_.last_bin();
  for (int m = 1; m < num_mics; ++m)
    for (int k = lo; k <= hi; ++k) noise_cross_[m][k] = std::complex<float>(cross_sum_[m][k] * scale);
  if (snr_weight_ != SnrWeight::kNone)
    for (int m = 0; m < num_mics; ++m) {
      for (int k = lo; k <= hi; ++k) noise_power_[m][k] = power_sum_[m][k] * scale;
      SmoothInBand(noise_power_[m]);
    }
}

int64_t Responder::TriggerSample(double t_trig_s) const {
  if (!std::isfinite(t_trig_s)) throw InputError("responder: the trigger time is not finite");
  return Samples(t_trig_s, array_.sample_rate);
}

ResponderWindow Responder::Window(int64_t trigger_sample) const {
  ResponderWindow w;
  w.begin_sample = trigger_sample - retro_samples_;
  w.end_sample = trigger_sample + post_samples_;
  const double rate = array_.sample_rate;
  w.start_s = w.begin_sample / rate;
  w.end_s = w.end_sample / rate;
  w.centre_s = 0.5 * (w.start_s + w.end_s);
  return w;
}

void Responder::SmoothInBand(std::vector<double>& power) {
  // A centred moving average over the band, shortened at its edges (never reaching
  // outside the band, where the spectra are not used).
  const int lo = gcc_.first_bin(), hi = gcc_.last_bin(), h = smoothing_half_width_;
  if (h == 0) return;
  prefix_[lo] = 0.0;
  for (int k = lo; k <= hi; ++k) prefix_[k + 1] = prefix_[k] + power[k];
  for (int k = lo; k <= hi; ++k) {
    const int a = std::max(lo, k - h), b = std::min(hi, k + h);
    power[k] = (prefix_[b + 1] - prefix_[a]) / (b - a + 1);
  }
}

void Responder::EstimateNoise(const std::vector<std::vector<float>>& noise) {
  // Blocks of the window's length, so a rotor tone leaks into its neighbouring bins exactly
  // as it does in the window; evenly spread (overlapping if need be) over the stretch.
  const int num_mics = array_.num_mics();
  const int64_t block = std::min<int64_t>(window_samples(), noise_samples_);
  const int64_t blocks = (noise_samples_ + block - 1) / block;
  ClearNoiseSums();
  for (int64_t b = 0; b < blocks; ++b) {
    const int64_t start = blocks == 1 ? 0 : b * (noise_samples_ - block) / (blocks - 1);
    for (int m = 0; m < num_mics; ++m) pointers_[m] = noise[m].data() + start;
    gcc_.Transform(pointers_, static_cast<int>(block));
    AccumulateNoiseBlock(1.0);
  }
  // Spectral power grows with the length transformed: put the estimates on the window's scale.
  SetNoiseEstimate(static_cast<double>(window_samples()) / (static_cast<double>(blocks) * block));
}

void Responder::ComputeSnrWeights(std::string& note) {
  const int num_mics = array_.num_mics(), lo = gcc_.first_bin(), hi = gcc_.last_bin();
  for (int m = 0; m < num_mics; ++m) {
    const auto& x = gcc_.spectrum(m);
    auto& snr = window_power_[m];
    for (int k = lo; k <= hi; ++k) snr[k] = std::norm(x[k]);
    SmoothInBand(snr);
    // The power becomes the SNR estimate in place: s = P / N - 1, at least 0. A digitally
    // silent noise stretch (N = 0) leaves any power in the window as signal.
    for (int k = lo; k <= hi; ++k) {
      const double n = noise_power_[m][k], p = snr[k];
      snr[k] = n > 0 ? std::max(0.0, p / n - 1.0) : (p > 0 ? 1e12 : 0.0);
    }
  }
  const bool ml = snr_weight_ == SnrWeight::kMl;
  auto weight = [ml](double a, double b) {
    return ml ? a * b / (1.0 + a + b) : std::sqrt(a / (1.0 + a) * (b / (1.0 + b)));
  };
  const auto& s0 = window_power_[0];
  for (int m = 1; m < num_mics; ++m) {
    const auto& sm = window_power_[m];
    auto& w = bin_weights_[m];
    double largest = 0.0;
    for (int k = lo; k <= hi; ++k) largest = std::max(largest, weight(sm[k], s0[k]));
    if (!(largest > 0)) {
      // No bin stands above the noise estimate: nothing to prefer.
      std::fill(w.begin() + lo, w.begin() + hi + 1, 1.0f);
      note += (note.empty() ? "" : "; ") + std::string("pair ") + std::to_string(m) +
              ": no bin above the noise estimate, no SNR weight";
      continue;
    }
    // Scaled to at most 1: only ratios matter, and float sums stay far from overflow.
    for (int k = lo; k <= hi; ++k) w[k] = static_cast<float>(weight(sm[k], s0[k]) / largest);
  }
}

void OrientObservation(const Eigen::Vector3d& body_direction, const Pose& pose, Observation* observation) {
  if (!body_direction.allFinite() || !(std::abs(body_direction.norm() - 1.0) < 1e-6))
    throw InputError("responder: the direction at t = " + Seconds(pose.t) + " s is not a finite unit vector");
  if (!pose.position.allFinite() || !std::isfinite(pose.roll) || !std::isfinite(pose.pitch) || !std::isfinite(pose.yaw))
    throw InputError("responder: the pose at t = " + Seconds(pose.t) + " s is not finite");
  Observation& obs = *observation;
  obs.body_direction = body_direction;
  obs.azimuth = std::atan2(obs.body_direction.y(), obs.body_direction.x());
  obs.elevation = std::asin(std::clamp(obs.body_direction.z(), -1.0, 1.0));
  obs.pose = pose;
  obs.origin = pose.position;
  obs.world_direction = (pose.BodyToWorld() * obs.body_direction).normalized();
  obs.world_azimuth = std::atan2(obs.world_direction.y(), obs.world_direction.x());
  obs.world_elevation = std::asin(std::clamp(obs.world_direction.z(), -1.0, 1.0));
}

Observation Responder::Observe(const RingBuffer& ring, int64_t trigger_sample, const PoseLog& poses) {
  return Observe(ring, trigger_sample, poses.At(Window(trigger_sample).centre_s));
}

Observation Responder::Observe(const RingBuffer& ring, int64_t trigger_sample, const Pose& pose) {
  const int num_mics = array_.num_mics();
  if (ring.channels() != num_mics)
    throw InputError("responder: the ring buffer holds " + std::to_string(ring.channels()) + " channels but array '" +
                     array_.name + "' has " + std::to_string(num_mics) + " mics");
  if (!pose.position.allFinite() || !std::isfinite(pose.roll) || !std::isfinite(pose.pitch) || !std::isfinite(pose.yaw))
    throw InputError("responder: the pose at t = " + Seconds(pose.t) + " s is not finite");
  const ResponderWindow window = Window(trigger_sample);
  const double rate = array_.sample_rate;
  const std::string trigger = "the trigger at " + Seconds(trigger_sample / rate) + " s";

  Observation obs;
  obs.trigger_sample = trigger_sample;
  obs.t_trigger_s = trigger_sample / rate;
  obs.t_window_start_s = window.start_s;
  obs.t_window_end_s = window.end_s;
  obs.t_window_centre_s = window.centre_s;
  obs.weighting = "phat";

  std::vector<std::vector<float>> samples;
  try {
    samples = ring.ReadWindow(window.end_sample, window_samples());
  } catch (const WindowUnavailable& e) {
    throw WindowUnavailable("responder: the window [" + Seconds(window.start_s) + ", " + Seconds(window.end_s) +
                            ") s of " + trigger + " is not available: " + Reason(e));
  }

  bool noise_estimated = false;
  if (from_background_) {
    if (background_weight_ > 0) {
      SetNoiseEstimate(1.0 / background_weight_);  // blocks have the window's length: its scale already
      noise_estimated = true;
      obs.weighting = "noise-aware";
    } else {
      obs.note = "no background cleared by the Sentinel yet: plain PHAT";
    }
  } else if (noise_aware_) {
    const int64_t noise_end = window.begin_sample - gap_samples_, noise_begin = noise_end - noise_samples_;
    if (noise_begin < 0) {
      obs.note = "the noise stretch [" + Seconds(noise_begin / rate) + ", " + Seconds(noise_end / rate) +
                 ") s starts before the stream: plain PHAT";
    } else {
      std::vector<std::vector<float>> noise;
      try {
        noise = ring.ReadWindow(noise_end, noise_samples_);
      } catch (const WindowUnavailable& e) {
        throw WindowUnavailable("responder: the noise stretch [" + Seconds(noise_begin / rate) + ", " +
                                Seconds(noise_end / rate) + ") s before " + trigger +
                                " is not available (the ring buffer must hold history_samples() = " +
                                std::to_string(history_samples()) + " samples behind the window's end): " + Reason(e));
      }
      EstimateNoise(noise);
      noise_estimated = true;
      obs.weighting = "noise-aware";
    }
  }
  for (int m = 0; m < num_mics; ++m) pointers_[m] = samples[m].data();
  gcc_.Transform(pointers_);
  const bool snr_weighted = noise_estimated && snr_weight_ != SnrWeight::kNone;
  if (snr_weighted) ComputeSnrWeights(obs.note);
  gcc_.Correlate(tdoas_, snr_weighted ? &bin_weights_ : nullptr, noise_estimated ? &noise_cross_ : nullptr);
  obs.peaks = tdoas_;

  std::vector<double> mic_weights;
  double sharpness = 0.0;
  for (int m = 1; m < num_mics; ++m) {
    const TdoaEstimate& e = tdoas_[m];
    sharpness += e.peak > 0 ? std::clamp(1.0 - e.second_peak / e.peak, 0.0, 1.0) : 0.0;
  }
  if (options_.weight_mics_by_peak) {
    mic_weights.assign(num_mics, 1.0);
    // A floor keeps every mic in, so a silent window still has a (meaningless, zero
    // quality) solution instead of a rank-deficient one.
    for (int m = 1; m < num_mics; ++m) mic_weights[m] = std::max(tdoas_[m].peak, 1e-3);
  }
  const DoaEstimate doa = EstimateDoa(array_, TdoaSeconds(tdoas_), mic_weights,
                                     options_.ground_side ? PlaneSide::kGround : PlaneSide::kFree);

  OrientObservation(doa.u, pose, &obs);
  obs.planar = doa.planar;
  obs.ground_side_forced = doa.ground_side_forced;
  obs.residual = doa.residual;
  obs.fit_quality = doa.quality;
  obs.sharpness = sharpness / (num_mics - 1);
  obs.quality = obs.fit_quality * obs.sharpness;
  obs.usable = obs.quality >= options_.min_quality;
  return obs;
}

}  // namespace skyear
