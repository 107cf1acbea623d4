// Synthetic foreground sounds for denoising training targets. The Sentinel's MAE learns to
// predict the drone's background under its masks; trained on background alone it also
// re-creates a cry from the cry's visible neighbours (docs/results: the MAE's victim windows
// reconstruct well). Adding a generic non-drone sound to the encoder's input while the loss
// keeps the clean background as target teaches it to predict the background *beneath*
// anything else, so a victim stays in the error map. The sounds are synthesised from a few
// generic shapes (harmonic tones with glides and vibrato, optionally through vowel-like formant
// resonances; band-limited noise bursts; sine chirps); no recording of the victim corpus is
// used. A clip may get several, each at its own SNR. Deterministic per (seed, index).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace skyear {

struct ForegroundOptions {
  double probability = 0.0;      // share of training (and validation) clips given a foreground; 0: off
  double snr_min_db = -10.0;     // foreground RMS over its span against the clip's background RMS
  double snr_max_db = 10.0;
  double min_seconds = 0.1;      // event duration, uniform; events may run past the clip's edges
  double max_seconds = 1.0;
  double f0_min_hz = 100.0;      // harmonic tones: fundamental, log-uniform
  double f0_max_hz = 1000.0;
  double band_min_hz = 150.0;    // noise bursts and chirps: centre / end frequencies, log-uniform
  double band_max_hz = 6000.0;
  int max_events = 1;            // a clip given a foreground gets 1..max_events sounds (uniform), each
                                 // with its own kind, span and SNR
  double formant_probability = 0.0;  // share of harmonic tones shaped by three formant resonances that
                                     // glide between two random vowels, as a voice's spectrum is
  int64_t seed = 0;              // mixed with the training seed

  template <class V>
  void Visit(V& v) {
    v("probability", probability);
    v("snr_min_db", snr_min_db);
    v("snr_max_db", snr_max_db);
    v("min_seconds", min_seconds);
    v("max_seconds", max_seconds);
    v("f0_min_hz", f0_min_hz);
    v("f0_max_hz", f0_max_hz);
    v("band_min_hz", band_min_hz);
    v("band_max_hz", band_max_hz);
    v("max_events", max_events);
    v("formant_probability", formant_probability);
    v("seed", seed);
  }
  // sample_rate: the frequencies must stay below its Nyquist frequency. where: the options'
  // place in the config, for the messages.
  void Validate(int sample_rate, const std::string& where = "train.foreground") const;
  bool enabled() const { return probability > 0; }
};

// One sound AddTo put into a clip (for tests and logs).
struct ForegroundEvent {
  enum class Kind { kHarmonic, kNoiseBurst, kChirp };
  Kind kind = Kind::kHarmonic;
  bool formants = false;       // a harmonic tone through formant resonances
  int64_t begin = 0, end = 0;  // the event's samples inside the clip, [begin, end)
  double snr_db = 0;           // the asked SNR
};
std::string ForegroundKindName(ForegroundEvent::Kind kind);

class SyntheticForeground {
 public:
  SyntheticForeground(const ForegroundOptions& options, int sample_rate, uint64_t training_seed);

  // Adds clip `index`'s foreground (if its draw gives one) to `clip` in place, each sound
  // scaled so that its RMS over [begin, end) is snr_db above the RMS of the clip as given.
  // Returns the sounds added: none for a clip without a foreground, or a silent clip.
  std::vector<ForegroundEvent> AddTo(uint64_t index, std::vector<float>& clip) const;
  // Clip `index`'s sounds and their sum, each at its SNR against a clip of unit RMS, for tests.
  std::vector<ForegroundEvent> Draw(uint64_t index, int64_t clip_samples, std::vector<float>& wave) const;

  const ForegroundOptions& options() const { return options_; }

 private:
  ForegroundOptions options_;
  int sample_rate_;
  uint64_t seed_;
};

}  // namespace skyear
