// Parity of the C++ MAE with an independent eager PyTorch reference
// (tests/model/mae_reference.py, Debian's python3-torch): the C++ model is built at a small
// config with a fixed seed and perturbed weights, its state dict, the input and the masking
// noise go to the reference through torch::pickle_save / torch.load, and the reference's
// results come back through torch.save / torch::pickle_load. Loss, gradients, mask,
// reconstruction, per-patch errors, both error maps and both D_re scores must agree within
// 1e-5, also with attention restricted in time (the reference masks whole-clip attention; the
// model runs own-column attention block-diagonally). A second test faults the reference
// (attention scale, positional embedding, norm-pix target, the attention's time window) and
// expects the comparison to fail, so it is known to be able to.
#include "model/mae.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <iterator>
#include <locale>
#include <sstream>

#include "tests/test_util.h"

namespace skyear {
namespace {

constexpr double kTolerance = 1e-5;

struct Case {
  const char* name;
  int patch, freq_patches, time_patches;
  double mask_ratio;
  const char* score_mode;
  double top_k_percent;
  int batch;
  bool norm_pix_loss = true;
  int attention_time_window = 0;
};

// Non-square grids both ways, rho from 0 (plain autoencoder) to 0.75, both score modes, and a
// complementary set whose last pass wraps around (patches masked twice are averaged).
const Case kCases[] = {
    {"grid8x12_rho0.25_complementary", 8, 8, 12, 0.25, "complementary", 10.0, 2},
    {"grid8x12_rho0_autoencoder", 8, 8, 12, 0.0, "complementary", 10.0, 2},
    {"grid8x12_rho0.1_complementary", 8, 8, 12, 0.1, "complementary", 10.0, 1},
    {"grid5x3_rho0.75_wraparound", 4, 5, 3, 0.75, "complementary", 20.0, 3},
    {"grid4x6_rho0.5_fixed", 4, 4, 6, 0.5, "fixed", 25.0, 2},
    {"grid8x12_rho0.75_pixel_targets", 8, 8, 12, 0.75, "complementary", 10.0, 2, false},
    // Attention restricted in time: the own column with every patch (block-diagonal attention over
    // the columns in the encoder and the decoder), with masking (a biased encoder), and +-1 column.
    {"grid8x12_rho0_own_column", 8, 8, 12, 0.0, "complementary", 10.0, 2, false, -1},
    {"grid8x12_rho0.25_own_column", 8, 8, 12, 0.25, "complementary", 10.0, 2, true, -1},
    {"grid5x3_rho0.5_window1", 4, 5, 3, 0.5, "complementary", 20.0, 2, true, 1},
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

MaeOptions Small(const Case& c) {
  MaeOptions o;
  o.embed_dim = 32;
  o.depth = 2;
  o.num_heads = 4;
  o.decoder_embed_dim = 24;
  o.decoder_depth = 2;
  o.decoder_num_heads = 2;
  o.mlp_ratio = 2.0;
  o.mask_ratio = c.mask_ratio;
  o.top_k_percent = c.top_k_percent;
  o.score_mode = c.score_mode;
  o.score_seed = 3;
  o.norm_pix_loss = c.norm_pix_loss;
  o.attention_time_window = c.attention_time_window;
  return o;
}

void WriteBytes(const std::filesystem::path& path, const std::vector<char>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(f.good()) << path;
}

c10::impl::GenericDict ReadPickle(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return torch::pickle_load(bytes).toGenericDict();
}

torch::Tensor Get(const c10::impl::GenericDict& d, const std::string& key) { return d.at(key).toTensor(); }

double MaxAbs(const torch::Tensor& a, const torch::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  if (a.sizes() != b.sizes()) return 1e30;
  return (a.to(torch::kDouble) - b.to(torch::kDouble)).abs().max().item<double>();
}

struct Parity {
  double loss = 0, pred = 0, errors = 0, map_normalized = 0, map_input = 0, score_normalized = 0, score_input = 0;
  double grad_rel = 0;  // max over parameters of max |diff| / max(1, max |reference grad|)
  bool mask_equal = false, top_k_equal = false;
  double pos_embed = 0, decoder_pos_embed = 0;  // diagnostics: the two models' own embeddings

  bool Agrees() const {
    return mask_equal && top_k_equal && loss <= kTolerance && pred <= kTolerance && errors <= kTolerance &&
           map_normalized <= kTolerance && map_input <= kTolerance && score_normalized <= kTolerance &&
           score_input <= kTolerance && grad_rel <= kTolerance;
  }
  std::string Describe() const {
    std::ostringstream s;
    s << "max |diff|: loss " << loss << ", pred " << pred << ", errors " << errors << ", map(normalized) "
      << map_normalized << ", map(input) " << map_input << ", D_re(normalized) " << score_normalized << ", D_re(input) "
      << score_input << "; grads (rel) " << grad_rel << "; mask " << (mask_equal ? "equal" : "DIFFERS") << ", top-k "
      << (top_k_equal ? "equal" : "DIFFERS") << "; pos_embed " << pos_embed << ", decoder_pos_embed "
      << decoder_pos_embed;
    return s.str();
  }
};

// Builds the C++ model for `c`, runs the reference (with `fault` injected when not empty) and
// measures every difference.
Parity RunParity(const Case& c, const std::string& python, const std::string& fault = "") {
  const PatchGrid grid{c.patch, c.freq_patches, c.time_patches};
  const double norm_mean = -30.0, norm_std = 6.0;
  Mae mae(Small(c), grid, norm_mean, norm_std, /*init_seed=*/11);
  // Perturb every parameter away from its initial value (unit norms, zero biases) so that each
  // one matters to the outputs.
  torch::manual_seed(2024);
  {
    torch::NoGradGuard g;
    for (const auto& p : mae.module().named_parameters(true)) p.value.add_(torch::randn(p.value.sizes()) * 0.1);
  }
  const int64_t F = c.patch * c.freq_patches, T = c.patch * c.time_patches, N = grid.num_patches();
  const auto imgs = torch::randn({c.batch, F, T}) * 6.0 - 30.0 + torch::linspace(-8.0, 8.0, T);  // some structure
  const auto noise = torch::rand({c.batch, N});

  test::TempDir dir;
  c10::Dict<std::string, at::Tensor> state;
  for (const auto& p : mae.module().named_parameters(true)) state.insert(p.name, p.value.detach().clone());
  for (const auto& b : mae.module().named_buffers(true)) state.insert(b.name, b.value.detach().clone());
  WriteBytes(dir / "state.pt", torch::pickle_save(state));
  c10::Dict<std::string, at::Tensor> inputs;
  inputs.insert("imgs", imgs);
  inputs.insert("noise", noise);
  WriteBytes(dir / "inputs.pt", torch::pickle_save(inputs));
  {
    const MaeOptions o = Small(c);
    std::ofstream cfg(dir / "config.json");
    cfg.imbue(std::locale::classic());
    cfg << std::setprecision(17) << "{\"patch\": " << c.patch << ", \"freq_patches\": " << c.freq_patches
        << ", \"time_patches\": " << c.time_patches << ", \"embed_dim\": " << o.embed_dim << ", \"depth\": " << o.depth
        << ", \"num_heads\": " << o.num_heads << ", \"decoder_embed_dim\": " << o.decoder_embed_dim
        << ", \"decoder_depth\": " << o.decoder_depth << ", \"decoder_num_heads\": " << o.decoder_num_heads
        << ", \"mlp_ratio\": " << o.mlp_ratio << ", \"mask_ratio\": " << o.mask_ratio
        << ", \"top_k_percent\": " << o.top_k_percent << ", \"score_mode\": \"" << o.score_mode
        << "\", \"norm_mean\": " << norm_mean << ", \"norm_std\": " << norm_std << ", \"norm_pix_loss\": "
        << (o.norm_pix_loss ? "true" : "false") << ", \"attention_time_window\": " << o.attention_time_window
        << ", \"fault\": \"" << fault << "\"}\n";
  }
  std::ostringstream cmd;
  cmd << python << " " << (test::SourceDir() / "tests" / "model" / "mae_reference.py") << " " << (dir / "config.json")
      << " " << (dir / "state.pt") << " " << (dir / "inputs.pt") << " " << (dir / "out.pt");
  const auto result = test::RunCommand(cmd.str());
  Parity d;
  if (result.exit_code != 0) {
    ADD_FAILURE() << cmd.str() << "\n" << result.output;
    d.loss = 1e30;
    return d;
  }
  const auto ref = ReadPickle(dir / "out.pt");

  // The C++ side: loss and gradients, run (errors, mask, pred), both maps and both scores.
  const auto loss = mae.Loss(imgs, noise);
  loss.backward();
  auto run = mae.module().get_method("run")({imgs, noise}).toTuple()->elements();
  torch::NoGradGuard g;
  auto maps = mae.module().get_method("space_maps")({imgs}).toTuple()->elements();
  const auto scores = mae.SpaceScores(imgs);

  d.loss = MaxAbs(loss.detach(), Get(ref, "loss"));
  d.errors = MaxAbs(run[0].toTensor().detach(), Get(ref, "errors"));
  d.mask_equal = torch::equal(run[1].toTensor(), Get(ref, "mask"));
  d.pred = MaxAbs(run[2].toTensor().detach(), Get(ref, "pred"));
  d.map_normalized = MaxAbs(maps[0].toTensor(), Get(ref, "map_normalized"));
  d.map_input = MaxAbs(maps[1].toTensor(), Get(ref, "map_input"));
  d.score_normalized = MaxAbs(scores.first, Get(ref, "score_normalized"));
  d.score_input = MaxAbs(scores.second, Get(ref, "score_input"));
  d.top_k_equal = Get(ref, "top_k").item<int64_t>() == mae.sizes().top_k;
  d.pos_embed = Get(ref, "pos_embed_diff").item<double>();
  d.decoder_pos_embed = Get(ref, "decoder_pos_embed_diff").item<double>();
  const auto grads = ref.at("grads").toGenericDict();
  EXPECT_EQ(grads.size(), mae.module().named_parameters(true).size());
  for (const auto& p : mae.module().named_parameters(true)) {
    const auto r = Get(grads, p.name);
    d.grad_rel = std::max(d.grad_rel, MaxAbs(p.value.grad(), r) / std::max(1.0, r.abs().max().item<double>()));
  }
  // The public entry points agree with the methods compared above.
  EXPECT_TRUE(torch::equal(mae.Score(imgs), mae.options().score_space == "input" ? scores.second : scores.first));
  return d;
}

class MaeReferenceTest : public ::testing::TestWithParam<Case> {};

TEST_P(MaeReferenceTest, AgreesWithTheEagerPyTorchReference) {
  const std::string python = test::PythonWith({"torch", "numpy"});
  if (python.empty()) GTEST_SKIP() << "python3-torch not installed";
  const Parity d = RunParity(GetParam(), python);
  std::cout << "[parity] " << GetParam().name << ": " << d.Describe() << std::endl;
  RecordProperty("parity", d.Describe());
  EXPECT_TRUE(d.Agrees()) << GetParam().name << ": " << d.Describe();
  // Both sides compute the fixed positional embeddings themselves; they should agree to float
  // rounding (a diagnostic: a wrong embedding already shows in pred).
  EXPECT_LE(d.pos_embed, 1e-6);
  EXPECT_LE(d.decoder_pos_embed, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Configs, MaeReferenceTest, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string name = info.param.name;
                           std::replace(name.begin(), name.end(), '.', '_');
                           return name;
                         });

// The comparison must be able to fail: a reference with one thing changed does not agree.
TEST(MaeReferenceFaultTest, AFaultedReferenceDisagrees) {
  const std::string python = test::PythonWith({"torch", "numpy"});
  if (python.empty()) GTEST_SKIP() << "python3-torch not installed";
  for (const char* fault : {"attention_scale", "pos_embed", "norm_pix"}) {
    const Parity d = RunParity(kCases[0], python, fault);
    std::cout << "[fault " << fault << "] " << d.Describe() << std::endl;
    EXPECT_FALSE(d.Agrees()) << fault << ": " << d.Describe();
  }
  // A reference that ignores the own-column restriction disagrees with the own-column model.
  const Case& own_column = kCases[6];
  ASSERT_EQ(own_column.attention_time_window, -1);
  const Parity d = RunParity(own_column, python, "attention_time_window");
  std::cout << "[fault attention_time_window] " << d.Describe() << std::endl;
  EXPECT_FALSE(d.Agrees()) << "attention_time_window: " << d.Describe();
}

}  // namespace
}  // namespace skyear
