// Tests for calibrate/scoring_cost: the `small` preset's complementary scoring at rho 0.1
// counted by hand (1.69 GFLOP per window, 10 passes), and how the count moves with the
// score masks' ratio and mode.
#include "calibrate/scoring_cost.h"

#include <gtest/gtest.h>

namespace skyear {
namespace {

MaeOptions Small(double rho, const std::string& mode = "complementary") {
  MaeOptions o;
  o.embed_dim = 128;
  o.depth = 3;
  o.num_heads = 4;
  o.decoder_embed_dim = 96;
  o.decoder_depth = 2;
  o.decoder_num_heads = 4;
  o.mlp_ratio = 4;
  o.mask_ratio = rho;
  o.score_mode = mode;
  return o;
}

double Gflop(const MaeOptions& o) { return ScoreGflopPerWindow(o, ComputeMaeSizes(o, 96, 64, 8)); }

TEST(ScoringCostTest, SmallPresetAtRhoPointOneIsCountedByHand) {
  // Per pass: embedding 2*96*64*128 = 1.57 M; 3 encoder blocks on 87 tokens of 128 (qkv 8.55 M,
  // attention 3.88 M, projection 2.85 M, MLP 22.8 M) = 114.3 M; decoder embedding 2.14 M;
  // 2 decoder blocks on 97 tokens of 96 (5.36 + 3.61 + 1.79 + 14.30 M) = 50.1 M; head 1.19 M.
  const double per_pass = (1.5729 + 114.30 + 2.1381 + 50.13 + 1.1919) * 1e-3;
  EXPECT_NEAR(Gflop(Small(0.1)), 10 * per_pass, 0.005);
}

TEST(ScoringCostTest, FewerPassesAndFewerVisiblePatchesCostLess) {
  const double rho01 = Gflop(Small(0.1)), rho05 = Gflop(Small(0.5)), rho075 = Gflop(Small(0.75));
  EXPECT_LT(rho05, rho01 / 6);  // 2 passes of 49 encoder tokens against 10 of 87
  EXPECT_LT(rho075, rho01 / 4);
  EXPECT_NEAR(Gflop(Small(0.1, "fixed")), rho01 / 10, 1e-9);  // one pass of the ten
  MaeOptions latent = Small(0.1);
  latent.latent_dim = 8;
  EXPECT_LT(Gflop(latent), rho01);  // the decoder embeds 8 numbers per token instead of 128
}

}  // namespace
}  // namespace skyear
