// The smallest MAE options the model, detector and export tests build directly (no preset
// file): one block each side, so a test model runs in milliseconds.
#pragma once

#include "model/mae_options.h"

namespace skyear::test {

inline MaeOptions TinyMaeOptions(double rho) {
  MaeOptions o;
  o.embed_dim = 32;
  o.depth = 1;
  o.num_heads = 2;
  o.decoder_embed_dim = 16;
  o.decoder_depth = 1;
  o.decoder_num_heads = 2;
  o.mask_ratio = rho;
  return o;
}

}  // namespace skyear::test
