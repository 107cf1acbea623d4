// Level calibration in dB SPL through a microphone sensitivity reference, and the distance
// attenuation laws of the test-audio protocol.
//
// Convention: a digital RMS of 1.0 (0 dBFS RMS) corresponds to `full_scale_db_spl` dB SPL,
// a property of the microphone (the array config). A typical digital MEMS microphone
// (-26 dBFS at 94 dB SPL) has full_scale_db_spl = 120.
#pragma once

#include <cstddef>
#include <string>

namespace skyear {

// How the level of a recording is measured: RMS over its active part, i.e. the frames whose
// energy is within `active_range_db` of the loudest frame, so that pauses do not lower it.
struct ActiveLevelOptions {
  double frame_seconds = 0.05;
  double active_range_db = 30.0;

  template <class V>
  void Visit(V& v) {
    v("frame_seconds", frame_seconds);
    v("active_range_db", active_range_db);
  }
  void Validate() const;
};

// Plain RMS in dBFS (20 log10 rms); -inf dB is returned as -300 for silence.
double RmsDbfs(const float* samples, size_t n);

// Active-part RMS in dBFS (see ActiveLevelOptions).
double ActiveLevelDbfs(const float* samples, size_t n, int sample_rate, const ActiveLevelOptions& options);

inline double DbfsToDbSpl(double dbfs, double full_scale_db_spl) { return dbfs + full_scale_db_spl; }

// Linear gain that moves a signal measured at `current_dbfs` to `target_db_spl`.
double GainToLevel(double current_dbfs, double target_db_spl, double full_scale_db_spl);

// Distance attenuation of the victim's waveform.
//   intensity: waveform x d^-(alpha/2)  (the default: alpha is the intensity exponent, and the
//              paper's alpha = 2 is "free space", where intensity falls as 1/d^2; DESIGN.md)
//   amplitude: waveform x d^-alpha      (the paper's protocol read literally; a stress setting:
//              -14 dB SNR at 15 m in the forest, where no detector works)
// d is in metres relative to `reference_distance_m` (the distance at which the source level
// is defined, 1 m); distances below the reference are not amplified.
struct PropagationOptions {
  std::string law = "intensity";
  double alpha = 2.0;
  double reference_distance_m = 1.0;

  template <class V>
  void Visit(V& v) {
    v("law", law);
    v("alpha", alpha);
    v("reference_distance_m", reference_distance_m);
  }
  void Validate() const;
  std::string Describe() const;  // e.g. "intensity law, waveform x d^-1 (alpha 2)"
};

double PropagationGain(const PropagationOptions& options, double distance_m);

}  // namespace skyear
