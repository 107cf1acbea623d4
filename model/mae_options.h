// Options of the masked autoencoder (configs/model/{tiny,small,ref}.yaml): encoder and
// decoder sizes, masking ratio, and the deterministic scoring used by calibration and the
// runtime.
#pragma once

#include <string>

namespace skyear {

struct MaeOptions {
  int embed_dim = 192;
  int depth = 4;
  int num_heads = 3;
  int decoder_embed_dim = 128;
  // A per-token bottleneck between encoder and decoder (0: none, the paper's MAE): each encoded
  // token is projected to latent_dim numbers before the decoder embeds it. The decoder then sees
  // only what a low-rank code of background-trained tokens can carry, so a sound the training
  // noise never had (a cry in the visible patches) cannot be passed on to the masked ones, as
  // the dense-AE baseline's 8-number bottleneck cannot pass it.
  int latent_dim = 0;
  // Temporal reach of attention (0: every patch attends to every patch, the paper's MAE): k > 0
  // lets a patch attend only to patches at most k time columns away and not to the cls token
  // (which attends only to itself), in the encoder and the decoder. A model with the whole clip
  // as context predicts the louder half of a clip whose background steps up at the quieter
  // half's level (docs/results: "Why a change lifts the MAE's score"); a shorter reach bounds
  // how far such a step is felt. -1: a patch attends only within its own time column (a reach of
  // 0 columns each side: 80 ms, near the dense-AE baseline's 5-frame context of 50 ms).
  int attention_time_window = 0;
  bool LocalAttention() const { return attention_time_window != 0; }
  // Columns each side a patch attends to per block when LocalAttention().
  int AttentionReachColumns() const { return attention_time_window > 0 ? attention_time_window : 0; }
  // Own-column attention is block-diagonal: without autograd (scoring) the blocks attend within
  // each column's patches instead of over the clip under a bias that zeroes all but a column;
  // training keeps the biased form (model/mae.cpp, BlockAttention).
  bool OwnColumnAttention() const { return attention_time_window == -1; }
  int decoder_depth = 2;
  int decoder_num_heads = 4;
  double mlp_ratio = 4.0;
  double mask_ratio = 0.1;      // rho: fraction of patches hidden from the encoder
  // MAE's norm_pix_loss. true: the decoder predicts each patch normalised by its own mean and
  // variance (the paper's D_re target), so a patch's level is never predicted and a sound that
  // mostly raises a band's level changes little; false: it predicts the globally normalised
  // log-Mel pixels themselves, level included.
  bool norm_pix_loss = true;
  double top_k_percent = 10.0;  // D_re = mean of the top K% per-patch errors
  std::string score_mode = "complementary";  // complementary | fixed
  // Where per-patch errors are measured: normalized (against the per-patch-normalised
  // target, the paper's D_re) or input (the same error scaled back by the target patch's
  // variance, i.e. in globally normalised log-Mel units, so flat unpredictable noise
  // counts less than mispredicted structure). Calibration picks by measured AUC. With
  // norm_pix_loss false the error is measured in input units and `normalized` divides it by
  // the target patch's variance.
  std::string score_space = "normalized";
  // How a window's error map becomes its score (every patch must be scored: complementary
  // masks, or rho = 0):
  //   raw: D_re, the mean of the top-K% errors (the paper);
  //   zscore: each patch's log error standardised against its own position's distribution on
  //     victim-free audio, then the top-K% mean, so patches that always reconstruct badly
  //     (rotor tones) stop filling the top K;
  //   mahalanobis: the log error vector's Mahalanobis distance to its victim-free mean under
  //     the victim-free covariance (shrunk, Ledoit-Wolf), divided by N;
  //   band-zscore, band-mahalanobis: the same of the band profile, the error map averaged over
  //     time to one value per frequency row of patches, so a victim's sustained sound adds up
  //     over the window instead of competing patch by patch;
  //   mel-zscore, mel-mahalanobis: the same of the mel profile, each mel bin's squared pixel
  //     error averaged over the window's frames (F values, as the dense AE's per-band error
  //     vector), so a harmonic that fills a few mel bins is not diluted by the other bins of
  //     its patch.
  // The statistics are fitted by calibration (calibrate/error_statistics.h) and travel with
  // calib.json and the exported model.
  std::string score_norm = "raw";
  int64_t score_seed = 0;       // the fixed permutation behind deterministic score masks
  // Which patches a score pass hides together (training masks are always random):
  //   random: a random permutation cut into passes of `masked` patches (the paper's masks);
  //   time: whole time columns, in a random order of columns, so a masked stretch must be
  //     predicted from the sound before and after it and not from its own other bands;
  //   frequency: whole frequency rows likewise, predicted from the other bands only.
  // A pass takes the next `masked` patches of that order, so rho = k / time_patches (time) or
  // k / freq_patches (frequency) hides exactly k whole columns or rows per pass.
  std::string score_mask_shape = "random";

  template <class V>
  void Visit(V& v) {
    v("embed_dim", embed_dim);
    v("depth", depth);
    v("num_heads", num_heads);
    v("decoder_embed_dim", decoder_embed_dim);
    v("latent_dim", latent_dim);
    v("attention_time_window", attention_time_window);
    v("decoder_depth", decoder_depth);
    v("decoder_num_heads", decoder_num_heads);
    v("mlp_ratio", mlp_ratio);
    v("mask_ratio", mask_ratio);
    v("norm_pix_loss", norm_pix_loss);
    v("top_k_percent", top_k_percent);
    v("score_mode", score_mode);
    v("score_space", score_space);
    v("score_norm", score_norm);
    v("score_seed", score_seed);
    v("score_mask_shape", score_mask_shape);
  }
  void Validate() const;
};

// Sizes derived from the options and the patch grid, computed here only.
struct MaeSizes {
  int num_patches = 0;  // N
  int patch_dim = 0;    // P*P
  int len_keep = 0;     // visible patches: floor(N * (1 - rho)), at least 1
  int mlp_hidden = 0;
  int decoder_mlp_hidden = 0;
  int score_passes = 0;  // complementary: ceil(N / masked); fixed: 1; rho = 0: 1
  int top_k = 0;         // max(1, round(N * K / 100)); fixed mode: at most the masked count
  int band_top_k = 0;    // max(1, round(freq_patches * K / 100)): the band norms' top K
  int mel_bins = 0;      // F = freq_patches * P: the mel norms' profile length
  int mel_top_k = 0;     // max(1, round(F * K / 100)): the mel norms' top K
  int score_dims = 0;    // length of the vector the score statistics describe: N, freq_patches (band norms)
                         // or F (mel norms)
};

// freq_patches: rows of the patch grid (num_patches must be a multiple).
MaeSizes ComputeMaeSizes(const MaeOptions& options, int num_patches, int patch_dim, int freq_patches);

}  // namespace skyear
