// Tests for model/mae: shapes in pipeline order, masking, loss definition, deterministic
// scoring, gradients, and a TorchScript save/load round trip.
#include "model/mae.h"

#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "core/error.h"
#include "frontend/patchify.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

MaeOptions Tiny(double rho) {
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

const PatchGrid kGrid = PatchGrid::From(FrontendOptions{}, PatchOptions{});  // 8 x 12 patches of 8 x 8

torch::Tensor Images(int64_t b, uint64_t seed = 0) {
  torch::manual_seed(seed);
  return torch::randn({b, 64, 96}) * 6.0 - 30.0;
}

TEST(MaeTest, ShapesAndDerivedSizes) {
  Mae mae(Tiny(0.25), kGrid, -30.0, 6.0, 1);
  EXPECT_EQ(mae.sizes().num_patches, 96);
  EXPECT_EQ(mae.sizes().len_keep, 72);
  EXPECT_EQ(mae.sizes().score_passes, 4);  // 24 masked per pass
  EXPECT_EQ(mae.sizes().top_k, 10);        // round(96 * 10%)
  const auto x = Images(3);
  const auto noise = torch::rand({3, 96});
  auto out = mae.module().get_method("run")({x, noise}).toTuple()->elements();
  EXPECT_EQ(out[0].toTensor().sizes(), (std::vector<int64_t>{3, 96}));
  EXPECT_EQ(out[2].toTensor().sizes(), (std::vector<int64_t>{3, 96, 64}));
  const auto mask = out[1].toTensor();
  EXPECT_TRUE(torch::equal(mask.sum(1), torch::full({3}, 24.0f)));
  EXPECT_EQ(mae.ErrorMap(x).sizes(), (std::vector<int64_t>{3, 96}));
  EXPECT_EQ(mae.Score(x).sizes(), (std::vector<int64_t>{3}));
  EXPECT_EQ(mae.Loss(x, noise).dim(), 0);
}

TEST(MaeTest, PatchifyMatchesTheFrontendLayout) {
  Mae mae(Tiny(0.1), kGrid, 0.0, 1.0, 1);
  const auto x = Images(1);
  const auto p = mae.module().get_method("patchify")({x}).toTensor().contiguous();
  const auto ref = Patchify(kGrid, x.contiguous().data_ptr<float>());
  EXPECT_TRUE(torch::equal(p.reshape({-1}), torch::from_blob(const_cast<float*>(ref.data()), {96 * 64})));
  EXPECT_TRUE(torch::equal(mae.module().get_method("unpatchify")({p}).toTensor(), x));
}

TEST(MaeTest, MaskedNoiseOrderDecidesVisibilityAndLossIsMaskedMean) {
  Mae mae(Tiny(0.5), kGrid, -30.0, 6.0, 2);
  const auto x = Images(2);
  const auto noise = torch::rand({2, 96});
  auto out = mae.module().get_method("run")({x, noise}).toTuple()->elements();
  const auto errors = out[0].toTensor(), mask = out[1].toTensor();
  // The 48 largest noise values are masked.
  const auto order = torch::argsort(noise, /*dim=*/1, /*descending=*/false);
  for (int b = 0; b < 2; ++b)
    for (int i = 0; i < 96; ++i) EXPECT_EQ(mask[b][order[b][i]].template item<float>(), i < 48 ? 0.0f : 1.0f);
  const auto expected = (errors * mask).sum() / mask.sum();
  EXPECT_NEAR(mae.Loss(x, noise).item<float>(), expected.item<float>(), 1e-6);
}

TEST(MaeTest, PerPatchErrorIsAgainstTheNormalisedTarget) {
  // Zeroing the prediction head makes pred = 0, so each error is the mean square of the
  // per-patch-normalised target: (P^2 - 1) / P^2 with the unbiased variance.
  Mae mae(Tiny(0.25), kGrid, -30.0, 6.0, 3);
  {
    torch::NoGradGuard g;
    mae.module().attr("decoder_pred_weight").toTensor().zero_();
    mae.module().attr("decoder_pred_bias").toTensor().zero_();
  }
  auto out = mae.module().get_method("run")({Images(1), torch::rand({1, 96})}).toTuple()->elements();
  const auto errors = out[0].toTensor();
  EXPECT_NEAR(errors.min().item<float>(), 63.0 / 64, 1e-3);
  EXPECT_NEAR(errors.max().item<float>(), 63.0 / 64, 1e-3);
}

TEST(MaeTest, ScoringIsDeterministicAndIndependentOfTheBatch) {
  for (const char* mode : {"complementary", "fixed"}) {
    MaeOptions o = Tiny(0.25);
    o.score_mode = mode;
    Mae mae(o, kGrid, -30.0, 6.0, 4);
    const auto x = Images(4);
    const auto a = mae.Score(x), b = mae.Score(x);
    EXPECT_TRUE(torch::equal(a, b)) << mode;
    EXPECT_NEAR(mae.Score(x.slice(0, 2, 3)).item<float>(), a[2].item<float>(), 1e-5) << mode;
    const auto map = mae.ErrorMap(x.slice(0, 0, 1));
    if (std::string(mode) == "complementary") {
      EXPECT_GE(map.min().item<float>(), 0.0f) << "every patch is masked in some pass";
    } else {
      EXPECT_EQ((map < 0).sum().item<int64_t>(), 72) << "visible patches carry no error";
    }
  }
}

TEST(MaeTest, InputScoreSpaceScalesErrorsByTargetVariance) {
  MaeOptions o = Tiny(0.25);
  Mae normalized(o, kGrid, -30.0, 6.0, 8);
  o.score_space = "input";
  Mae input(o, kGrid, -30.0, 6.0, 8);
  const auto x = Images(3);
  // Same weights (same seed): the input-space map is the normalised one times (var + 1e-6).
  const auto target = normalized.module().get_method("patchify")({(x + 30.0) / 6.0}).toTensor();
  const auto expected = normalized.ErrorMap(x) * (target.var(-1, true) + 1e-6);
  EXPECT_TRUE(torch::allclose(input.ErrorMap(x), expected, 1e-5, 1e-7));
  // Both spaces from one call equal each model's forward.
  const auto both = normalized.SpaceScores(x);
  EXPECT_TRUE(torch::allclose(both.first, normalized.Score(x), 0, 0));
  EXPECT_TRUE(torch::allclose(both.second, input.Score(x), 1e-6, 0));
  o.score_space = "raw";
  EXPECT_THROW(o.Validate(), ConfigError);
}

TEST(MaeTest, ComplementaryMasksCoverEveryPatch) {
  MaeOptions o = Tiny(0.3);
  const MaeSizes s = ComputeMaeSizes(o, 96, 64);
  const auto noise = ScoreNoise(o, s);
  ASSERT_EQ(noise.size(0), s.score_passes);
  std::set<int64_t> covered;
  for (int j = 0; j < s.score_passes; ++j) {
    const auto masked = torch::argsort(noise[j], 0, false).slice(0, s.len_keep);
    for (int i = 0; i < masked.size(0); ++i) covered.insert(masked[i].item<int64_t>());
  }
  EXPECT_EQ(covered.size(), 96u);
}

TEST(MaeTest, RhoZeroIsAPlainAutoencoderScoringEveryPatch) {
  Mae mae(Tiny(0.0), kGrid, -30.0, 6.0, 5);
  EXPECT_EQ(mae.sizes().len_keep, 96);
  EXPECT_EQ(mae.sizes().score_passes, 1);
  const auto x = Images(2);
  auto out = mae.module().get_method("run")({x, torch::rand({2, 96})}).toTuple()->elements();
  EXPECT_NEAR(mae.Loss(x, torch::rand({2, 96})).item<float>(), out[0].toTensor().mean().item<float>(), 1e-6);
  EXPECT_GE(mae.ErrorMap(x).min().item<float>(), 0.0f);
}

TEST(MaeTest, GradientsReachEveryParameter) {
  Mae mae(Tiny(0.25), kGrid, -30.0, 6.0, 6);
  mae.Loss(Images(2), torch::rand({2, 96})).backward();
  for (const auto& p : mae.module().named_parameters(true)) {
    ASSERT_TRUE(p.value.grad().defined()) << p.name;
    EXPECT_GT(p.value.grad().abs().sum().item<float>(), 0.0f) << p.name;
  }
  EXPECT_EQ(mae.DecayParameters().size() + mae.NoDecayParameters().size(), mae.module().parameters(true).size());
}

TEST(MaeTest, InitialisationIsSeededAndSaveLoadRoundTrips) {
  Mae a(Tiny(0.25), kGrid, -30.0, 6.0, 7), b(Tiny(0.25), kGrid, -30.0, 6.0, 7), c(Tiny(0.25), kGrid, -30.0, 6.0, 8);
  const auto x = Images(2);
  EXPECT_TRUE(torch::equal(a.Score(x), b.Score(x)));
  EXPECT_FALSE(torch::equal(a.Score(x), c.Score(x)));
  std::stringstream buf;
  a.module().save(buf);
  auto loaded = torch::jit::load(buf);
  EXPECT_TRUE(torch::equal(loaded.forward({x}).toTensor(), a.Score(x)));
  c.LoadStateFrom(loaded);
  EXPECT_TRUE(torch::equal(c.Score(x), a.Score(x)));
}

TEST(MaeTest, BadOptionsAreConfigErrors) {
  MaeOptions o = Tiny(1.0);
  EXPECT_THROW(o.Validate(), ConfigError);
  o = Tiny(0.1);
  o.num_heads = 3;  // does not divide 32
  try {
    o.Validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("model.num_heads: 3 must divide embed_dim 32"), std::string::npos);
  }
}

}  // namespace
}  // namespace skyear
