// MAE option validation and derived sizes (see mae_options.h).
#include "model/mae_options.h"

#include <cmath>

#include "core/error.h"
#include "core/options.h"

namespace skyear {

void MaeOptions::Validate() const {
  if (embed_dim < 4 || embed_dim % 4 != 0)
    throw ConfigError("model.embed_dim: expected a multiple of 4 (2-D sin-cos embedding), got " + std::to_string(embed_dim));
  if (decoder_embed_dim < 4 || decoder_embed_dim % 4 != 0)
    throw ConfigError("model.decoder_embed_dim: expected a multiple of 4, got " + std::to_string(decoder_embed_dim));
  if (latent_dim < 0 || latent_dim > embed_dim)
    throw ConfigError("model.latent_dim: expected 0 (no bottleneck) .. embed_dim " + std::to_string(embed_dim) + ", got " +
                      std::to_string(latent_dim));
  if (attention_time_window < -1)
    throw ConfigError("model.attention_time_window: expected 0 (the whole clip), a number of time columns >= 1, or -1 "
                      "(its own column only), got " +
                      std::to_string(attention_time_window));
  if (num_heads < 1 || embed_dim % num_heads != 0)
    throw ConfigError("model.num_heads: " + std::to_string(num_heads) + " must divide embed_dim " + std::to_string(embed_dim));
  if (decoder_num_heads < 1 || decoder_embed_dim % decoder_num_heads != 0)
    throw ConfigError("model.decoder_num_heads: " + std::to_string(decoder_num_heads) + " must divide decoder_embed_dim " +
                      std::to_string(decoder_embed_dim));
  if (depth < 1) throw ConfigError("model.depth: expected >= 1");
  if (decoder_depth < 1) throw ConfigError("model.decoder_depth: expected >= 1");
  RequirePositive(mlp_ratio, "model.mlp_ratio");
  if (!(mask_ratio >= 0.0 && mask_ratio < 1.0))
    throw ConfigError("model.mask_ratio: expected 0 <= rho < 1, got " + std::to_string(mask_ratio));
  if (!(top_k_percent > 0 && top_k_percent <= 100))
    throw ConfigError("model.top_k_percent: expected 0 < K <= 100, got " + std::to_string(top_k_percent));
  RequireOneOf(score_mode, {"complementary", "fixed"}, "model.score_mode");
  RequireOneOf(score_space, {"normalized", "input"}, "model.score_space");
  RequireOneOf(score_mask_shape, {"random", "time", "frequency"}, "model.score_mask_shape");
  RequireOneOf(score_norm, {"raw", "zscore", "mahalanobis", "band-zscore", "band-mahalanobis", "mel-zscore", "mel-mahalanobis"},
               "model.score_norm");
}

MaeSizes ComputeMaeSizes(const MaeOptions& o, int num_patches, int patch_dim, int freq_patches) {
  o.Validate();
  if (freq_patches < 1 || num_patches % freq_patches != 0)
    throw ConfigError("patch grid: " + std::to_string(num_patches) + " patches do not fill " + std::to_string(freq_patches) +
                      " frequency rows");
  MaeSizes s;
  s.num_patches = num_patches;
  s.patch_dim = patch_dim;
  s.len_keep = std::max(1, static_cast<int>(std::floor(num_patches * (1.0 - o.mask_ratio) + 1e-9)));
  s.mlp_hidden = static_cast<int>(o.embed_dim * o.mlp_ratio);
  s.decoder_mlp_hidden = static_cast<int>(o.decoder_embed_dim * o.mlp_ratio);
  const int masked = num_patches - s.len_keep;
  s.score_passes = masked == 0 || o.score_mode == "fixed" ? 1 : (num_patches + masked - 1) / masked;
  s.top_k = std::max(1, static_cast<int>(std::lround(num_patches * o.top_k_percent / 100.0)));
  // A fixed mask scores only its masked patches, so at most that many can rank.
  if (o.score_mode == "fixed" && masked > 0) s.top_k = std::min(s.top_k, masked);
  s.band_top_k = std::max(1, static_cast<int>(std::lround(freq_patches * o.top_k_percent / 100.0)));
  const int patch = static_cast<int>(std::lround(std::sqrt(static_cast<double>(patch_dim))));
  s.mel_bins = freq_patches * patch;
  s.mel_top_k = std::max(1, static_cast<int>(std::lround(s.mel_bins * o.top_k_percent / 100.0)));
  s.score_dims = o.score_norm.rfind("band-", 0) == 0  ? freq_patches
                 : o.score_norm.rfind("mel-", 0) == 0 ? s.mel_bins
                                                      : num_patches;
  if (o.score_norm != "raw" && o.score_mode == "fixed" && masked > 0)
    throw ConfigError("model.score_norm " + o.score_norm +
                      ": needs every patch scored (score_mode complementary, or mask_ratio 0), not a fixed mask");
  return s;
}

}  // namespace skyear
