#!/usr/bin/env python3
"""Python eager PyTorch peer of `skyear train` for the training benchmark.

The same model (the MAE of model/mae.cpp: patch embedding, fixed 2-D sin-cos positions, cls
token, argsort masking, pre-norm blocks, mask token, per-patch-normalised MSE on masked
patches), the same optimiser (AdamW 0.9/0.95, wd 0.05 on matrices) and the same data path
done the Python way: recordings decoded with torchaudio, resampled to 16 kHz, level-calibrated,
random UAV + ambience segments summed, torchaudio MelSpectrogram + AmplitudeToDB, batched by a
torch DataLoader with 2 workers.

    /usr/bin/python3 bench/train_peer.py --manifest ../shared/data/dev/manifest.csv \
        --scenario desert --rho 0.1 --steps 20 --threads 2

Prints one JSON line: {"samples_per_s": ..., "rho": ..., "steps": ..., ...}.
"""
import argparse
import csv
import json
import math
import os
import time

import numpy as np
import torch
import torchaudio

SR, CLIP, F, T, P = 16000, 15360, 64, 96, 8


def load_pool(manifest, role, scenario):
    base = os.path.dirname(manifest)
    pool = []
    with open(manifest) as f:
        for row in csv.DictReader(f):
            if row["role"] != role or (row["scenario"] and row["scenario"] != scenario):
                continue
            x, sr = torchaudio.load(os.path.join(base, row["file"]))
            x = x.mean(0)
            if sr != SR:
                x = torchaudio.functional.resample(x, sr, SR)
            rms = x.pow(2).mean().sqrt().item()
            if rms > 0:
                pool.append(x / rms)
    return pool


class Mixes(torch.utils.data.Dataset):
    def __init__(self, uav, amb, n):
        self.uav, self.amb, self.n = uav, amb, n
        self.mel = torchaudio.transforms.MelSpectrogram(SR, n_fft=512, win_length=400, hop_length=160, n_mels=F)
        self.db = torchaudio.transforms.AmplitudeToDB("power")

    def __len__(self):
        return self.n

    def segment(self, pool, rng, level):
        out, filled = torch.zeros(CLIP), 0
        while filled < CLIP:
            x = pool[rng.integers(len(pool))]
            start = rng.integers(len(x)) if filled == 0 else 0
            take = min(len(x) - start, CLIP - filled)
            out[filled:filled + take] = x[start:start + take]
            filled += take
        return out * level

    def __getitem__(self, i):
        rng = np.random.default_rng(i)
        wave = self.segment(self.uav, rng, 10 ** ((75 - 120) / 20)) + self.segment(self.amb, rng, 10 ** ((25 - 120) / 20))
        return self.db(self.mel(wave))[:, :T]


def sincos(dim, fp, tp):
    pe = torch.zeros(1, 1 + fp * tp, dim)
    q = dim // 4
    omega = 1.0 / 10000 ** (torch.arange(q, dtype=torch.float64) / q)
    for fi in range(fp):
        for ti in range(tp):
            n = 1 + fi * tp + ti
            pe[0, n, :q] = torch.sin(ti * omega)
            pe[0, n, q:2 * q] = torch.cos(ti * omega)
            pe[0, n, 2 * q:3 * q] = torch.sin(fi * omega)
            pe[0, n, 3 * q:] = torch.cos(fi * omega)
    return pe


class Block(torch.nn.Module):
    def __init__(self, dim, heads, hidden):
        super().__init__()
        self.heads = heads
        self.norm1, self.norm2 = torch.nn.LayerNorm(dim, eps=1e-6), torch.nn.LayerNorm(dim, eps=1e-6)
        self.qkv, self.proj = torch.nn.Linear(dim, 3 * dim), torch.nn.Linear(dim, dim)
        self.fc1, self.fc2 = torch.nn.Linear(dim, hidden), torch.nn.Linear(hidden, dim)

    def forward(self, x):
        B, L, C = x.shape
        qkv = self.qkv(self.norm1(x)).reshape(B, L, 3, self.heads, C // self.heads).permute(2, 0, 3, 1, 4)
        attn = torch.softmax(qkv[0] @ qkv[1].transpose(-2, -1) * (C // self.heads) ** -0.5, -1)
        x = x + self.proj((attn @ qkv[2]).transpose(1, 2).reshape(B, L, C))
        return x + self.fc2(torch.nn.functional.gelu(self.fc1(self.norm2(x))))


class Mae(torch.nn.Module):
    def __init__(self, D, depth, heads, Dd, ddepth, dheads, mlp, rho, mean, std):
        super().__init__()
        self.fp, self.tp, self.N = F // P, T // P, (F // P) * (T // P)
        self.L = max(1, int(math.floor(self.N * (1 - rho) + 1e-9)))
        self.mean, self.std = mean, std
        self.patch_embed = torch.nn.Linear(P * P, D)
        self.cls_token = torch.nn.Parameter(torch.randn(1, 1, D) * 0.02)
        self.register_buffer("pos_embed", sincos(D, self.fp, self.tp))
        self.blocks = torch.nn.ModuleList([Block(D, heads, int(D * mlp)) for _ in range(depth)])
        self.norm = torch.nn.LayerNorm(D, eps=1e-6)
        self.decoder_embed = torch.nn.Linear(D, Dd)
        self.mask_token = torch.nn.Parameter(torch.randn(1, 1, Dd) * 0.02)
        self.register_buffer("decoder_pos_embed", sincos(Dd, self.fp, self.tp))
        self.decoder_blocks = torch.nn.ModuleList([Block(Dd, dheads, int(Dd * mlp)) for _ in range(ddepth)])
        self.decoder_norm = torch.nn.LayerNorm(Dd, eps=1e-6)
        self.decoder_pred = torch.nn.Linear(Dd, P * P)
        for m in self.modules():
            if isinstance(m, torch.nn.Linear):
                torch.nn.init.xavier_uniform_(m.weight)
                torch.nn.init.zeros_(m.bias)

    def patchify(self, imgs):
        B = imgs.shape[0]
        return imgs.reshape(B, self.fp, P, self.tp, P).permute(0, 1, 3, 2, 4).reshape(B, self.N, P * P)

    def predict(self, imgs, noise):
        """(prediction [B, N, P*P], input-normalised target patches, mask 1 = masked)."""
        B = imgs.shape[0]
        x = self.patchify((imgs - self.mean) / self.std)
        target = x
        x = self.patch_embed(x) + self.pos_embed[:, 1:]
        ids_shuffle = torch.argsort(noise, 1)
        ids_restore = torch.argsort(ids_shuffle, 1)
        x = torch.gather(x, 1, ids_shuffle[:, :self.L, None].expand(-1, -1, x.shape[-1]))
        x = torch.cat([(self.cls_token + self.pos_embed[:, :1]).expand(B, -1, -1), x], 1)
        for b in self.blocks:
            x = b(x)
        x = self.decoder_embed(self.norm(x))
        tokens = torch.cat([x[:, 1:], self.mask_token.expand(B, self.N - self.L, -1)], 1)
        tokens = torch.gather(tokens, 1, ids_restore[:, :, None].expand(-1, -1, x.shape[-1]))
        x = torch.cat([x[:, :1], tokens], 1) + self.decoder_pos_embed
        for b in self.decoder_blocks:
            x = b(x)
        pred = self.decoder_pred(self.decoder_norm(x))[:, 1:]
        mask = torch.cat([torch.zeros(B, self.L), torch.ones(B, self.N - self.L)], 1)
        return pred, target, torch.gather(mask, 1, ids_restore)

    def forward(self, imgs, noise):
        pred, target, mask = self.predict(imgs, noise)
        target = (target - target.mean(-1, keepdim=True)) / (target.var(-1, keepdim=True) + 1e-6).sqrt()
        err = ((pred - target) ** 2).mean(-1)
        return (err * mask).sum() / mask.sum() if self.N > self.L else err.mean()


def main():
    p = argparse.ArgumentParser(description="Python eager peer of skyear train")
    p.add_argument("--manifest", required=True)
    p.add_argument("--scenario", default="desert")
    p.add_argument("--rho", type=float, default=0.1)
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--warmup", type=int, default=3)
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--model", default="ref", help="ref: 192x4x3 / 128x2x4 (DESIGN.md)")
    p.add_argument("--bf16", action="store_true", help="torch.autocast('cpu', bfloat16) around the forward pass")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    uav, amb = load_pool(a.manifest, "uav", a.scenario), load_pool(a.manifest, "ambience", a.scenario)
    data = Mixes(uav, amb, a.batch * (a.steps + a.warmup))
    loader = torch.utils.data.DataLoader(data, batch_size=a.batch, num_workers=a.workers)
    sizes = {"ref": (192, 4, 3, 128, 2, 4, 4.0), "small": (128, 3, 4, 96, 2, 4, 4.0)}[a.model]
    model = Mae(*sizes, a.rho, -30.0, 10.0)
    decay = [q for n, q in model.named_parameters() if q.dim() >= 2 and "token" not in n]
    rest = [q for n, q in model.named_parameters() if not (q.dim() >= 2 and "token" not in n)]
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": 0.05}, {"params": rest, "weight_decay": 0.0}],
                            lr=1e-4, betas=(0.9, 0.95))
    t0, n = None, 0
    for step, x in enumerate(loader):
        if step == a.warmup:
            t0 = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=a.bf16):
            loss = model(x, torch.rand(x.shape[0], model.N))
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        if t0 is not None:
            n += x.shape[0]
    elapsed = time.perf_counter() - t0
    print(json.dumps({"samples_per_s": n / elapsed, "rho": a.rho, "steps": a.steps, "batch": a.batch,
                      "threads": a.threads, "workers": a.workers, "model": a.model, "loss": float(loss),
                      "precision": "bf16" if a.bf16 else "fp32",
                      "torch": torch.__version__}))


if __name__ == "__main__":
    main()
