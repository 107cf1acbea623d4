// The MAE as a TorchScript module built from C++ (see mae.h). Source is generated in
// pipeline order: patchify, embed, encode (visible patches + cls), decode (mask tokens,
// unshuffle), per-patch errors against per-patch-normalised targets, loss and scores.
#include "model/mae.h"

#include <ATen/core/Generator.h>
#include <ATen/CPUGeneratorImpl.h>

#include <cmath>
#include <iomanip>
#include <locale>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"

namespace skyear {

namespace {

// A stream for TorchScript source: numbers are printed the same whatever the global C++
// locale (no digit grouping, '.' as the decimal point).
std::ostringstream SourceStream() {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  return s;
}

// A double as a TorchScript float literal that parses back to the same value: 17 significant
// digits, independent of the C and C++ locales (std::to_string would give 6 decimals in the
// C locale's format).
std::string ScriptFloat(double v) {
  std::ostringstream s = SourceStream();
  s << std::setprecision(17) << v;
  std::string text = s.str();
  if (text.find_first_of(".eE") == std::string::npos) text += ".0";  // keep it a float literal
  return text;
}

// How a block's attention is restricted (MaeOptions::attention_time_window).
enum class BlockAttention {
  kWholeClip,  // every token attends to every token
  kBiased,     // logits get an additive bias [B or 1, 1, L, L]: 0 where a token may attend, -1e9 where not
  kOwnColumn,  // kBiased at a reach of 0 columns over the cls token and every patch in patch order; without
               // autograd (scoring, validation) the attention runs within each column instead, the same
               // numbers without the 12x as many logits that the bias zeroes. Training keeps the biased
               // form: its big batched products are faster for training batches than 8 x 8 columns.
};

bool TakesBias(BlockAttention a) { return a != BlockAttention::kWholeClip; }

// One pre-norm Transformer block: x + attn(norm1(x)); x + mlp(norm2(x)).
std::string BlockSource(int dim, int heads, BlockAttention attention, const PatchGrid& g) {
  std::ostringstream s = SourceStream();
  const int head_dim = dim / heads;
  const std::string scale = ScriptFloat(1.0 / std::sqrt(head_dim));
  const std::string whole_clip = std::string("torch.softmax(torch.matmul(qkv[0], qkv[1].transpose(-2, -1)) * ") + scale +
                                 (TakesBias(attention) ? " + bias" : "") + ", -1)";
  s << (TakesBias(attention) ? "def forward(self, x: Tensor, bias: Tensor) -> Tensor:\n"
                             : "def forward(self, x: Tensor) -> Tensor:\n")
    << "    B = x.size(0)\n"
    << "    L = x.size(1)\n"
    << "    h = torch.layer_norm(x, [" << dim << "], self.norm1_weight, self.norm1_bias, 1e-06, False)\n";
  if (attention == BlockAttention::kOwnColumn) {
    const int Fp = g.freq_patches, Tp = g.time_patches;
    s << "    qkv = torch.linear(h, self.qkv_weight, self.qkv_bias)\n"
      << "    if torch.is_grad_enabled():\n"
      << "        qkv = qkv.reshape(B, L, 3, " << heads << ", " << head_dim << ").permute(2, 0, 3, 1, 4)\n"
      << "        h = torch.matmul(" << whole_clip << ", qkv[2]).transpose(1, 2).reshape(B, L, " << dim << ")\n"
      << "    else:\n"
      // Patches [B, Fp, Tp, 3, heads, head_dim]; logits [B, Fp (query), Fp (key), Tp, heads] of each column.
      << "        p = qkv[:, 1:, :].reshape(B, " << Fp << ", " << Tp << ", 3, " << heads << ", " << head_dim << ")\n"
      << "        attn = torch.softmax((p[:, :, :, 0].unsqueeze(2) * p[:, :, :, 1].unsqueeze(1)).sum(-1) * " << scale
      << ", 2)\n"
      << "        h = (attn.unsqueeze(-1) * p[:, :, :, 2].unsqueeze(1)).sum(2).reshape(B, L - 1, " << dim << ")\n"
      // The cls token's attention over itself alone is its own value.
      << "        h = torch.cat([qkv[:, :1, " << 2 * dim << ":], h], 1)\n";
  } else {
    s << "    qkv = torch.linear(h, self.qkv_weight, self.qkv_bias).reshape(B, L, 3, " << heads << ", " << head_dim
      << ").permute(2, 0, 3, 1, 4)\n"
      << "    h = torch.matmul(" << whole_clip << ", qkv[2]).transpose(1, 2).reshape(B, L, " << dim << ")\n";
  }
  s << "    x = x + torch.linear(h, self.proj_weight, self.proj_bias)\n"
    << "    h = torch.layer_norm(x, [" << dim << "], self.norm2_weight, self.norm2_bias, 1e-06, False)\n"
    << "    h = torch.linear(torch.gelu(torch.linear(h, self.fc1_weight, self.fc1_bias)), self.fc2_weight, self.fc2_bias)\n"
    << "    return x + h\n";
  return s.str();
}

// The attention of the encoder's and the decoder's blocks. Own-column blocks need every patch in
// patch order: the decoder always has them; the encoder only when no patch is masked (rho 0),
// and then it takes them unshuffled (attention restricted to columns, like layer norm and the
// MLP, is blind to token order, so the result is the shuffled one's).
BlockAttention EncoderAttention(const MaeOptions& o, const MaeSizes& s) {
  if (!o.LocalAttention()) return BlockAttention::kWholeClip;
  return o.OwnColumnAttention() && s.len_keep == s.num_patches ? BlockAttention::kOwnColumn : BlockAttention::kBiased;
}
BlockAttention DecoderAttention(const MaeOptions& o) {
  if (!o.LocalAttention()) return BlockAttention::kWholeClip;
  return o.OwnColumnAttention() ? BlockAttention::kOwnColumn : BlockAttention::kBiased;
}

struct Init {
  at::Generator gen;
  explicit Init(uint64_t seed) : gen(at::detail::createCPUGenerator(seed)) {}
  // xavier_uniform_ on a [out, in] weight, as nn.init.xavier_uniform_.
  torch::Tensor Xavier(int64_t out, int64_t in) {
    const double a = std::sqrt(6.0 / static_cast<double>(in + out));
    return torch::empty({out, in}).uniform_(-a, a, gen);
  }
  torch::Tensor Normal(std::vector<int64_t> shape, double std) { return torch::empty(shape).normal_(0.0, std, gen); }
};

void AddParam(torch::jit::Module& m, const std::string& name, torch::Tensor t) {
  m.register_parameter(name, t.contiguous().set_requires_grad(true), /*is_buffer=*/false);
}

torch::jit::Module MakeBlock(const std::string& class_name, int dim, int heads, int hidden, BlockAttention attention,
                             const PatchGrid& grid, Init& init) {
  torch::jit::Module b(class_name);
  AddParam(b, "norm1_weight", torch::ones({dim}));
  AddParam(b, "norm1_bias", torch::zeros({dim}));
  AddParam(b, "qkv_weight", init.Xavier(3 * dim, dim));
  AddParam(b, "qkv_bias", torch::zeros({3 * dim}));
  AddParam(b, "proj_weight", init.Xavier(dim, dim));
  AddParam(b, "proj_bias", torch::zeros({dim}));
  AddParam(b, "norm2_weight", torch::ones({dim}));
  AddParam(b, "norm2_bias", torch::zeros({dim}));
  AddParam(b, "fc1_weight", init.Xavier(hidden, dim));
  AddParam(b, "fc1_bias", torch::zeros({hidden}));
  AddParam(b, "fc2_weight", init.Xavier(dim, hidden));
  AddParam(b, "fc2_bias", torch::zeros({dim}));
  b.define(BlockSource(dim, heads, attention, grid));
  return b;
}

std::string MaeSource(const MaeOptions& o, const PatchGrid& g, const MaeSizes& s) {
  const int F = g.freq_patches * g.patch, T = g.time_patches * g.patch, P = g.patch;
  const int N = s.num_patches, PP = s.patch_dim, L = s.len_keep, D = o.embed_dim, Dd = o.decoder_embed_dim;
  const BlockAttention enc_attention = EncoderAttention(o, s), dec_attention = DecoderAttention(o);
  const bool enc_biased = TakesBias(enc_attention), dec_biased = TakesBias(dec_attention);
  // Own-column encoder blocks take the patches in patch order, so the decoder needs no unshuffle.
  const bool patch_order = enc_attention == BlockAttention::kOwnColumn;
  std::ostringstream src = SourceStream();
  // [B, F, T] -> [B, N, P*P], patch n = fi * time_patches + ti, pixels row-major.
  src << "def patchify(self, imgs: Tensor) -> Tensor:\n"
      << "    B = imgs.size(0)\n"
      << "    return imgs.reshape(B, " << g.freq_patches << ", " << P << ", " << g.time_patches << ", " << P
      << ").permute(0, 1, 3, 2, 4).reshape(B, " << N << ", " << PP << ")\n\n";
  src << "def unpatchify(self, x: Tensor) -> Tensor:\n"
      << "    B = x.size(0)\n"
      << "    return x.reshape(B, " << g.freq_patches << ", " << g.time_patches << ", " << P << ", " << P
      << ").permute(0, 1, 3, 2, 4).reshape(B, " << F << ", " << T << ")\n\n";
  // Input normalisation with the training corpus statistics, linear patch embedding, position.
  src << "def embed(self, imgs: Tensor) -> Tensor:\n"
      << "    x = self.patchify((imgs - self.norm_mean) / self.norm_std)\n"
      << "    return torch.linear(x, self.patch_embed_weight, self.patch_embed_bias) + self.pos_embed[:, 1:, :]\n\n";
  // Attention bias of tokens at patch indices `positions` [B, n] plus the cls token in front:
  // [B, 1, 1 + n, 1 + n], 0 where two patches lie at most AttentionReachColumns() time columns
  // apart (patch n sits in column n % time_patches), else -1e9. The cls token attends only to
  // itself and no patch to it: through it every patch would see the whole clip after two blocks.
  if (enc_biased || dec_biased)
    src << "def time_bias(self, positions: Tensor) -> Tensor:\n"
        << "    t = torch.remainder(positions, " << g.time_patches << ").float()\n"
        << "    near = ((t.unsqueeze(2) - t.unsqueeze(1)).abs() <= " << o.AttentionReachColumns() << ".0).float()\n"
        << "    near = torch.constant_pad_nd(near, [1, 0, 1, 0], 0.0)\n"
        << "    near[:, 0, 0] = 1.0\n"
        << "    return ((near - 1.0) * 1.0e9).unsqueeze(1)\n\n";
  // Encoder on the visible patches plus the cls token: [B, N, D] -> [B, 1 + L, D].
  src << "def encode(self, x: Tensor, ids_keep: Tensor) -> Tensor:\n"
      << "    B = x.size(0)\n";
  if (!patch_order)
    src << "    x = torch.gather(x, 1, ids_keep.unsqueeze(-1).expand(B, " << L << ", " << D << "))\n";
  src << "    cls = (self.cls_token + self.pos_embed[:, :1, :]).expand(B, 1, " << D << ")\n"
      << "    x = torch.cat([cls, x], 1)\n";
  if (enc_biased)
    src << (patch_order ? "    bias = self.time_bias(torch.arange(" + std::to_string(N) + ", device=x.device).unsqueeze(0))\n"
                        : std::string("    bias = self.time_bias(ids_keep)\n"));
  for (int i = 0; i < o.depth; ++i) src << "    x = self.enc" << i << (enc_biased ? ".forward(x, bias)\n" : ".forward(x)\n");
  src << "    return torch.layer_norm(x, [" << D << "], self.norm_weight, self.norm_bias, 1e-06, False)\n\n";
  // Decoder: [bottleneck,] embed, append mask tokens, unshuffle, add position: [B, 1 + L, D] -> [B, N, P*P].
  src << "def decode(self, latent: Tensor, ids_restore: Tensor) -> Tensor:\n"
      << "    B = latent.size(0)\n"
      << (o.latent_dim > 0 ? "    latent = torch.linear(latent, self.latent_weight, self.latent_bias)\n" : "")
      << "    x = torch.linear(latent, self.decoder_embed_weight, self.decoder_embed_bias)\n"
      << "    tokens = torch.cat([x[:, 1:, :], self.mask_token.expand(B, " << N - L << ", " << Dd << ")], 1)\n";
  if (!patch_order)
    src << "    tokens = torch.gather(tokens, 1, ids_restore.unsqueeze(-1).expand(B, " << N << ", " << Dd << "))\n";
  src << "    x = torch.cat([x[:, :1, :], tokens], 1) + self.decoder_pos_embed\n";
  if (dec_biased) src << "    bias = self.time_bias(torch.arange(" << N << ", device=x.device).unsqueeze(0))\n";
  for (int i = 0; i < o.decoder_depth; ++i)
    src << "    x = self.dec" << i << (dec_biased ? ".forward(x, bias)\n" : ".forward(x)\n");
  src << "    x = torch.layer_norm(x, [" << Dd << "], self.decoder_norm_weight, self.decoder_norm_bias, 1e-06, False)\n"
      << "    return torch.linear(x, self.decoder_pred_weight, self.decoder_pred_bias)[:, 1:, :]\n\n";
  // Per-patch MSE against the per-patch-normalised target (x - mean) / sqrt(var + 1e-6)
  // (norm_pix_loss), or against the globally normalised pixels.
  src << "def patch_errors(self, imgs: Tensor, pred: Tensor) -> Tensor:\n"
      << "    target = self.patchify((imgs - self.norm_mean) / self.norm_std)\n";
  if (o.norm_pix_loss)
    src << "    mean = target.mean(-1, True)\n"
        << "    var = target.var(-1, True, True)\n"
        << "    target = (target - mean) / torch.sqrt(var + 1e-06)\n";
  src << "    return ((pred - target) ** 2).mean(-1)\n\n";
  // Masking by argsort of noise: the len_keep smallest are visible. The mask is made on the
  // input's device and in its dtype.
  // run_target: the encoder sees imgs, the errors are against target (a denoising target:
  // the clean background of a clip whose input carries a foreground, train.foreground).
  src << "def run_target(self, imgs: Tensor, target: Tensor, noise: Tensor) -> Tuple[Tensor, Tensor, Tensor]:\n"
      << "    B = imgs.size(0)\n"
      << "    ids_shuffle = torch.argsort(noise, 1)\n"
      << "    ids_restore = torch.argsort(ids_shuffle, 1)\n"
      << "    latent = self.encode(self.embed(imgs), ids_shuffle[:, :" << L << "])\n"
      << "    pred = self.decode(latent, ids_restore)\n"
      << "    mask = torch.cat([torch.zeros([B, " << L << "], dtype=imgs.dtype, device=imgs.device), torch.ones([B, " << N - L
      << "], dtype=imgs.dtype, device=imgs.device)], 1)\n"
      << "    mask = torch.gather(mask, 1, ids_restore)\n"
      << "    return self.patch_errors(target, pred), mask, pred\n\n";
  src << "def run(self, imgs: Tensor, noise: Tensor) -> Tuple[Tensor, Tensor, Tensor]:\n"
      << "    return self.run_target(imgs, imgs, noise)\n\n";
  const char* reduce = N == L ? "    return errors.mean()\n\n" : "    return (errors * mask).sum() / mask.sum()\n\n";
  src << "def loss(self, imgs: Tensor, noise: Tensor) -> Tensor:\n"
      << "    errors, mask, pred = self.run(imgs, noise)\n" << reduce;
  src << "def denoise_loss(self, imgs: Tensor, target: Tensor, noise: Tensor) -> Tensor:\n"
      << "    errors, mask, pred = self.run_target(imgs, target, noise)\n" << reduce;
  // Deterministic per-patch errors: each patch's normalised-target error from the score
  // pass(es) that mask it (-1 for a patch no pass masks), and each target patch's variance.
  // All passes run as one batch of passes x B clips: bigger matrix products than a loop.
  // score_passes runs them; error_parts_of and mel_maps_of reduce one run to the patch maps
  // and to the mel profiles, so maps_and_mels gets both from one set of passes, with the
  // same operations (and so the same numbers) as error_parts and mel_maps.
  const int K = s.score_passes;
  src << "def score_passes(self, imgs: Tensor) -> Tuple[Tensor, Tensor, Tensor]:\n"
      << "    B = imgs.size(0)\n"
      << "    x = imgs.unsqueeze(0).expand(" << K << ", B, " << F << ", " << T << ").reshape(" << K << " * B, " << F << ", " << T
      << ")\n"
      << "    noise = self.score_noise.unsqueeze(1).expand(" << K << ", B, " << N << ").reshape(" << K << " * B, " << N << ")\n"
      << "    return self.run(x, noise)\n\n";
  src << "def error_parts_of(self, imgs: Tensor, errors: Tensor, mask: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    B = imgs.size(0)\n"
      << "    errors = errors.reshape(" << K << ", B, " << N << ")\n";
  if (N == L) src << "    mask = torch.ones_like(errors)\n";
  else src << "    mask = mask.reshape(" << K << ", B, " << N << ")\n";
  src << "    total = (errors * mask).sum(0)\n"
      << "    count = mask.sum(0)\n"
      << "    errors = torch.where(count > 0, total / count.clamp_min(1.0), -torch.ones_like(total))\n"
      << "    target = self.patchify((imgs - self.norm_mean) / self.norm_std)\n"
      << "    return errors, target.var(-1, True)\n\n";
  src << "def error_parts(self, imgs: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    errors, mask, pred = self.score_passes(imgs)\n"
      << "    return self.error_parts_of(imgs, errors, mask)\n\n";
  // The error map and D_re in both score spaces (MaeOptions::score_space): normalized, and
  // input (scaled back by the target patch's variance). Pixel targets (no norm_pix_loss) give
  // input-space errors; normalized then divides by that variance.
  src << "def space_maps_of(self, errors: Tensor, var: Tensor) -> Tuple[Tensor, Tensor]:\n";
  if (o.norm_pix_loss) src << "    return errors, torch.where(errors >= 0, errors * (var + 1e-06), errors)\n\n";
  else src << "    return torch.where(errors >= 0, errors / (var + 1e-06), errors), errors\n\n";
  src << "def space_maps(self, imgs: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    errors, var = self.error_parts(imgs)\n"
      << "    return self.space_maps_of(errors, var)\n\n";
  // D_re: mean of the top-K% per-patch errors (patches never masked rank last at -1).
  src << "def space_scores(self, imgs: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    normalized, input = self.space_maps(imgs)\n"
      << "    return torch.topk(normalized, " << s.top_k << ", 1)[0].mean(1), torch.topk(input, " << s.top_k
      << ", 1)[0].mean(1)\n\n";
  const int space = o.score_space == "input" ? 1 : 0;
  src << "def error_map(self, imgs: Tensor) -> Tensor:\n"
      << "    return self.space_maps(imgs)[" << space << "]\n\n";
  // Normalised scores of error maps (MaeOptions::score_norm) against victim-free statistics
  // of the log errors: (top-K% mean of the z-scores, Mahalanobis distance / N). One method
  // for calibration (its candidate statistics as arguments) and the runtime (the buffers).
  // The quadratic form runs in fp64: a shrunk precision matrix has large entries of both
  // signs, and fp64 is also what bf16 autocast leaves alone (runtime/score_precision.h).
  src << "def normalized_scores(self, maps: Tensor, center: Tensor, scale: Tensor, precision: Tensor) -> Tuple[Tensor, "
         "Tensor]:\n"
      << "    x = torch.log(maps.clamp_min(1e-08)) - center\n"
      << "    z = torch.topk(x / scale, " << s.top_k << ", 1)[0].mean(1)\n"
      << "    xd = x.double()\n"
      << "    m = ((torch.matmul(xd, precision.double()) * xd).sum(1) / " << N << ".0).float()\n"
      << "    return z, m\n\n";
  // The band norms: the same of the error map averaged over time, [B, N] -> [B, freq rows].
  src << "def band_scores(self, maps: Tensor, center: Tensor, scale: Tensor, precision: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    bands = maps.reshape(maps.size(0), " << g.freq_patches << ", " << g.time_patches << ").mean(2)\n"
      << "    x = torch.log(bands.clamp_min(1e-08)) - center\n"
      << "    z = torch.topk(x / scale, " << s.band_top_k << ", 1)[0].mean(1)\n"
      << "    xd = x.double()\n"
      << "    m = ((torch.matmul(xd, precision.double()) * xd).sum(1) / " << g.freq_patches << ".0).float()\n"
      << "    return z, m\n\n";
  // The mel norms: per-pixel squared errors from the same score passes, in both spaces,
  // averaged over the window's frames: [B, F] per space. Pixels of a patch no pass masks
  // get -1 (rank last, as in error_parts).
  src << "def mel_maps_of(self, imgs: Tensor, mask: Tensor, pred: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    B = imgs.size(0)\n"
      << "    target = self.patchify((imgs - self.norm_mean) / self.norm_std)\n"
      << "    var = target.var(-1, True).unsqueeze(-1)\n"
      << "    t = target.unsqueeze(0).expand(" << K << ", B, " << N << ", " << PP << ")\n";
  if (o.norm_pix_loss)
    src << "    t = (t - t.mean(-1, True)) / torch.sqrt(t.var(-1, True, True) + 1e-06)\n";
  src << "    px = (pred.reshape(" << K << ", B, " << N << ", " << PP << ") - t) ** 2\n";
  if (N == L) src << "    m = torch.ones([" << K << ", B, " << N << ", 1], dtype=imgs.dtype, device=imgs.device)\n";
  else src << "    m = mask.reshape(" << K << ", B, " << N << ", 1)\n";
  src << "    count = m.sum(0)\n"
      << "    px = torch.where(count > 0, (px * m).sum(0) / count.clamp_min(1.0), -torch.ones_like(px[0]))\n";
  if (o.norm_pix_loss)
    src << "    normalized = px\n"
        << "    input = torch.where(px >= 0, px * (var + 1e-06), px)\n";
  else
    src << "    normalized = torch.where(px >= 0, px / (var + 1e-06), px)\n"
        << "    input = px\n";
  src << "    return self.unpatchify(normalized).mean(2), self.unpatchify(input).mean(2)\n\n";
  src << "def mel_maps(self, imgs: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    errors, mask, pred = self.score_passes(imgs)\n"
      << "    return self.mel_maps_of(imgs, mask, pred)\n\n";
  src << "def maps_and_mels(self, imgs: Tensor) -> Tuple[Tensor, Tensor, Tensor, Tensor]:\n"
      << "    errors, mask, pred = self.score_passes(imgs)\n"
      << "    errors, var = self.error_parts_of(imgs, errors, mask)\n"
      << "    normalized, input = self.space_maps_of(errors, var)\n"
      << "    mel_normalized, mel_input = self.mel_maps_of(imgs, mask, pred)\n"
      << "    return normalized, input, mel_normalized, mel_input\n\n";
  src << "def mel_scores(self, profiles: Tensor, center: Tensor, scale: Tensor, precision: Tensor) -> Tuple[Tensor, Tensor]:\n"
      << "    x = torch.log(profiles.clamp_min(1e-08)) - center\n"
      << "    z = torch.topk(x / scale, " << s.mel_top_k << ", 1)[0].mean(1)\n"
      << "    xd = x.double()\n"
      << "    m = ((torch.matmul(xd, precision.double()) * xd).sum(1) / " << s.mel_bins << ".0).float()\n"
      << "    return z, m\n\n";
  src << "def forward(self, imgs: Tensor) -> Tensor:\n";
  if (o.score_norm == "raw") {
    src << "    return self.space_scores(imgs)[" << space << "]\n";
  } else if (o.score_norm.rfind("mel-", 0) == 0) {
    src << "    return self.mel_scores(self.mel_maps(imgs)[" << space << "], self.score_center, self.score_scale, self.score_precision)["
        << (o.score_norm == "mel-zscore" ? 0 : 1) << "]\n";
  } else if (o.score_norm.rfind("band-", 0) == 0) {
    src << "    return self.band_scores(self.error_map(imgs), self.score_center, self.score_scale, self.score_precision)["
        << (o.score_norm == "band-zscore" ? 0 : 1) << "]\n";
  } else {
    src << "    return self.normalized_scores(self.error_map(imgs), self.score_center, self.score_scale, "
           "self.score_precision)["
        << (o.score_norm == "zscore" ? 0 : 1) << "]\n";
  }
  return src.str();
}

// Runs a module method that returns a pair of tensors, without autograd.
std::pair<torch::Tensor, torch::Tensor> CallPair(torch::jit::Module& module, const char* method,
                                                 std::vector<torch::jit::IValue> args) {
  torch::NoGradGuard no_grad;
  const auto t = module.get_method(method)(std::move(args)).toTuple();
  return {t->elements()[0].toTensor(), t->elements()[1].toTensor()};
}

}  // namespace

torch::Tensor SinCosPositionalEmbedding(int dim, int freq_patches, int time_patches) {
  const int half = dim / 2, quarter = dim / 4;
  torch::Tensor pe = torch::zeros({1, 1 + freq_patches * time_patches, dim});
  auto a = pe.accessor<float, 3>();
  for (int fi = 0; fi < freq_patches; ++fi)
    for (int ti = 0; ti < time_patches; ++ti) {
      const int n = 1 + fi * time_patches + ti;
      for (int k = 0; k < quarter; ++k) {
        const double omega = 1.0 / std::pow(10000.0, static_cast<double>(k) / quarter);
        a[0][n][k] = static_cast<float>(std::sin(ti * omega));
        a[0][n][quarter + k] = static_cast<float>(std::cos(ti * omega));
        a[0][n][half + k] = static_cast<float>(std::sin(fi * omega));
        a[0][n][half + quarter + k] = static_cast<float>(std::cos(fi * omega));
      }
    }
  return pe;
}

// The order in which score passes take patches (MaeOptions::score_mask_shape); patch
// n = freq_row * time_patches + time_col.
std::vector<int> ScoreMaskOrder(const MaeOptions& o, const PatchGrid& g) {
  const int N = g.num_patches();
  Rng rng(DeriveSeed(static_cast<uint64_t>(o.score_seed), {HashString("score-masks")}));
  auto shuffled = [&rng](int n) {
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    for (int i = n - 1; i > 0; --i) std::swap(perm[i], perm[rng.Below(i + 1)]);  // Fisher-Yates
    return perm;
  };
  if (o.score_mask_shape == "random") return shuffled(N);
  std::vector<int> order;
  order.reserve(N);
  if (o.score_mask_shape == "time")
    for (int col : shuffled(g.time_patches))
      for (int row = 0; row < g.freq_patches; ++row) order.push_back(row * g.time_patches + col);
  else
    for (int row : shuffled(g.freq_patches))
      for (int col = 0; col < g.time_patches; ++col) order.push_back(row * g.time_patches + col);
  return order;
}

torch::Tensor ScoreNoise(const MaeOptions& o, const MaeSizes& s, const PatchGrid& g) {
  const int N = s.num_patches, masked = N - s.len_keep;
  const std::vector<int> perm = ScoreMaskOrder(o, g);
  torch::Tensor noise = torch::zeros({s.score_passes, N});
  auto a = noise.accessor<float, 2>();
  for (int j = 0; j < s.score_passes; ++j) {
    std::vector<bool> is_masked(N, false);
    for (int i = 0; i < masked; ++i) is_masked[perm[(j * masked + i) % N]] = true;
    // Distinct values: visible patches in [0, 1), masked ones in [2, 3).
    for (int n = 0; n < N; ++n) a[j][n] = (is_masked[n] ? 2.0f : 0.0f) + static_cast<float>(n) / N;
  }
  return noise;
}

Mae::Mae(const MaeOptions& options, const PatchGrid& grid, double norm_mean, double norm_std, uint64_t init_seed)
    : options_(options),
      grid_(grid),
      sizes_(ComputeMaeSizes(options, grid.num_patches(), grid.patch_dim(), grid.freq_patches)),
      module_("skyear.Mae") {
  if (!(norm_std > 0)) throw ConfigError("model: input normalisation std must be > 0, got " + std::to_string(norm_std));
  Init init(init_seed);
  const int D = options_.embed_dim, Dd = options_.decoder_embed_dim, PP = sizes_.patch_dim;
  // patch_embed is a linear map of P*P pixels (MAE: xavier on the conv weight viewed as 2-D).
  AddParam(module_, "patch_embed_weight", init.Xavier(D, PP));
  AddParam(module_, "patch_embed_bias", torch::zeros({D}));
  AddParam(module_, "cls_token", init.Normal({1, 1, D}, 0.02));
  module_.register_buffer("pos_embed", SinCosPositionalEmbedding(D, grid.freq_patches, grid.time_patches));
  for (int i = 0; i < options_.depth; ++i)
    module_.register_module("enc" + std::to_string(i),
                            MakeBlock("skyear.EncoderBlock" + std::to_string(i), D, options_.num_heads, sizes_.mlp_hidden,
                                      EncoderAttention(options_, sizes_), grid, init));
  AddParam(module_, "norm_weight", torch::ones({D}));
  AddParam(module_, "norm_bias", torch::zeros({D}));
  // The bottleneck (latent_dim > 0) is a linear map: with decoder_embed it is a rank-latent_dim map.
  const int latent = options_.latent_dim > 0 ? options_.latent_dim : D;
  if (options_.latent_dim > 0) {
    AddParam(module_, "latent_weight", init.Xavier(latent, D));
    AddParam(module_, "latent_bias", torch::zeros({latent}));
  }
  AddParam(module_, "decoder_embed_weight", init.Xavier(Dd, latent));
  AddParam(module_, "decoder_embed_bias", torch::zeros({Dd}));
  AddParam(module_, "mask_token", init.Normal({1, 1, Dd}, 0.02));
  module_.register_buffer("decoder_pos_embed", SinCosPositionalEmbedding(Dd, grid.freq_patches, grid.time_patches));
  for (int i = 0; i < options_.decoder_depth; ++i)
    module_.register_module("dec" + std::to_string(i),
                            MakeBlock("skyear.DecoderBlock" + std::to_string(i), Dd, options_.decoder_num_heads,
                                      sizes_.decoder_mlp_hidden, DecoderAttention(options_), grid, init));
  AddParam(module_, "decoder_norm_weight", torch::ones({Dd}));
  AddParam(module_, "decoder_norm_bias", torch::zeros({Dd}));
  AddParam(module_, "decoder_pred_weight", init.Xavier(PP, Dd));
  AddParam(module_, "decoder_pred_bias", torch::zeros({PP}));
  module_.register_buffer("norm_mean", torch::tensor(static_cast<float>(norm_mean)));
  module_.register_buffer("norm_std", torch::tensor(static_cast<float>(norm_std)));
  module_.register_buffer("score_noise", ScoreNoise(options_, sizes_, grid));
  // Identity statistics until calibration sets them (SetScoreStatistics).
  const int S = sizes_.score_dims;
  module_.register_buffer("score_center", torch::zeros({S}));
  module_.register_buffer("score_scale", torch::ones({S}));
  module_.register_buffer("score_precision", torch::eye(S));
  source_ = MaeSource(options_, grid_, sizes_);
  module_.define(source_);
}

torch::Tensor Mae::Loss(const torch::Tensor& imgs, const torch::Tensor& noise) {
  return module_.get_method("loss")({imgs, noise}).toTensor();
}

torch::Tensor Mae::Loss(const torch::Tensor& imgs, const torch::Tensor& targets, const torch::Tensor& noise) {
  return module_.get_method("denoise_loss")({imgs, targets, noise}).toTensor();
}

torch::Tensor Mae::ErrorMap(const torch::Tensor& imgs) {
  torch::NoGradGuard no_grad;
  return module_.get_method("error_map")({imgs}).toTensor();
}

std::pair<torch::Tensor, torch::Tensor> Mae::SpaceScores(const torch::Tensor& imgs) {
  return CallPair(module_, "space_scores", {imgs});
}

std::pair<torch::Tensor, torch::Tensor> Mae::BandScores(const torch::Tensor& maps, const ScoreStatistics& stats) {
  return CallPair(module_, "band_scores", {maps, stats.center, stats.scale, stats.precision});
}

std::pair<torch::Tensor, torch::Tensor> Mae::NormalizedScores(const torch::Tensor& maps, const ScoreStatistics& stats) {
  return CallPair(module_, "normalized_scores", {maps, stats.center, stats.scale, stats.precision});
}

std::pair<torch::Tensor, torch::Tensor> Mae::SpaceMaps(const torch::Tensor& imgs) {
  return CallPair(module_, "space_maps", {imgs});
}

std::pair<torch::Tensor, torch::Tensor> Mae::MelMaps(const torch::Tensor& imgs) {
  return CallPair(module_, "mel_maps", {imgs});
}

Mae::AllMaps Mae::MapsAndMels(const torch::Tensor& imgs) {
  torch::NoGradGuard no_grad;
  const auto t = module_.get_method("maps_and_mels")({imgs}).toTuple();
  const auto& e = t->elements();
  return {{e[0].toTensor(), e[1].toTensor()}, {e[2].toTensor(), e[3].toTensor()}};
}

std::pair<torch::Tensor, torch::Tensor> Mae::MelScores(const torch::Tensor& profiles, const ScoreStatistics& stats) {
  return CallPair(module_, "mel_scores", {profiles, stats.center, stats.scale, stats.precision});
}

void Mae::SetScoreStatistics(const ScoreStatistics& stats) {
  const int64_t N = sizes_.score_dims;
  if (stats.center.sizes() != torch::IntArrayRef{N} || stats.scale.sizes() != torch::IntArrayRef{N} ||
      stats.precision.sizes() != torch::IntArrayRef{N, N})
    throw InputError("score statistics: expected center [" + std::to_string(N) + "], scale [" + std::to_string(N) +
                     "] and precision [" + std::to_string(N) + ", " + std::to_string(N) + "] for this patch grid and score norm");
  if (!(stats.scale.min().item<float>() > 0)) throw InputError("score statistics: every scale must be > 0");
  torch::NoGradGuard no_grad;
  module_.attr("score_center").toTensor().copy_(stats.center);
  module_.attr("score_scale").toTensor().copy_(stats.scale);
  module_.attr("score_precision").toTensor().copy_(stats.precision);
}

Mae::ScoreStatistics Mae::GetScoreStatistics() const {
  return {module_.attr("score_center").toTensor().clone(), module_.attr("score_scale").toTensor().clone(),
          module_.attr("score_precision").toTensor().clone()};
}

torch::Tensor Mae::Score(const torch::Tensor& imgs) {
  torch::NoGradGuard no_grad;
  return module_.forward({imgs}).toTensor();
}

namespace {
bool IsDecayed(const std::string& name, const torch::Tensor& t) {
  // Weight matrices decay; biases and norm weights (1-D) do not, as in MAE's main_pretrain.py
  // (timm's add_weight_decay: no decay on 1-D parameters and biases). The cls and mask tokens
  // are not decayed either: that is Sky-Ear's choice, not MAE's. MAE pre-training decays them
  // (they are [1, 1, D], not 1-D, and no skip list is passed); only its fine-tuning exempts
  // cls_token through no_weight_decay(). pos_embed is a fixed buffer here and in MAE.
  return t.dim() >= 2 && name.find("token") == std::string::npos;
}
}  // namespace

std::vector<torch::Tensor> Mae::DecayParameters() const { return ParametersWhere(true); }

std::vector<torch::Tensor> Mae::NoDecayParameters() const { return ParametersWhere(false); }

std::vector<torch::Tensor> Mae::ParametersWhere(bool decayed) const {
  std::vector<torch::Tensor> out;
  for (const auto& p : module_.named_parameters(/*recurse=*/true))
    if (IsDecayed(p.name, p.value) == decayed) out.push_back(p.value);
  return out;
}

int64_t Mae::NumParameters() const {
  int64_t n = 0;
  for (const auto& p : module_.parameters(true)) n += p.numel();
  return n;
}

void Mae::LoadStateFrom(const torch::jit::Module& other) {
  torch::NoGradGuard no_grad;
  std::map<std::string, torch::Tensor> theirs;
  for (const auto& p : other.named_parameters(true)) theirs[p.name] = p.value;
  for (const auto& b : other.named_buffers(true)) theirs[b.name] = b.value;
  auto copy = [&](const std::string& name, torch::Tensor mine) {
    auto it = theirs.find(name);
    if (it == theirs.end()) throw InputError("model state: missing tensor '" + name + "'");
    if (it->second.sizes() != mine.sizes())
      throw InputError("model state: tensor '" + name + "' has shape " + c10::str(it->second.sizes()) + ", expected " +
                       c10::str(mine.sizes()));
    mine.copy_(it->second);
  };
  for (const auto& p : module_.named_parameters(true)) copy(p.name, p.value);
  // The score masks derive from the options (score mode, seed) and the score statistics
  // from calibration, not from training.
  for (const auto& b : module_.named_buffers(true))
    if (b.name != "score_noise" && b.name.rfind("score_", 0) != 0) copy(b.name, b.value);
}

}  // namespace skyear
