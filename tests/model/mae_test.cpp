// Tests for model/mae: shapes in pipeline order, masking, the loss on a constructed image,
// deterministic scoring, gradients, the generated script (devices, attention scale), the
// shipped presets, and a TorchScript save/load round trip. Numerical parity with an
// independent PyTorch MAE is in mae_reference_test.cpp.
#include "model/mae.h"

#include <gtest/gtest.h>

#include <torch/csrc/jit/ir/constants.h>
#include <torch/csrc/jit/ir/ir.h>

#include <cmath>
#include <functional>
#include <locale>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include "core/error.h"
#include "core/options.h"
#include "frontend/patchify.h"
#include "tests/model/tiny_mae_options.h"
#include "tests/test_util.h"

namespace skyear {
namespace {

MaeOptions Tiny(double rho) { return test::TinyMaeOptions(rho); }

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

TEST(MaeTest, MaskedNoiseOrderDecidesVisibility) {
  Mae mae(Tiny(0.5), kGrid, -30.0, 6.0, 2);
  const auto x = Images(2);
  const auto noise = torch::rand({2, 96});
  auto out = mae.module().get_method("run")({x, noise}).toTuple()->elements();
  const auto mask = out[1].toTensor();
  // The 48 largest noise values are masked.
  const auto order = torch::argsort(noise, /*dim=*/1, /*descending=*/false);
  for (int b = 0; b < 2; ++b)
    for (int i = 0; i < 96; ++i) EXPECT_EQ(mask[b][order[b][i]].template item<float>(), i < 48 ? 0.0f : 1.0f);
}

// A constructed image whose per-patch errors are known by hand: with the prediction head
// zeroed (pred = 0), a constant patch has error 0 (its normalised target is 0) and a patch of
// alternating +-1 (after the input normalisation) has error mean(t^2) = (63/64) v / (v + 1e-6)
// with v = 64/63 its unbiased variance. Patches 30..47 and 60..95 alternate, the rest are
// constant; noise n / 96 keeps patches 0..47 visible and masks 48..95. The loss is the mean
// error of the masked patches: 36 of 48 alternate -> 0.75 e (all patches: 54/96 e; visible
// patches: 18/48 e; masked sum over N: 36/96 e). With rho = 0 it is the mean of all 96.
TEST(MaeTest, LossIsTheMeanErrorOfTheMaskedPatchesOfAConstructedImage) {
  const double v = 64.0 / 63.0, e = (63.0 / 64.0) * v / (v + 1e-6);
  auto img = torch::full({1, 64, 96}, -27.0f);  // normalised: 0.5 everywhere
  for (int n = 0; n < 96; ++n) {
    if (!((n >= 30 && n < 48) || n >= 60)) continue;
    const int fi = n / 12, ti = n % 12;
    for (int r = 0; r < 8; ++r)
      for (int c = 0; c < 8; ++c) img[0][fi * 8 + r][ti * 8 + c] = (r * 8 + c) % 2 == 0 ? -24.0f : -36.0f;
  }
  const auto noise = torch::arange(96, torch::kFloat).div(96.0).unsqueeze(0);
  for (const double rho : {0.5, 0.0}) {
    Mae mae(Tiny(rho), kGrid, -30.0, 6.0, 9);
    {
      torch::NoGradGuard g;
      mae.module().attr("decoder_pred_weight").toTensor().zero_();
      mae.module().attr("decoder_pred_bias").toTensor().zero_();
    }
    const double expected = rho > 0 ? 36.0 / 48.0 * e : 54.0 / 96.0 * e;
    EXPECT_NEAR(mae.Loss(img, noise).item<float>(), expected, 1e-6) << "rho " << rho;
  }
}

// The denoising loss: the encoder sees the input, the masked patches are compared with the
// target. With the target equal to the input it is the plain loss; a target that differs
// from the input on visible patches only changes nothing; one that differs on masked patches
// does, and the input decides the prediction (the same target with another input differs).
TEST(MaeTest, DenoisingLossComparesTheMaskedPatchesWithTheTarget) {
  Mae mae(Tiny(0.5), kGrid, -30.0, 6.0, 4);
  const auto x = Images(2, 1);
  const auto noise = torch::arange(96, torch::kFloat).div(96.0).unsqueeze(0).expand({2, 96}).contiguous();
  const float plain = mae.Loss(x, noise).item<float>();
  EXPECT_EQ(mae.Loss(x, x, noise).item<float>(), plain);
  // Patches 0..47 are visible: frequency rows 0..3 (patch n = fi * 12 + ti), pixel rows 0..31.
  auto visible_changed = x.clone();
  visible_changed.narrow(1, 0, 32).add_(5.0);
  EXPECT_NEAR(mae.Loss(x, visible_changed, noise).item<float>(), plain, 1e-6);
  auto masked_changed = x.clone();
  masked_changed.narrow(1, 32, 32).add_(Images(2, 3).narrow(1, 32, 32) + 30.0);  // not affine: norm-pix targets see it
  EXPECT_GT(std::abs(mae.Loss(x, masked_changed, noise).item<float>() - plain), 1e-3);
  EXPECT_GT(std::abs(mae.Loss(Images(2, 2), x, noise).item<float>() - plain), 1e-4);
}

// The mel profile: with the prediction head zeroed (pred = 0) each pixel's error is its
// squared target, so a mel bin's profile value is the mean over frames of its squared
// normalised pixels (input space, pixel targets), whatever the complementary masks.
TEST(MaeTest, MelProfileIsEachMelBinsPixelErrorAveragedOverFrames) {
  MaeOptions o = Tiny(0.5);
  o.norm_pix_loss = false;
  o.score_mode = "complementary";
  Mae mae(o, kGrid, -30.0, 6.0, 5);
  {
    torch::NoGradGuard g;
    mae.module().attr("decoder_pred_weight").toTensor().zero_();
    mae.module().attr("decoder_pred_bias").toTensor().zero_();
  }
  const auto x = Images(2, 4);
  const auto [normalized, input] = mae.MelMaps(x);
  ASSERT_EQ(input.sizes(), (std::vector<int64_t>{2, 64}));
  const auto expected = ((x + 30.0) / 6.0).pow(2).mean(2);
  EXPECT_TRUE(torch::allclose(input, expected, 1e-5, 1e-5)) << (input - expected).abs().max();
  // Normalised space: each squared pixel divided by its patch's target variance (+1e-6).
  auto& m = mae.module();
  const auto p = m.get_method("patchify")({(x + 30.0) / 6.0}).toTensor();
  const auto per_pixel = p.pow(2) / (p.var(-1, true, true) + 1e-6);
  const auto expected_normalized = m.get_method("unpatchify")({per_pixel}).toTensor().mean(2);
  EXPECT_TRUE(torch::allclose(normalized, expected_normalized, 1e-4, 1e-5)) << (normalized - expected_normalized).abs().max();
  EXPECT_EQ(mae.sizes().mel_bins, 64);
}

TEST(MaeTest, MapsAndMelsFromOnePassSetEqualTheSeparateMethodsExactly) {
  for (bool norm_pix : {false, true}) {
    MaeOptions o = Tiny(0.25);
    o.norm_pix_loss = norm_pix;
    o.score_mode = "complementary";
    Mae mae(o, kGrid, -30.0, 6.0, 7);
    const auto x = Images(3, 9);
    const Mae::AllMaps all = mae.MapsAndMels(x);
    const auto maps = mae.SpaceMaps(x), mels = mae.MelMaps(x);
    EXPECT_TRUE(torch::equal(all.patch.first, maps.first)) << norm_pix;
    EXPECT_TRUE(torch::equal(all.patch.second, maps.second)) << norm_pix;
    EXPECT_TRUE(torch::equal(all.mel.first, mels.first)) << norm_pix;
    EXPECT_TRUE(torch::equal(all.mel.second, mels.second)) << norm_pix;
    // A patch's error is the mean of its pixels' errors, so the two views agree on the total.
    EXPECT_NEAR(all.patch.second.mean().item<double>(), all.mel.second.mean().item<double>(),
                1e-4 * all.mel.second.mean().item<double>());
  }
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

TEST(MaeTest, WithoutNormPixLossTheErrorIsAgainstTheGloballyNormalisedPixels) {
  // pred = 0 again: each error is the mean square of the globally normalised pixels, so a
  // patch's level counts; the score spaces swap roles (input = that error, normalized = it
  // divided by the target patch's variance).
  MaeOptions o = Tiny(0.25);
  o.norm_pix_loss = false;
  Mae mae(o, kGrid, -30.0, 6.0, 3);
  {
    torch::NoGradGuard g;
    mae.module().attr("decoder_pred_weight").toTensor().zero_();
    mae.module().attr("decoder_pred_bias").toTensor().zero_();
  }
  const auto x = Images(2);
  const auto target = mae.module().get_method("patchify")({(x + 30.0) / 6.0}).toTensor();
  auto out = mae.module().get_method("run")({x, torch::rand({2, 96})}).toTuple()->elements();
  EXPECT_TRUE(torch::allclose(out[0].toTensor(), (target * target).mean(-1), 1e-5, 1e-6));
  const auto maps = mae.SpaceMaps(x);
  EXPECT_TRUE(torch::allclose(maps.second, (target * target).mean(-1), 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(maps.first, maps.second / (target.var(-1, true) + 1e-6), 1e-5, 1e-6));
  // A level shift of one patch changes its error here, and not at all with norm_pix_loss.
  MaeOptions normed = Tiny(0.25);
  Mae pix_mae(normed, kGrid, -30.0, 6.0, 3);
  auto shifted = x.clone();
  shifted.index({0, torch::indexing::Slice(0, 8), torch::indexing::Slice(0, 8)}) += 12.0;
  EXPECT_GT((mae.SpaceMaps(shifted).second - maps.second).abs().max().item<float>(), 1.0f);
  EXPECT_NEAR((pix_mae.ErrorMap(shifted) - pix_mae.ErrorMap(x))[0][0].item<float>(), 0.0f, 1e-4);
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
  const MaeSizes s = ComputeMaeSizes(o, 96, 64, 8);
  const auto noise = ScoreNoise(o, s, kGrid);
  ASSERT_EQ(noise.size(0), s.score_passes);
  std::set<int64_t> covered;
  for (int j = 0; j < s.score_passes; ++j) {
    const auto masked = torch::argsort(noise[j], 0, false).slice(0, s.len_keep);
    for (int i = 0; i < masked.size(0); ++i) covered.insert(masked[i].item<int64_t>());
  }
  EXPECT_EQ(covered.size(), 96u);
}

// The masked patches of each score pass, as (row, column) sets.
std::vector<std::set<std::pair<int, int>>> PassCells(const MaeOptions& o) {
  const MaeSizes s = ComputeMaeSizes(o, kGrid.num_patches(), kGrid.patch_dim(), kGrid.freq_patches);
  const auto noise = ScoreNoise(o, s, kGrid);
  std::vector<std::set<std::pair<int, int>>> out;
  for (int j = 0; j < s.score_passes; ++j) {
    const auto masked = torch::argsort(noise[j], 0, false).slice(0, s.len_keep);
    std::set<std::pair<int, int>> cells;
    for (int i = 0; i < masked.size(0); ++i) {
      const int n = static_cast<int>(masked[i].item<int64_t>());
      cells.insert({n / kGrid.time_patches, n % kGrid.time_patches});
    }
    out.push_back(cells);
  }
  return out;
}

TEST(MaeTest, ShapedScoreMasksHideWholeColumnsOrRows) {
  // 8 x 12 grid. rho 2/12 with time shape: 6 passes, each two whole time columns.
  MaeOptions o = Tiny(2.0 / 12);
  o.score_mask_shape = "time";
  std::set<int> columns;
  const auto time_passes = PassCells(o);
  ASSERT_EQ(time_passes.size(), 6u);
  for (const auto& cells : time_passes) {
    ASSERT_EQ(cells.size(), 16u);
    std::set<int> cols;
    for (auto [row, col] : cells) cols.insert(col);
    EXPECT_EQ(cols.size(), 2u);  // 16 cells in 2 columns: both whole
    columns.insert(cols.begin(), cols.end());
  }
  EXPECT_EQ(columns.size(), 12u);
  // rho 1/8 with frequency shape: 8 passes, each one whole row.
  o = Tiny(1.0 / 8);
  o.score_mask_shape = "frequency";
  const auto row_passes = PassCells(o);
  ASSERT_EQ(row_passes.size(), 8u);
  std::set<int> rows;
  for (const auto& cells : row_passes) {
    ASSERT_EQ(cells.size(), 12u);
    std::set<int> r;
    for (auto [row, col] : cells) r.insert(row);
    EXPECT_EQ(r.size(), 1u);
    rows.insert(*r.begin());
  }
  EXPECT_EQ(rows.size(), 8u);
  // random keeps the permutation the masks always had: not column-aligned.
  o = Tiny(2.0 / 12);
  bool any_split = false;
  for (const auto& cells : PassCells(o)) {
    std::set<int> cols;
    for (auto [row, col] : cells) cols.insert(col);
    any_split |= cols.size() > 2;
  }
  EXPECT_TRUE(any_split);
  o.score_mask_shape = "diagonal";
  EXPECT_THROW(o.Validate(), ConfigError);
}

TEST(MaeTest, RhoZeroIsAPlainAutoencoderScoringEveryPatch) {
  Mae mae(Tiny(0.0), kGrid, -30.0, 6.0, 5);
  EXPECT_EQ(mae.sizes().len_keep, 96);
  EXPECT_EQ(mae.sizes().score_passes, 1);
  const auto x = Images(2);
  // Nothing is masked, so the noise only permutes the tokens, which the encoder and decoder
  // do not see (positions are added before the shuffle): the loss does not depend on it.
  EXPECT_NEAR(mae.Loss(x, torch::rand({2, 96})).item<float>(), mae.Loss(x, torch::rand({2, 96})).item<float>(), 1e-5);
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

// model.latent_dim: every encoded token through a rank-k linear map before the decoder.
TEST(MaeTest, ALatentBottleneckProjectsEveryTokenToLatentDimNumbers) {
  MaeOptions o = Tiny(0.25);
  o.latent_dim = 4;
  Mae mae(o, kGrid, -30.0, 6.0, 6);
  std::map<std::string, std::vector<int64_t>> shapes;
  for (const auto& p : mae.module().named_parameters(true)) shapes[p.name] = p.value.sizes().vec();
  EXPECT_EQ(shapes.at("latent_weight"), (std::vector<int64_t>{4, o.embed_dim}));
  EXPECT_EQ(shapes.at("decoder_embed_weight"), (std::vector<int64_t>{o.decoder_embed_dim, 4}));
  // Without it the decoder embeds the encoder's tokens directly, as the paper's MAE.
  Mae plain(Tiny(0.25), kGrid, -30.0, 6.0, 6);
  for (const auto& p : plain.module().named_parameters(true)) EXPECT_NE(p.name, "latent_weight");
  mae.Loss(Images(2), torch::rand({2, 96})).backward();
  for (const auto& p : mae.module().named_parameters(true)) ASSERT_TRUE(p.value.grad().defined()) << p.name;
  // The decoder's input really is rank 4: its embedding of any token batch spans 4 dimensions.
  const torch::Tensor map =
      torch::mm(mae.module().attr("decoder_embed_weight").toTensor(), mae.module().attr("latent_weight").toTensor());
  EXPECT_EQ(torch::linalg_matrix_rank(map.detach()).item<int64_t>(), 4);
  o.latent_dim = o.embed_dim + 1;
  test::ExpectThrowNaming<ConfigError>([&] { o.Validate(); }, {"model.latent_dim", "embed_dim 32"});
}

// model.attention_time_window: with a reach of k columns per block, a patch's reconstruction
// depends only on the input within k x (blocks) time columns (-1: its own column); without it,
// on the whole clip.
TEST(MaeTest, AttentionTimeWindowBoundsHowFarAChangeOfTheInputIsFelt) {
  const torch::Tensor x = Images(2, 3);
  torch::Tensor changed = x.clone();
  changed.slice(2, 0, 8) += 12.0;  // time column 0 (frames 0-7) 12 dB louder
  auto column_change = [&](const MaeOptions& o) {
    Mae mae(o, kGrid, -30.0, 6.0, 9);
    torch::NoGradGuard no_grad;
    const torch::Tensor d = (mae.ErrorMap(changed) - mae.ErrorMap(x)).abs();  // [B, N], n = fi * 12 + ti
    return std::get<0>(d.reshape({2, kGrid.freq_patches, kGrid.time_patches}).amax(0).max(0));  // [time columns]
  };
  MaeOptions local = Tiny(0.0);
  local.attention_time_window = 1;  // one encoder and one decoder block: a reach of 2 columns
  const torch::Tensor near = column_change(local);
  for (int t = 0; t < 3; ++t) EXPECT_GT(near[t].item<double>(), 1e-3) << "column " << t;
  for (int t = 3; t < kGrid.time_patches; ++t) EXPECT_LE(near[t].item<double>(), 1e-5) << "column " << t;
  const torch::Tensor whole = column_change(Tiny(0.0));
  EXPECT_GT(whole[kGrid.time_patches - 1].item<double>(), 1e-3);  // the paper's MAE: the last column too
  // Masked training and scoring keep the bound (the kept tokens' own columns set the bias).
  MaeOptions masked = local;
  masked.mask_ratio = 0.25;
  Mae mae(masked, kGrid, -30.0, 6.0, 9);
  mae.Loss(Images(2), torch::rand({2, 96})).backward();
  for (const auto& p : mae.module().parameters(true)) ASSERT_TRUE(p.grad().defined());
  // -1: the own column only, through every block: the change stays in column 0.
  MaeOptions own = Tiny(0.0);
  own.attention_time_window = -1;
  own.Validate();
  const torch::Tensor inside = column_change(own);
  EXPECT_GT(inside[0].item<double>(), 1e-3);
  for (int t = 1; t < kGrid.time_patches; ++t) EXPECT_LE(inside[t].item<double>(), 1e-5) << "column " << t;
  // Masked, the encoder's attention is biased to the kept patches' columns: the same bound.
  own.mask_ratio = 0.25;
  const torch::Tensor inside_masked = column_change(own);
  EXPECT_GT(inside_masked[0].item<double>(), 1e-3);
  for (int t = 1; t < kGrid.time_patches; ++t) EXPECT_LE(inside_masked[t].item<double>(), 1e-5) << "column " << t;
  // Without autograd (scoring) own-column attention runs within each column, with autograd
  // (training) as whole-clip attention under the column bias: the same map within float rounding.
  own.mask_ratio = 0.0;
  Mae mae_own(own, kGrid, -30.0, 6.0, 9);
  ASSERT_TRUE(torch::GradMode::is_enabled());
  const torch::Tensor biased = mae_own.module().get_method("error_map")({x}).toTensor();
  EXPECT_LE((biased.detach() - mae_own.ErrorMap(x)).abs().max().item<double>(), 1e-5);
  local.attention_time_window = -2;
  test::ExpectThrowNaming<ConfigError>([&] { local.Validate(); }, "model.attention_time_window");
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

// Every tensor the TorchScript methods create follows the input's device: a factory
// (zeros, ones, full, ...) without a device makes a CPU tensor, which breaks on CUDA.
TEST(MaeTest, TensorsCreatedInTheScriptFollowTheInputDevice) {
  for (const auto& [rho, window] : {std::pair<double, int>{0.25, 0}, {0.0, 0}, {0.25, 1}, {0.25, -1}, {0.0, -1}}) {
    MaeOptions o = Tiny(rho);
    o.attention_time_window = window;  // restricted attention builds its bias from positions
    Mae mae(o, kGrid, -30.0, 6.0, 1);
    const std::set<std::string> factories = {"aten::zeros", "aten::ones",   "aten::full",  "aten::empty", "aten::rand",
                                             "aten::randn", "aten::arange", "aten::tensor", "aten::eye"};
    int found = 0;
    std::function<void(torch::jit::Block*, const std::string&)> visit = [&](torch::jit::Block* block,
                                                                             const std::string& where) {
      for (torch::jit::Node* node : block->nodes()) {
        for (torch::jit::Block* sub : node->blocks()) visit(sub, where);
        if (!factories.count(node->kind().toQualString())) continue;
        ++found;
        const auto* schema = node->maybeSchema();
        ASSERT_NE(schema, nullptr) << where;
        const auto index = schema->argumentIndexWithName("device");
        ASSERT_TRUE(index.has_value()) << where << ": " << *schema;
        const auto device = torch::jit::toIValue(node->input(*index));
        EXPECT_FALSE(device && device->isNone()) << where << ": " << node->kind().toQualString() << " has no device";
      }
    };
    for (const auto& m : mae.module().modules())
      for (const auto& method : m.get_methods()) visit(method.graph()->block(), method.name());
    if (rho > 0) {
      EXPECT_GE(found, 2) << "the mask is built from zeros and ones";
    }
  }
}

// The attention scale in the script is exactly 1 / sqrt(head_dim), whatever the global C++
// locale (here one with ',' as the decimal point that groups every digit).
TEST(MaeTest, AttentionScaleIsExactInAnyLocale) {
  struct Odd : std::numpunct<char> {
    char do_decimal_point() const override { return ','; }
    char do_thousands_sep() const override { return '.'; }
    std::string do_grouping() const override { return "\1"; }
  };
  const std::locale previous = std::locale::global(std::locale(std::locale::classic(), new Odd));
  struct Restore {
    std::locale l;
    ~Restore() { std::locale::global(l); }
  } restore{previous};
  MaeOptions o = Tiny(0.25);
  o.num_heads = 4;  // head_dim 8: 1 / sqrt(8) has no short decimal form
  Mae mae(o, kGrid, -30.0, 6.0, 1);
  for (const auto& [name, head_dim] : {std::pair<const char*, int>{"enc0", 8}, {"dec0", 8}}) {
    const auto block = mae.module().attr(name).toModule();
    int scales = 0;
    for (torch::jit::Node* node : block.get_method("forward").graph()->nodes()) {
      if (node->kind() != c10::Symbol::fromQualString("aten::mul")) continue;
      const auto value = torch::jit::toIValue(node->input(1));
      if (!value || !value->isDouble()) continue;
      ++scales;
      EXPECT_EQ(value->toDouble(), 1.0 / std::sqrt(static_cast<double>(head_dim))) << name;
    }
    EXPECT_EQ(scales, 1) << name;
  }
}

// The presets users pick with --model: each loads, validates and scores finite numbers, the
// sizes grow tiny < small < ref, and small (the default Sentinel) trains without a mask and
// attends only within its own time column.
TEST(MaeTest, ShippedPresetsLoadAndScore) {
  std::map<std::string, MaeOptions> presets;
  std::map<std::string, int64_t> parameters;
  for (const std::string name : {"tiny", "small", "ref"}) {
    const MaeOptions o = LoadOptionsFile<MaeOptions>(std::string(SKYEAR_SOURCE_DIR) + "/configs/model/" + name + ".yaml");
    EXPECT_NO_THROW(o.Validate()) << name;
    Mae mae(o, kGrid, -30.0, 6.0, 1);
    int64_t count = 0;
    for (const auto& p : mae.module().parameters(true)) count += p.numel();
    parameters[name] = count;
    const torch::Tensor scores = mae.Score(Images(2));
    ASSERT_EQ(scores.sizes(), (std::vector<int64_t>{2})) << name;
    EXPECT_TRUE(torch::isfinite(scores).all().item<bool>()) << name;
    presets[name] = o;
  }
  EXPECT_EQ(presets["small"].mask_ratio, 0.0);
  EXPECT_EQ(presets["tiny"].mask_ratio, 0.1);
  EXPECT_EQ(presets["ref"].mask_ratio, 0.1);
  EXPECT_FALSE(presets["small"].norm_pix_loss);
  EXPECT_EQ(presets["small"].attention_time_window, -1);
  EXPECT_EQ(presets["tiny"].attention_time_window, 0);
  EXPECT_EQ(presets["ref"].attention_time_window, 0);
  EXPECT_LT(parameters["tiny"], parameters["small"]);
  EXPECT_LT(parameters["small"], parameters["ref"]);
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
