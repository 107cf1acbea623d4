// Options of the log-Mel frontend and the patch grid, composed like Kaldi's
// FbankOptions{frame_opts, mel_opts}. Every derived size (clip samples, frames, patches)
// is computed here and nowhere else.
#pragma once

#include <cstdint>
#include <string>

namespace skyear {

// Short-time Fourier transform, as torch.stft with a periodic Hann window.
struct StftOptions {
  int sample_rate = 16000;  // the model rate; input is resampled to it
  int n_fft = 512;
  int win_length = 400;  // 25 ms; the window is centred in the n_fft frame, as torch.stft does
  int hop_length = 160;  // 10 ms
  bool center = true;    // pad n_fft/2 on both sides
  std::string pad_mode = "reflect";  // reflect | constant

  template <class V>
  void Visit(V& v) {
    v("sample_rate", sample_rate);
    v("n_fft", n_fft);
    v("win_length", win_length);
    v("hop_length", hop_length);
    v("center", center);
    v("pad_mode", pad_mode);
  }
  void Validate() const;
  int num_bins() const { return n_fft / 2 + 1; }
};

// Mel filterbank, as torchaudio.functional.melscale_fbanks.
struct MelOptions {
  int n_mels = 64;
  double f_min = 0.0;
  double f_max = 0.0;  // 0 means sample_rate / 2
  std::string mel_scale = "htk";  // htk | slaney
  std::string norm = "none";      // none | slaney (area normalisation)
  double power = 2.0;             // 2: power spectrum, 1: magnitude

  template <class V>
  void Visit(V& v) {
    v("n_mels", n_mels);
    v("f_min", f_min);
    v("f_max", f_max);
    v("mel_scale", mel_scale);
    v("norm", norm);
    v("power", power);
  }
  void Validate(int sample_rate) const;
  double ResolvedFMax(int sample_rate) const { return f_max > 0 ? f_max : sample_rate / 2.0; }
};

struct FrontendOptions {
  StftOptions stft;
  MelOptions mel;
  double amin = 1e-10;  // floor before the logarithm, as torchaudio's AmplitudeToDB
  int n_frames = 96;    // frames per clip (T); 96 x 10 ms = 0.96 s, VGGish-style

  template <class V>
  void Visit(V& v) {
    v("stft", stft);
    v("mel", mel);
    v("amin", amin);
    v("n_frames", n_frames);
  }
  void Validate() const;

  // Samples of one clip: n_frames hops. With centring, its first n_frames STFT frames are
  // the clip's features (the STFT of exactly this many samples has one frame more).
  int64_t ClipSamples() const { return static_cast<int64_t>(n_frames) * stft.hop_length; }
  double ClipSeconds() const { return static_cast<double>(ClipSamples()) / stft.sample_rate; }
  // STFT frames of a waveform of `samples` samples (torch.stft's count); 0 if too short.
  int64_t NumFrames(int64_t samples) const;
};

// P x P patches over the F x T log-Mel image.
struct PatchOptions {
  int size = 8;

  template <class V>
  void Visit(V& v) {
    v("size", size);
  }
  void Validate() const;
};

// Patch counts derived from the frontend and the patch size. Patch n covers mel rows
// [fi*P, fi*P+P) and frames [ti*P, ti*P+P), n = fi * time_patches + ti; pixels inside a patch
// are row-major (mel, then frame), as facebookresearch/mae's patchify on an F x T image.
struct PatchGrid {
  int patch = 0;          // P
  int freq_patches = 0;   // F / P
  int time_patches = 0;   // T / P
  int num_patches() const { return freq_patches * time_patches; }
  int patch_dim() const { return patch * patch; }

  // Throws ConfigError naming both numbers when P does not divide F or T.
  static PatchGrid From(const FrontendOptions& frontend, const PatchOptions& patch);
};

}  // namespace skyear
