#!/usr/bin/env python3
"""An independent, eager PyTorch reference of the Sentinel's masked autoencoder.

Written from the MAE paper (He et al., "Masked Autoencoders Are Scalable Vision Learners")
and facebookresearch/mae models_mae.py + util/pos_embed.py, in their shape: a Conv2d patch
embedding, a fixed 2-D sin-cos positional embedding (get_2d_sincos_pos_embed), a cls token,
per-sample random masking by argsort of noise, timm-style pre-norm ViT blocks, a decoder
embedding, a shared mask token, unshuffle, decoder blocks, a linear prediction head and the
norm-pix loss averaged over the removed patches. Sky-Ear's changes are applied the way its
docs state them (docs/training.md, ../shared/DESIGN.md "Sentinel"):

  * one channel, non-square input: imgs is [B, F, T] log-Mel in dB, normalised with the
    training corpus mean/std, P x P patches on an (F/P) x (T/P) grid;
  * norm-pix target (x - mean) / sqrt(var + 1e-6) with the unbiased per-patch variance, or
    (norm_pix_loss false) the normalised pixels themselves; then the errors are in input units
    and the "normalized" score space divides them by the target patch's variance + 1e-6;
  * rho = 0 is a plain autoencoder: the loss averages every patch;
  * attention_time_window k (MaeOptions): 0 every token attends to every token; k >= 1 a patch
    attends only to patches at most k time columns away, -1 only to its own time column; the cls
    token then attends only to itself and no patch to it. Written as a mask on the logits of
    whole-clip attention over the tokens' patch positions, the plain form of the rule;
  * deterministic score: for each given score mask, a pass of the MAE; each patch's error is
    the mean of its per-patch MSE over the passes that mask it (all patches when rho = 0,
    -1 if no pass masks it); D_re = mean of the top K% per-patch errors; the "input" score
    space multiplies each error by the target patch's variance + 1e-6.

The model's weights (a C++ state dict saved with torch::pickle_save), the input and the masking
noise come in; the Python side builds its own modules, loads the weights by name, recomputes
the positional embeddings itself and writes every result with torch.save.

usage: mae_reference.py CONFIG.json STATE.pt INPUTS.pt OUT.pt
"""
import json
import math
import sys

import numpy as np
import torch
import torch.nn as nn


# --------------------------------------------------------------------------------------------
# 2-D sin-cos positional embedding (util/pos_embed.py), generalised to a grid_h x grid_w grid.
# Computed in float64 and stored as float32.
def get_1d_sincos_pos_embed_from_grid(embed_dim, pos):
    assert embed_dim % 2 == 0
    omega = np.arange(embed_dim // 2, dtype=np.float64)
    omega /= embed_dim / 2.0
    omega = 1.0 / 10000 ** omega
    out = np.einsum("m,d->md", pos.reshape(-1), omega)
    return np.concatenate([np.sin(out), np.cos(out)], axis=1)


def get_2d_sincos_pos_embed(embed_dim, grid_h, grid_w, cls_token=False):
    gh = np.arange(grid_h, dtype=np.float64)
    gw = np.arange(grid_w, dtype=np.float64)
    grid = np.meshgrid(gw, gh)  # here w goes first, as in MAE
    grid = np.stack(grid, axis=0).reshape([2, 1, grid_h, grid_w])
    assert embed_dim % 2 == 0
    emb_a = get_1d_sincos_pos_embed_from_grid(embed_dim // 2, grid[0])  # w (time) index
    emb_b = get_1d_sincos_pos_embed_from_grid(embed_dim // 2, grid[1])  # h (frequency) index
    emb = np.concatenate([emb_a, emb_b], axis=1)
    if cls_token:
        emb = np.concatenate([np.zeros([1, embed_dim]), emb], axis=0)
    return emb


# --------------------------------------------------------------------------------------------
# timm's ViT block (qkv_bias=True, qk_scale=None, GELU MLP, LayerNorm eps 1e-6).
class Attention(nn.Module):
    def __init__(self, dim, num_heads, scale=None):
        super().__init__()
        self.num_heads = num_heads
        head_dim = dim // num_heads
        self.scale = head_dim ** -0.5 if scale is None else scale
        self.qkv = nn.Linear(dim, dim * 3, bias=True)
        self.proj = nn.Linear(dim, dim)

    def forward(self, x, allowed=None):
        B, N, C = x.shape
        qkv = self.qkv(x).reshape(B, N, 3, self.num_heads, C // self.num_heads).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]
        attn = (q @ k.transpose(-2, -1)) * self.scale
        if allowed is not None:  # [B, N, N]: may token i attend to token j
            attn = attn.masked_fill(~allowed.unsqueeze(1), float("-inf"))
        attn = attn.softmax(dim=-1)
        x = (attn @ v).transpose(1, 2).reshape(B, N, C)
        return self.proj(x)


class Mlp(nn.Module):
    def __init__(self, dim, hidden):
        super().__init__()
        self.fc1 = nn.Linear(dim, hidden)
        self.act = nn.GELU()
        self.fc2 = nn.Linear(hidden, dim)

    def forward(self, x):
        return self.fc2(self.act(self.fc1(x)))


class Block(nn.Module):
    def __init__(self, dim, num_heads, mlp_ratio, scale=None):
        super().__init__()
        self.norm1 = nn.LayerNorm(dim, eps=1e-6)
        self.attn = Attention(dim, num_heads, scale)
        self.norm2 = nn.LayerNorm(dim, eps=1e-6)
        self.mlp = Mlp(dim, int(dim * mlp_ratio))

    def forward(self, x, allowed=None):
        x = x + self.attn(self.norm1(x), allowed)
        x = x + self.mlp(self.norm2(x))
        return x


# --------------------------------------------------------------------------------------------
class MaskedAutoencoder(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        p = cfg["patch"]
        self.p = p
        self.grid_h, self.grid_w = cfg["freq_patches"], cfg["time_patches"]
        self.num_patches = self.grid_h * self.grid_w
        self.mask_ratio = cfg["mask_ratio"]
        self.norm_mean, self.norm_std = cfg["norm_mean"], cfg["norm_std"]
        self.attention_time_window = cfg.get("attention_time_window", 0)
        D, Dd = cfg["embed_dim"], cfg["decoder_embed_dim"]
        # Deliberate faults for checking that a comparison against this reference can fail.
        fault = cfg.get("fault", "")
        scale = 1.0 if fault == "attention_scale" else None
        if fault == "attention_time_window":  # whole-clip attention whatever the model's window
            self.attention_time_window = 0

        # MAE encoder
        self.patch_embed = nn.Conv2d(1, D, kernel_size=p, stride=p)
        self.cls_token = nn.Parameter(torch.zeros(1, 1, D))
        pe = get_2d_sincos_pos_embed(D, self.grid_h, self.grid_w, cls_token=True)
        dpe = get_2d_sincos_pos_embed(Dd, self.grid_h, self.grid_w, cls_token=True)
        if fault == "pos_embed":  # frequency and time halves swapped
            pe = np.concatenate([pe[:, D // 2:], pe[:, :D // 2]], axis=1)
            dpe = np.concatenate([dpe[:, Dd // 2:], dpe[:, :Dd // 2]], axis=1)
        self.register_buffer("pos_embed", torch.from_numpy(pe).float().unsqueeze(0), persistent=False)
        self.blocks = nn.ModuleList([Block(D, cfg["num_heads"], cfg["mlp_ratio"], scale) for _ in range(cfg["depth"])])
        self.norm = nn.LayerNorm(D, eps=1e-6)

        # MAE decoder
        self.decoder_embed = nn.Linear(D, Dd, bias=True)
        self.mask_token = nn.Parameter(torch.zeros(1, 1, Dd))
        self.register_buffer("decoder_pos_embed", torch.from_numpy(dpe).float().unsqueeze(0), persistent=False)
        self.decoder_blocks = nn.ModuleList(
            [Block(Dd, cfg["decoder_num_heads"], cfg["mlp_ratio"], scale) for _ in range(cfg["decoder_depth"])])
        self.decoder_norm = nn.LayerNorm(Dd, eps=1e-6)
        self.decoder_pred = nn.Linear(Dd, p * p * 1, bias=True)
        # norm_pix: a fault when the model under test uses per-patch normalised targets
        self.norm_pix_loss = cfg.get("norm_pix_loss", True) != (fault == "norm_pix")

    def normalise(self, imgs):
        """[B, F, T] dB -> [B, 1, F, T] with the training corpus statistics."""
        return ((imgs - self.norm_mean) / self.norm_std).unsqueeze(1)

    def patchify(self, imgs):
        """imgs: (B, 1, H, W) -> x: (B, L, p*p*1)"""
        p = self.p
        h, w = imgs.shape[2] // p, imgs.shape[3] // p
        assert h * p == imgs.shape[2] and w * p == imgs.shape[3]
        x = imgs.reshape(shape=(imgs.shape[0], 1, h, p, w, p))
        x = torch.einsum("nchpwq->nhwpqc", x)
        return x.reshape(shape=(imgs.shape[0], h * w, p ** 2 * 1))

    def len_keep(self):
        # MAE: int(L * (1 - mask_ratio)); the epsilon guards products like 0.7 * 10 = 6.9999...
        return max(1, int(self.num_patches * (1 - self.mask_ratio) + 1e-9))

    def random_masking(self, x, noise):
        """Per-sample shuffling by argsort of the given noise (small is keep, large is remove)."""
        N, L, D = x.shape
        len_keep = self.len_keep()
        ids_shuffle = torch.argsort(noise, dim=1)
        ids_restore = torch.argsort(ids_shuffle, dim=1)
        ids_keep = ids_shuffle[:, :len_keep]
        x_masked = torch.gather(x, dim=1, index=ids_keep.unsqueeze(-1).repeat(1, 1, D))
        mask = torch.ones([N, L], device=x.device)
        mask[:, :len_keep] = 0
        mask = torch.gather(mask, dim=1, index=ids_restore)
        return x_masked, mask, ids_restore

    def allowed(self, positions):
        """positions [B, n] patch indices of the tokens after the cls token -> [B, 1 + n, 1 + n]
        bool, or None for whole-clip attention."""
        if self.attention_time_window == 0:
            return None
        reach = max(self.attention_time_window, 0)  # -1: the own column, a reach of 0
        t = positions % self.grid_w  # patch n = freq_row * grid_w + time_col
        near = (t.unsqueeze(2) - t.unsqueeze(1)).abs() <= reach
        B, n = positions.shape
        allowed = torch.zeros(B, 1 + n, 1 + n, dtype=torch.bool)
        allowed[:, 1:, 1:] = near
        allowed[:, 0, 0] = True
        return allowed

    def forward_encoder(self, x, noise):
        x = self.patch_embed(x).flatten(2).transpose(1, 2)  # [B, L, D], patches row-major
        x = x + self.pos_embed[:, 1:, :]
        x, mask, ids_restore = self.random_masking(x, noise)
        cls_token = self.cls_token + self.pos_embed[:, :1, :]
        x = torch.cat((cls_token.expand(x.shape[0], -1, -1), x), dim=1)
        allowed = self.allowed(torch.argsort(noise, dim=1)[:, :self.len_keep()])  # the kept patches' positions
        for blk in self.blocks:
            x = blk(x, allowed)
        return self.norm(x), mask, ids_restore

    def forward_decoder(self, x, ids_restore):
        x = self.decoder_embed(x)
        mask_tokens = self.mask_token.repeat(x.shape[0], ids_restore.shape[1] + 1 - x.shape[1], 1)
        x_ = torch.cat([x[:, 1:, :], mask_tokens], dim=1)  # no cls token
        x_ = torch.gather(x_, dim=1, index=ids_restore.unsqueeze(-1).repeat(1, 1, x.shape[2]))  # unshuffle
        x = torch.cat([x[:, :1, :], x_], dim=1)
        x = x + self.decoder_pos_embed
        allowed = self.allowed(torch.arange(self.num_patches).unsqueeze(0).expand(x.shape[0], -1))
        for blk in self.decoder_blocks:
            x = blk(x, allowed)
        x = self.decoder_norm(x)
        return self.decoder_pred(x)[:, 1:, :]

    def target(self, x):
        target = self.patchify(x)
        if self.norm_pix_loss:
            mean = target.mean(dim=-1, keepdim=True)
            var = target.var(dim=-1, keepdim=True)
            target = (target - mean) / (var + 1.0e-6) ** 0.5
        return target

    def per_patch_loss(self, x, pred):
        loss = (pred - self.target(x)) ** 2
        return loss.mean(dim=-1)  # [B, L], mean loss per patch

    def forward(self, imgs, noise):
        x = self.normalise(imgs)
        latent, mask, ids_restore = self.forward_encoder(x, noise)
        pred = self.forward_decoder(latent, ids_restore)
        per_patch = self.per_patch_loss(x, pred)
        if mask.sum() > 0:
            loss = (per_patch * mask).sum() / mask.sum()  # mean loss on removed patches
        else:
            loss = per_patch.mean()  # rho = 0: a plain autoencoder, every patch counts
        return loss, pred, mask, per_patch

    # ---------------------------------------------------------------- deterministic D_re
    def error_maps(self, imgs, score_noise):
        """Per-patch errors in the normalized and the input score space: [B, L] each."""
        B, L = imgs.shape[0], self.num_patches
        total = torch.zeros(B, L)
        count = torch.zeros(B, L)
        for j in range(score_noise.shape[0]):
            _, _, mask, per_patch = self.forward(imgs, score_noise[j].unsqueeze(0).expand(B, L))
            scored = mask if self.len_keep() < L else torch.ones_like(mask)
            total += per_patch * scored
            count += scored
        normalized = torch.full((B, L), -1.0)
        hit = count > 0
        normalized[hit] = total[hit] / count[hit]
        var = self.patchify(self.normalise(imgs)).var(dim=-1)  # unbiased, as the norm-pix target
        if not self.norm_pix_loss:  # the errors are already in input units
            return torch.where(hit, normalized / (var + 1e-6), normalized), normalized
        scaled = normalized * (var + 1e-6)
        return normalized, torch.where(hit, scaled, normalized)

    def top_k(self, top_k_percent, score_mode):
        L = self.num_patches
        k = max(1, int(math.floor(L * top_k_percent / 100.0 + 0.5)))
        masked = L - self.len_keep()
        if score_mode == "fixed" and masked > 0:
            k = min(k, masked)  # only the masked patches of the one fixed mask are scored
        return k

    def score(self, error_map, k):
        """D_re: mean over the top-K patches (descending sort)."""
        return torch.sort(error_map, dim=1, descending=True)[0][:, :k].mean(dim=1)


# --------------------------------------------------------------------------------------------
def cpp_to_reference(name, tensor, cfg):
    """The C++ module's parameter names -> this module's state-dict names."""
    parts = name.split(".")
    if len(parts) == 2:  # enc<i>.<x>_<weight|bias> / dec<i>.<x>_<weight|bias>
        block, leaf = parts
        prefix = ("blocks." if block.startswith("enc") else "decoder_blocks.") + block[3:]
        sub, kind = leaf.rsplit("_", 1)
        sub = {"qkv": "attn.qkv", "proj": "attn.proj", "fc1": "mlp.fc1", "fc2": "mlp.fc2"}.get(sub, sub)
        return prefix + "." + sub + "." + kind, tensor
    if name == "patch_embed_weight":  # a linear map of the P*P pixels == the conv kernel
        p = cfg["patch"]
        return "patch_embed.weight", tensor.reshape(tensor.shape[0], 1, p, p)
    if name.endswith("_token"):
        return name, tensor
    stem, kind = name.rsplit("_", 1)
    return stem + "." + kind, tensor


def main(argv):
    cfg_path, state_path, inputs_path, out_path = argv[1:5]
    with open(cfg_path) as f:
        cfg = json.load(f)
    torch.set_num_threads(1)
    state = torch.load(state_path)
    inputs = torch.load(inputs_path)

    model = MaskedAutoencoder(cfg)
    # Buffers that are not weights: fixed embeddings and statistics the reference computes or
    # takes itself, and the score statistics of MaeOptions::score_norm (identity here; raw D_re).
    skip = {"pos_embed", "decoder_pos_embed", "norm_mean", "norm_std", "score_noise", "score_center", "score_scale",
            "score_precision"}
    mapped = dict(cpp_to_reference(k, v, cfg) for k, v in state.items() if k not in skip)
    model.load_state_dict(mapped, strict=True)

    out = {}
    imgs, noise = inputs["imgs"], inputs["noise"]
    loss, pred, mask, per_patch = model(imgs, noise)
    loss.backward()
    out["loss"] = loss.detach()
    out["pred"] = pred.detach()
    out["mask"] = mask.detach()
    out["errors"] = per_patch.detach()
    # Gradients in the C++ naming, so the trainer's view of the math is checked too.
    grads = {}
    ref_params = dict(model.named_parameters())
    for k, v in state.items():
        if k in skip:
            continue
        ref_name, _ = cpp_to_reference(k, v, cfg)
        grads[k] = ref_params[ref_name].grad.reshape(v.shape).clone()
    out["grads"] = grads
    model.zero_grad()

    with torch.no_grad():
        score_noise = state["score_noise"]
        normalized, input_space = model.error_maps(imgs, score_noise)
        k = model.top_k(cfg["top_k_percent"], cfg["score_mode"])
        out["map_normalized"] = normalized
        out["map_input"] = input_space
        out["score_normalized"] = model.score(normalized, k)
        out["score_input"] = model.score(input_space, k)
        out["top_k"] = torch.tensor(k)
        # The C++ model's own positional embeddings, for a diagnostic of where a mismatch is.
        out["pos_embed_diff"] = (state["pos_embed"] - model.pos_embed).abs().max()
        out["decoder_pos_embed_diff"] = (state["decoder_pos_embed"] - model.decoder_pos_embed).abs().max()
    torch.save(out, out_path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
