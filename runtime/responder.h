// The Responder: what runs after a Sentinel trigger. It waits until the ring buffer holds
// the window [t_trig - tau_retro, t_trig + tau_post) of all M channels, finds the TDoA of
// every mic against mic 0 by GCC (runtime/gcc_phat.h), solves the body-frame direction of
// arrival by least squares (runtime/doa.h), and turns it into the world frame with the UAV
// pose at the window centre: one Observation, i.e. one ray of the continuous localisation
// (runtime/localizer.h).
//
// Band (defaults, from physics, not tuned on data): 300 Hz to 4 kHz.
// - Below ~300 Hz a multirotor's blade-passing tone (2-blade props at 5000-9000 rpm:
//   170-300 Hz) and its broadband rotor noise are strongest, while the victim's voice
//   carries little energy there (shouted speech peaks around 0.5-1 kHz). These bins also
//   barely measure a delay: over the 0.1 m baselines of circular7 the largest phase
//   difference at 300 Hz is 0.55 rad, and PHAT would still give them full weight.
// - Above ~4 kHz the voice is 20 dB or more below its peak, and air absorbs ~0.03 dB/m at
//   4 kHz but ~0.1 dB/m at 8 kHz (ISO 9613-1, 20 C, 50% RH), i.e. 20 dB more over 200 m:
//   at search ranges those bins hold sensor and motor noise, which PHAT's equal weighting
//   would add to the correlation at full weight.
//
// Weighting (`weighting`):
// - "phat": every bin of the band weighs the same (phase only).
// - "noise-aware": the ego-noise of a UAV comes from its own rotors, fixed in the body
//   frame, so it is directional and, between throttle changes, stationary: coherent
//   across the mics, it puts a second delay into every bin it dominates, which PHAT
//   (phase only) gives full weight to. The Responder estimates the noise cross-spectrum
//   E[X_m conj(X_0)] from audio without the victim, as a mean over blocks of the window's
//   length, and subtracts it from the window's cross-spectrum before the PHAT weighting:
//   the rotor's delay leaves the correlation, what remains of it is estimation noise
//   without a preferred delay. Where that audio comes from (`noise_source`):
//   - "background" (default): the stretches the Sentinel cleared (D_re <= D_th), which the
//     pipeline passes to NoteBackground(); the Responder averages their blocks with an
//     exponential memory of noise_memory_seconds, so throttle changes are followed while
//     many seconds of ego-noise go into the estimate. Why not the audio just before the
//     window: a victim calls for seconds, and the Sentinel fires only once it has heard
//     enough of the call, so the seconds before the trigger often hold the victim too, and
//     subtracting them removes the victim's own delay (seen on the simulated desert
//     flyover: the call began 1.8 s before the trigger).
//   - "before-window": the stretch [start - gap - noise_seconds, start - gap) for a window
//     starting at `start`.
//   Without an estimate yet (no cleared block; or a stretch before the stream's start) the
//   Responder falls back to PHAT and says so (Observation::note).
//   `snr_weight` adds a per-bin SNR weight on top, from the noise and window power spectra
//   (s = P / N - 1, smoothed over noise_smoothing_hz): "wiener", sqrt(G_m G_0) with
//   G = s / (1 + s), or "ml", the Hannan-Thomson weight for uncorrelated noise written with
//   SNRs, s_m s_0 / (1 + s_m + s_0). Both were measured worse than none at low SNR (below).
// Default: noise-aware without SNR weight, from the measurement in
// tests/runtime/responder_test.cpp (NoiseAwareWeightingAgainstPhat): a band-limited
// victim 20-80 degrees below the array plane, a rotor source from around the array plane
// (harmonics of 190 Hz plus as much red broadband noise, 6 dB above the victim; 3% faster
// in the window than in the noise stretch, so its tones have moved) and white noise; the
// median DoA error in degrees over 20 seeded directions per column (with the |u| = 1 DoA
// of runtime/doa.h), as mean +- standard deviation over 20 independent seed sets
// (DISABLED_WeightingsOverSeedSets there; the test runs set 0):
//   victim / white noise:     +10 dB       0 dB         -5 dB        -10 dB       all four
//   circular7 (non-planar)
//     phat                  1.00+-0.15   1.31+-0.18   1.75+-0.25   2.78+-0.39   1.59+-0.11
//     noise-aware           0.83+-0.15   0.82+-0.14   1.04+-0.18   1.87+-0.30   1.05+-0.10
//     noise-aware + wiener  0.54+-0.10   0.59+-0.08   1.05+-0.16   2.39+-0.44   0.85+-0.08
//     noise-aware + ml      0.31+-0.05   0.70+-0.10   1.47+-0.17   4.04+-0.64   1.01+-0.11
//   flat ring (planar)
//     phat                  1.69+-0.23   1.88+-0.26   2.20+-0.33   3.14+-0.40   2.12+-0.14
//     noise-aware           1.37+-0.15   1.02+-0.15   1.18+-0.15   2.11+-0.39   1.33+-0.11
//     noise-aware + wiener  0.76+-0.10   0.64+-0.10   1.31+-0.17   2.53+-0.36   1.04+-0.08
//     noise-aware + ml      0.39+-0.07   0.83+-0.12   1.59+-0.25   4.45+-0.62   1.12+-0.09
// The subtraction helps over the SNRs taken together (noise-aware over phat, the ratio of
// a set's medians: 0.66 +- 0.08 non-planar, 0.63 +- 0.07 planar) and at the low end (-5 and
// -10 dB together: 0.61 +- 0.09 and 0.60 +- 0.09; noise-aware is the better on 73% of those
// recordings); no set had a ratio above 0.86. At -10 dB alone a set's 40 directions are too
// few to tell (ratio 0.50 to 1.10; 0.67 over all 800). An SNR weight on top cuts the error
// at high SNR (+10 dB: by 35-45% with wiener, 60-70% with ml) but makes the low-SNR end
// worse: at -10 dB, over all 20 sets, medians of 2.35 / 2.54 degrees with wiener and
// 3.96 / 4.44 with ml against 1.81 / 2.13 without (non-planar / planar); ml is the worse
// in every set, wiener in 16 of 20. Presumably their weights come from noisy per-bin SNR
// estimates and suppress the faint high-frequency bins that carry most of the delay. A far
// victim is heard at low SNR and a near one is located well either way, so the default
// takes the better low end. (The first design tried, an
// SNR weight on PHAT without the subtraction, was worse than plain PHAT from 0 dB down: it
// favours bins where victim and rotor are comparable, where the coherent rotor biases the
// phase.) A simulation, not field data: recheck on recorded flights. Cost: one Observe
// takes ~1.3 ms with the noise stretch against ~0.6 ms for phat (bench/responder_bench).
#pragma once

#include <Eigen/Core>
#include <complex>
#include <cstdint>
#include <string>
#include <vector>

#include "audio/array.h"
#include "runtime/doa.h"
#include "runtime/gcc_phat.h"
#include "runtime/localizer.h"
#include "runtime/pose_log.h"
#include "runtime/ring_buffer.h"

namespace skyear {

// The band the Responder correlates over by default (see the header comment).
inline GccPhatOptions ResponderGccDefaults() {
  GccPhatOptions gcc;
  gcc.f_lo = 300.0;
  gcc.f_hi = 4000.0;
  return gcc;
}

struct ResponderOptions {
  // tau_retro: the window starts this long before t_trig. The Sentinel fires at the end of
  // the clip in which it heard the victim (0.96 s by default), so the window is the end of
  // that clip: audio the Sentinel found anomalous (what comes after it may be a pause). Half
  // a second, not the whole clip, because the UAV moves while the window is recorded and
  // one pose (the window centre) serves the whole window: passing 3 m over a source at
  // 10 m/s the median DoA error is 8 degrees with 0.5 s and 19 with 1 s
  // (responder_motion_test); on the shipped flights the shorter window gave the better fixes
  // (docs/results, "Localisation from consistent rays"). With the Sentinel's 0.5 s hop the
  // windows still tile the audio.
  double retro_seconds = 0.5;
  // tau_post: and ends this long after it; the Responder waits until it is recorded.
  double post_seconds = 0.0;
  GccPhatOptions gcc = ResponderGccDefaults();
  std::string weighting = "noise-aware";  // "phat" | "noise-aware"
  std::string noise_source = "background";  // "background" | "before-window" (see above)
  // "background" only: the time constant of the exponential forgetting.
  double noise_memory_seconds = 10.0;
  // "before-window" only: the length of the noise stretch and its distance before the window.
  double noise_seconds = 1.0;
  double noise_gap_seconds = 0.0;
  // Noise-aware only: "none" | "wiener" | "ml", and the frequency smoothing of the power
  // spectra it uses. 40 Hz is well below the spacing of rotor harmonics (the blade-passing
  // frequency, >= ~100 Hz), so the gaps between them are kept, and gives each smoothed bin
  // of a 0.5 s window ~40 degrees of freedom.
  std::string snr_weight = "none";
  double noise_smoothing_hz = 40.0;
  // Weights each mic's DoA equation by its correlation peak, so a mic that hears little
  // of the source (occluded, failing) pulls the direction less.
  bool weight_mics_by_peak = true;
  // A flat array's sky-side solution is replaced by its ground-side one (PlaneSide::kGround
  // in runtime/doa.h says when and why). Off by default: the search pipeline refuses
  // sky-side rays instead (search.consensus.max_elevation_deg), which on the shipped
  // flyover gave better fixes than mirroring them (docs/results): a mirrored ray's elevation
  // is computed from |u| = 1, not measured.
  bool ground_side = false;
  // Observations of lower quality (Observation::quality) are kept but marked unusable and
  // give a ray of weight 0.
  double min_quality = 0.1;

  template <class V>
  void Visit(V& v) {
    v("retro_seconds", retro_seconds);
    v("post_seconds", post_seconds);
    v("gcc", gcc);
    v("weighting", weighting);
    v("noise_source", noise_source);
    v("noise_memory_seconds", noise_memory_seconds);
    v("noise_seconds", noise_seconds);
    v("noise_gap_seconds", noise_gap_seconds);
    v("snr_weight", snr_weight);
    v("noise_smoothing_hz", noise_smoothing_hz);
    v("weight_mics_by_peak", weight_mics_by_peak);
    v("ground_side", ground_side);
    v("min_quality", min_quality);
  }
  void Validate() const;
};

// The samples one trigger's window covers, [begin_sample, end_sample), and the same in
// seconds on the array's clock (sample n is at n / sample_rate).
struct ResponderWindow {
  int64_t begin_sample = 0, end_sample = 0;
  double start_s = 0.0, end_s = 0.0, centre_s = 0.0;
};

struct Observation {
  int64_t trigger_sample = 0;
  double t_trigger_s = 0.0;
  double t_window_start_s = 0.0, t_window_end_s = 0.0, t_window_centre_s = 0.0;

  // Body frame (x forward, y left, z up): unit vector from the array towards the source,
  // and its azimuth and elevation as DoaEstimate defines them.
  Eigen::Vector3d body_direction = -Eigen::Vector3d::UnitZ();
  double azimuth = 0.0, elevation = 0.0;
  bool planar = false;  // solved with the planar-array rule (ground side of the array plane)
  bool ground_side_forced = false;  // a sky-side solution moved to the ground side (ground_side)

  // World frame: the ray from the UAV position at the window centre along the DoA turned
  // by the attitude there.
  Pose pose;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d world_direction = -Eigen::Vector3d::UnitZ();
  double world_azimuth = 0.0, world_elevation = 0.0;

  // Path-length misfit of the TDoAs to one plane wave (DoaEstimate::residual, metres) and
  // its score exp(-(residual / one sample of path)^2 / 2).
  double residual = 0.0;
  double fit_quality = 0.0;
  // Mean over mics 1..M-1 of 1 - second_peak / peak: 1 for one clean correlation peak,
  // near 0 when another delay (the rotor's, an echo) correlates about as well.
  double sharpness = 0.0;
  // fit_quality x sharpness: high only when every pair agrees on one delay and the delays
  // agree on one direction.
  double quality = 0.0;
  bool usable = false;  // quality >= min_quality
  // Why the localiser must not use the ray although it is usable (a sky-side direction, see
  // runtime/ray_consensus.h); empty when it may. Set by the search pipeline.
  std::string refused;

  std::string weighting;  // the weighting applied: "phat" or "noise-aware"
  std::string note;       // why noise-aware weighting was not (fully) applied; empty otherwise
  std::vector<TdoaEstimate> peaks;  // per mic; peaks[0] is mic 0 against itself
};

// Points `observation` along a body-frame unit direction seen from `pose`: sets body_direction,
// azimuth and elevation (DoaEstimate's definitions), pose, origin (the pose's
// position), world_direction (BodyToWorld() turns it) and its world azimuth and elevation.
// Responder::Observe ends with it; directions estimated elsewhere (skyear localize: another
// DoA system's) become rays through it too, exactly as the Responder's do. Throws
// InputError for a direction that is not a finite unit vector (within 1e-6) or a
// non-finite pose.
void OrientObservation(const Eigen::Vector3d& body_direction, const Pose& pose, Observation* observation);

// The observation as a ray for IntersectRays: weight quality if usable, else 0. Only the
// ratios between rays matter to the position; the scale matters only beside the
// localiser's ground prior.
Ray ToRay(const Observation& observation);

// One instance serves one array and one set of options; it owns its GCC plans and buffers.
// Not thread-safe: use one per thread.
class Responder {
 public:
  // Throws ConfigError for invalid options or array, or a window too short for the lags
  // the array needs.
  Responder(const ArrayConfig& array, const ResponderOptions& options = {});

  const ArrayConfig& array() const { return array_; }
  const ResponderOptions& options() const { return options_; }
  int window_samples() const { return static_cast<int>(retro_samples_ + post_samples_); }
  // Samples the ring buffer must still hold, behind WindowEnd(), for Observe: the window,
  // and for noise-aware weighting from "before-window" also the gap and the noise stretch.
  // Size the ring buffer to this plus the longest delay between WindowEnd() and the call
  // (and, for "background", between the end of a cleared stretch and NoteBackground()).
  int64_t history_samples() const;

  // "background" noise source: the Sentinel found [begin_sample, end_sample) free of the
  // victim. Overlapping or adjacent stretches join; every new whole block of the window's
  // length in them goes into the noise estimate (a block no longer in the ring buffer is
  // skipped). Ignored for other weightings and sources. Throws InputError for a ring buffer
  // whose channels differ from the array's mics.
  void NoteBackground(const RingBuffer& ring, int64_t begin_sample, int64_t end_sample);
  // Seconds of cleared audio in the noise estimate so far (before forgetting).
  double background_seconds() const { return static_cast<double>(background_blocks_) * window_samples() / array_.sample_rate; }
  // Forgets the noise estimate (a new flight, a change of airframe).
  void ResetBackground();

  // The sample of a Sentinel trigger time given in seconds of the stream.
  int64_t TriggerSample(double t_trig_s) const;
  ResponderWindow Window(int64_t trigger_sample) const;
  // The ring buffer's end_sample() from which Observe(trigger_sample) can run: the end of
  // the post window.
  int64_t WindowEnd(int64_t trigger_sample) const { return Window(trigger_sample).end_sample; }
  bool Ready(const RingBuffer& ring, int64_t trigger_sample) const { return ring.end_sample() >= WindowEnd(trigger_sample); }

  // One observation of the trigger at trigger_sample. pose: the UAV pose at
  // Window(trigger_sample).centre_s. Throws InputError naming both counts when the ring
  // buffer's channels differ from the array's mics, and WindowUnavailable (saying which
  // stretch and trigger) when the window or the noise stretch is not, or no longer, in
  // the ring buffer (a noise stretch before the stream's start falls back to PHAT instead).
  Observation Observe(const RingBuffer& ring, int64_t trigger_sample, const Pose& pose_at_window_centre);
  // The same with the pose interpolated from a log at the window centre.
  Observation Observe(const RingBuffer& ring, int64_t trigger_sample, const PoseLog& poses);

 private:
  enum class SnrWeight { kNone, kWiener, kMl };
  // noise_cross_ (and noise_power_ for an SNR weight) from the noise stretch.
  void EstimateNoise(const std::vector<std::vector<float>>& noise);
  // cross_sum_ (and power_sum_) = decay x themselves + the block in gcc_'s spectra: decay 1
  // sums a noise stretch's blocks, decay < 1 keeps the background's forgetting average.
  void AccumulateNoiseBlock(double decay);
  void ClearNoiseSums();
  // noise_cross_ (and noise_power_, smoothed) = scale x the sums.
  void SetNoiseEstimate(double scale);
  void SmoothInBand(std::vector<double>& power);
  // bin_weights_ from noise_power_ and the window's spectra, which gcc_ must hold; a pair
  // left without an SNR weight is added to `note`.
  void ComputeSnrWeights(std::string& note);

  ArrayConfig array_;
  ResponderOptions options_;
  int64_t retro_samples_, post_samples_, noise_samples_, gap_samples_;
  GccPhat gcc_;
  bool noise_aware_;
  bool from_background_;  // noise_source == "background"
  SnrWeight snr_weight_;
  // "background": the decayed count of blocks in cross_sum_ / power_sum_.
  double background_weight_ = 0.0;
  int64_t background_blocks_ = 0;
  int64_t cleared_begin_ = -1, cleared_end_ = -1;  // the cleared stretch being collected
  int64_t background_until_ = 0;                    // samples before this are in the average
  int smoothing_half_width_;  // bins either side in the frequency smoothing
  // Noise sums per mic, per bin: of the current noise stretch ("before-window"), or the
  // background's average, decayed by exp(-block / memory) per block ("background").
  std::vector<std::vector<std::complex<double>>> cross_sum_;
  std::vector<std::vector<double>> power_sum_;                 // SNR weights only
  std::vector<std::vector<std::complex<float>>> noise_cross_;  // per mic (0 unused): N_m0 on the window's scale
  std::vector<std::vector<double>> noise_power_;   // per mic, per bin: N_m
  std::vector<std::vector<double>> window_power_;  // per mic, per bin: P_m, then the SNR
  std::vector<std::vector<float>> bin_weights_;    // per mic (0 unused), per bin
  std::vector<double> prefix_;                     // running sums for the smoothing
  std::vector<const float*> pointers_;
  std::vector<TdoaEstimate> tdoas_;
};

}  // namespace skyear
