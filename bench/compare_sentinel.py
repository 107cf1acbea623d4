#!/usr/bin/env python3
"""Sentinel cost per 0.96 s clip, Sky-Ear vs Python eager PyTorch + torchaudio, side by side.

    /usr/bin/python3 bench/compare_sentinel.py --model models/desert_small_rho0.1.pt \
        [--bench build/bin/sentinel_bench] [--repeats 3]

Both score one clip on one thread, frontend included, with the exported model's architecture
(`small` preset sizes from configs/model/, the model's masking ratio and score mode): Sky-Ear's
C++ log-Mel + the frozen TorchScript archive (Google Benchmark BM_SentinelClip), and
torchaudio MelSpectrogram + AmplitudeToDB followed by the eager PyTorch MAE of
bench/train_peer.py over the same number of score passes (complementary: ceil(N / masked);
fixed: 1) and the top-K mean. Runs alternate; medians are reported with the ratio.

Memory allocation matters on this machine type: with glibc's defaults every multi-megabyte
activation is mmap-ed, faulted in and unmapped again. `skyear` tunes glibc at start-up
(core/allocator.h); the Python peer is measured both as a user runs it (glibc defaults) and
with the same tuning through glibc's environment variables, each in its own process.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

import torch
import torchaudio

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import train_peer  # noqa: E402  (the same eager MAE as the training benchmark)


def read_preset(path):
    values = {}
    for line in open(path):
        line = line.split("#")[0].strip()
        if ":" in line:
            k, v = (s.strip() for s in line.split(":", 1))
            values[k] = v
    return values


class ScoringMae(train_peer.Mae):
    def errors(self, imgs, noise):
        pred, target, mask = self.predict(imgs, noise)
        var = target.var(-1, keepdim=True)
        norm = (target - target.mean(-1, keepdim=True)) / (var + 1e-6).sqrt()
        return ((pred - norm) ** 2).mean(-1), mask, var.squeeze(-1)


def python_ms_per_clip(meta, preset, seconds=3.0):
    p = lambda k: float(preset[k])
    rho = meta["mask_ratio"]
    mae = ScoringMae(int(p("embed_dim")), int(p("depth")), int(p("num_heads")), int(p("decoder_embed_dim")),
                     int(p("decoder_depth")), int(p("decoder_num_heads")), p("mlp_ratio"), rho,
                     meta["norm_mean"], meta["norm_std"]).eval()
    N, L = mae.N, mae.L
    masked = N - L
    passes = 1 if masked == 0 or meta["score_mode"] == "fixed" else math.ceil(N / masked)
    top_k = max(1, round(N * meta["top_k_percent"] / 100))
    noises = [torch.rand(1, N) for _ in range(passes)]
    f = meta["frontend"]
    mel = torchaudio.transforms.MelSpectrogram(sample_rate=f["sample_rate"], n_fft=f["n_fft"], win_length=f["win_length"],
                                               hop_length=f["hop_length"], n_mels=f["n_mels"], power=f["power"],
                                               center=f["center"], pad_mode=f["pad_mode"], mel_scale=f["mel_scale"])
    db = torchaudio.transforms.AmplitudeToDB("power", top_db=None)
    wave = torch.randn(meta["clip_samples"]) * 0.05

    def score():
        x = db(mel(wave))[:, :f["n_frames"]].unsqueeze(0)
        total, count = torch.zeros(1, N), torch.zeros(1, N)
        for noise in noises:
            err, mask, var = mae.errors(x, noise)
            if masked == 0:
                mask = torch.ones_like(mask)
            if meta["score_space"] == "input":
                err = err * (var + 1e-6)
            total, count = total + err * mask, count + mask
        emap = torch.where(count > 0, total / count.clamp_min(1), -torch.ones_like(total))
        return torch.topk(emap, top_k, 1)[0].mean()

    with torch.inference_mode():
        for _ in range(20):
            score()
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            score()
            n += 1
    return (time.perf_counter() - t0) / n * 1e3, passes


def skyear_ms_per_clip(bench, model):
    out = subprocess.run([bench, "--benchmark_format=json", "--benchmark_min_time=3", "--benchmark_filter=BM_SentinelClip$"],
                         check=True, capture_output=True, text=True, env=dict(os.environ, SKYEAR_BENCH_MODEL=model)).stdout
    return json.loads(out)["benchmarks"][0]["cpu_time"]


# The glibc settings of skyear::TuneAllocatorForTensors, as environment variables.
TUNED_MALLOC = {"MALLOC_MMAP_THRESHOLD_": str(32 * 1024 * 1024), "MALLOC_TRIM_THRESHOLD_": str(1024 * 1024 * 1024)}


def python_ms_in_process(args, tuned):
    """The peer in a fresh interpreter, so that glibc reads the environment it starts with."""
    env = {k: v for k, v in os.environ.items() if k not in TUNED_MALLOC}
    if tuned:
        env.update(TUNED_MALLOC)
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--model", args.model, "--preset", args.preset,
                          "--peer-only"], check=True, capture_output=True, text=True, env=env).stdout
    ms, passes = out.split()
    return float(ms), int(passes)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("--model", required=True)
    a.add_argument("--bench", default=os.path.join(here, "..", "build", "bin", "sentinel_bench"))
    a.add_argument("--preset", default=os.path.join(here, "..", "configs", "model", "small.yaml"))
    a.add_argument("--repeats", type=int, default=3)
    a.add_argument("--peer-only", action="store_true", help=argparse.SUPPRESS)
    args = a.parse_args()
    torch.set_num_threads(1)
    files = {"skyear_meta.json": ""}
    torch.jit.load(args.model, _extra_files=files)
    meta = json.loads(files["skyear_meta.json"])
    preset = read_preset(args.preset)
    if args.peer_only:
        ms, passes = python_ms_per_clip(meta, preset)
        print(ms, passes)
        return
    ours, default, tuned = [], [], []
    for _ in range(args.repeats):
        ours.append(skyear_ms_per_clip(args.bench, args.model))
        ms, passes = python_ms_in_process(args, tuned=False)
        default.append(ms)
        tuned.append(python_ms_in_process(args, tuned=True)[0])
    o, d, t = statistics.median(ours), statistics.median(default), statistics.median(tuned)
    print(f"sentinel per 0.96 s clip, 1 thread, frontend included; model {args.model} ({meta['scenario']}, "
          f"rho {meta['mask_ratio']}, {meta['score_mode']} x {passes} passes, {meta['score_space']} space, preset "
          f"{os.path.basename(args.preset)}); peer torch {torch.__version__} eager + torchaudio {torchaudio.__version__}; "
          f"median of {args.repeats} alternating runs")
    print(f"skyear {o:.2f} ms/clip; python {d:.2f} ms/clip with glibc defaults: {d / o:.2f}x; "
          f"python {t:.2f} ms/clip with skyear's glibc tuning: {t / o:.2f}x")


if __name__ == "__main__":
    main()
