// The score passes' operation count (see scoring_cost.h).
#include "calibrate/scoring_cost.h"

namespace skyear {

namespace {

// One pre-norm Transformer block on `tokens` tokens of width `dim` with an MLP of `hidden`:
// qkv, the attention scores and their product with V, the output projection, the MLP.
double BlockFlops(double tokens, double dim, double hidden) {
  return 2 * tokens * dim * 3 * dim + 2 * 2 * tokens * tokens * dim + 2 * tokens * dim * dim + 2 * 2 * tokens * dim * hidden;
}

}  // namespace

double ScoreGflopPerWindow(const MaeOptions& o, const MaeSizes& s) {
  const double N = s.num_patches, L = s.len_keep, PP = s.patch_dim, D = o.embed_dim, Dd = o.decoder_embed_dim;
  double flops = 2 * N * PP * D;  // patch embedding runs on every patch before the visible ones are gathered
  for (int i = 0; i < o.depth; ++i) flops += BlockFlops(1 + L, D, s.mlp_hidden);
  double width = D;
  if (o.latent_dim > 0) {
    flops += 2 * (1 + L) * D * o.latent_dim;
    width = o.latent_dim;
  }
  flops += 2 * (1 + L) * width * Dd;  // decoder embedding
  for (int i = 0; i < o.decoder_depth; ++i) flops += BlockFlops(1 + N, Dd, s.decoder_mlp_hidden);
  flops += 2 * (1 + N) * Dd * PP;  // prediction head
  return flops * s.score_passes / 1e9;
}

}  // namespace skyear
