// Validation and derived sizes of the frontend options (see frontend_options.h).
#include "frontend/frontend_options.h"

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void StftOptions::Validate() const {
  RequirePositive(sample_rate, "frontend.stft.sample_rate");
  if (n_fft < 2 || n_fft % 2 != 0)
    throw ConfigError("frontend.stft.n_fft: expected an even number >= 2, got " + std::to_string(n_fft));
  if (win_length < 1 || win_length > n_fft)
    throw ConfigError("frontend.stft.win_length: expected 1..n_fft (" + std::to_string(n_fft) + "), got " +
                      std::to_string(win_length));
  RequirePositive(hop_length, "frontend.stft.hop_length");
  RequireOneOf(pad_mode, {"reflect", "constant"}, "frontend.stft.pad_mode");
}

void MelOptions::Validate(int sample_rate) const {
  if (n_mels < 1) throw ConfigError("frontend.mel.n_mels: expected >= 1, got " + std::to_string(n_mels));
  const double fmax = ResolvedFMax(sample_rate);
  if (f_min < 0 || f_min >= fmax)
    throw ConfigError("frontend.mel.f_min: expected 0 <= f_min < f_max (" + std::to_string(fmax) + " Hz), got " +
                      std::to_string(f_min));
  if (fmax > sample_rate / 2.0 + 1e-9)
    throw ConfigError("frontend.mel.f_max: expected <= sample_rate/2 (" + std::to_string(sample_rate / 2.0) +
                      " Hz), got " + std::to_string(fmax));
  RequireOneOf(mel_scale, {"htk", "slaney"}, "frontend.mel.mel_scale");
  RequireOneOf(norm, {"none", "slaney"}, "frontend.mel.norm");
  if (power != 1.0 && power != 2.0)
    throw ConfigError("frontend.mel.power: expected 1 (magnitude) or 2 (power), got " + std::to_string(power));
}

void FrontendOptions::Validate() const {
  stft.Validate();
  mel.Validate(stft.sample_rate);
  RequirePositive(amin, "frontend.amin");
  if (n_frames < 1) throw ConfigError("frontend.n_frames: expected >= 1, got " + std::to_string(n_frames));
  if (stft.center && stft.pad_mode == "reflect" && ClipSamples() <= stft.n_fft / 2)
    throw ConfigError("frontend.n_frames: a clip of " + std::to_string(ClipSamples()) +
                      " samples is too short for reflect padding of n_fft/2 = " + std::to_string(stft.n_fft / 2));
}

int64_t FrontendOptions::NumFrames(int64_t samples) const {
  const int64_t padded = stft.center ? samples + 2 * (stft.n_fft / 2) : samples;
  if (padded < stft.n_fft) return 0;
  return 1 + (padded - stft.n_fft) / stft.hop_length;
}

void PatchOptions::Validate() const {
  if (size < 1) throw ConfigError("patch.size: expected >= 1, got " + std::to_string(size));
}

PatchGrid PatchGrid::From(const FrontendOptions& frontend, const PatchOptions& patch) {
  patch.Validate();
  const int p = patch.size;
  if (frontend.mel.n_mels % p != 0 || frontend.n_frames % p != 0) {
    throw ConfigError("patch.size: P = " + std::to_string(p) + " must divide both frontend.mel.n_mels (F = " +
                      std::to_string(frontend.mel.n_mels) + ") and frontend.n_frames (T = " +
                      std::to_string(frontend.n_frames) + ")");
  }
  PatchGrid g;
  g.patch = p;
  g.freq_patches = frontend.mel.n_mels / p;
  g.time_patches = frontend.n_frames / p;
  return g;
}

}  // namespace skyear
