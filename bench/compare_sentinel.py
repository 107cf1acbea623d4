#!/usr/bin/env python3
"""Sentinel cost per 0.96 s clip, Sky-Ear fp32 and bf16 vs Python with the same archive, side by side.

    /usr/bin/python3 bench/compare_sentinel.py --model models/desert_small_rho0.1.pt \
        [--bench build/bin/sentinel_bench] [--repeats 3] [--eval NAME=runs/eval_dir ...]
        [--against NAME=models/old_export.pt ...]

Every row scores one clip on one thread, frontend included, in its own process:
  skyear        Sky-Ear's C++ log-Mel + the frozen TorchScript archive (Google Benchmark
                BM_SentinelClip) at the precision the archive was calibrated in (bf16 on a CPU with
                bf16 matrix products, runtime/score_precision.h), and again with SKYEAR_CPU_BF16=0
                (the fp32 path a CPU without bf16 takes);
  archive       Python: torchaudio MelSpectrogram + AmplitudeToDB, then the same archive through
                torch.jit.load, in fp32 and under torch.cpu.amp.autocast(bfloat16);
  eager         Python: the eager PyTorch MAE of bench/train_peer.py with the archive's sizes over
                the same number of score passes (complementary: ceil(N / masked); fixed: 1), fp32;
                with --int8 also after torch.ao.quantization.quantize_dynamic (int8 weights of every
                Linear, activations quantised per call) under each quantised engine this PyTorch has,
                to show what int8 would buy on this CPU (the archive has no int8 path).
Runs alternate; medians are reported with each row's ratio to Sky-Ear's default, and CPU
seconds per audio second at the model's calibration hop (0.5 s by default; --hop). --eval NAME=DIR adds the
window AUC per SNR of `skyear evaluate --snr-db` runs (DIR/summary.json) so the speed-up is
read beside the accuracy of the same numerics. --against NAME=ARCHIVE adds a Sky-Ear row for another
archive (the same model exported by an older build, say) in the same alternation, so a change of
the exported script is timed against the old one on the same machine state.

Memory allocation matters on this machine type: with glibc's defaults every multi-megabyte
activation is mmap-ed, faulted in and unmapped again. `skyear` tunes glibc at start-up
(core/allocator.h); the Python rows run with the same tuning through glibc's environment
variables.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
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


def python_ms_per_clip(meta, preset, seconds=3.0, int8_engine=None):
    p = lambda k: float(preset[k])
    rho = meta["mask_ratio"]
    mae = ScoringMae(int(p("embed_dim")), int(p("depth")), int(p("num_heads")), int(p("decoder_embed_dim")),
                     int(p("decoder_depth")), int(p("decoder_num_heads")), p("mlp_ratio"), rho,
                     meta["norm_mean"], meta["norm_std"]).eval()
    if int8_engine:
        torch.backends.quantized.engine = int8_engine
        mae = torch.ao.quantization.quantize_dynamic(mae, {torch.nn.Linear}, dtype=torch.qint8)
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


def archive_ms_per_clip(model, meta, bf16, seconds=3.0):
    archive = torch.jit.load(model)
    f = meta["frontend"]
    mel = torchaudio.transforms.MelSpectrogram(sample_rate=f["sample_rate"], n_fft=f["n_fft"], win_length=f["win_length"],
                                               hop_length=f["hop_length"], n_mels=f["n_mels"], power=f["power"],
                                               center=f["center"], pad_mode=f["pad_mode"], mel_scale=f["mel_scale"])
    db = torchaudio.transforms.AmplitudeToDB("power", top_db=None)
    wave = torch.randn(meta["clip_samples"]) * 0.05

    def score():
        x = db(mel(wave))[:, :f["n_frames"]].unsqueeze(0)
        if bf16:
            with torch.cpu.amp.autocast(dtype=torch.bfloat16):
                return archive(x)
        return archive(x)

    with torch.inference_mode():
        for _ in range(20):
            score()
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            score()
            n += 1
    return (time.perf_counter() - t0) / n * 1e3


def skyear_ms_per_clip(bench, model, fp32):
    env = dict(os.environ, SKYEAR_BENCH_MODEL=model)
    env.pop("SKYEAR_CPU_BF16", None)
    if fp32:
        env["SKYEAR_CPU_BF16"] = "0"
    with tempfile.NamedTemporaryFile(suffix=".json") as out:  # the file, not stdout: the model's load is logged there
        subprocess.run([bench, "--benchmark_min_time=3", "--benchmark_filter=BM_SentinelClip$", "--benchmark_out=" + out.name,
                        "--benchmark_out_format=json"], check=True, capture_output=True, text=True, env=env)
        return json.load(open(out.name))["benchmarks"][0]["cpu_time"]


# The glibc settings of skyear::TuneAllocatorForTensors, as environment variables.
TUNED_MALLOC = {"MALLOC_MMAP_THRESHOLD_": str(32 * 1024 * 1024), "MALLOC_TRIM_THRESHOLD_": str(1024 * 1024 * 1024)}


def python_ms_in_process(args, row):
    """A Python row in a fresh interpreter, so that glibc reads the environment it starts with."""
    env = dict(os.environ, GLOG_minloglevel="2", **TUNED_MALLOC)  # qnnpack warns at every call
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--model", args.model, "--preset", args.preset,
                          "--peer-only", row], check=True, capture_output=True, text=True, env=env).stdout
    ms, passes = out.split()
    return float(ms), int(passes)


def window_aucs(spec):
    name, path = spec.split("=", 1)
    summary = json.load(open(os.path.join(path, "summary.json")))
    for m in (m for scenario in summary.get("scenarios", {}).values() for m in scenario.get("models", [])):
        if m.get("detector") == "mae" and m.get("auc_by_snr"):
            return name, {f"{r['snr_db']:g}": r["auc"] for r in m["auc_by_snr"]}, m.get("precision", "fp32")
    raise SystemExit(f"{path}/summary.json: no MAE row with auc_by_snr (run skyear evaluate --snr-db)")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    a = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    a.add_argument("--model", required=True)
    a.add_argument("--bench", default=os.path.join(here, "..", "build", "bin", "sentinel_bench"))
    a.add_argument("--preset", default=os.path.join(here, "..", "configs", "model", "small.yaml"))
    a.add_argument("--repeats", type=int, default=3)
    a.add_argument("--hop", type=float, default=0.0,
                   help="seconds between clips, for CPU s per audio s (0: the model's calibration_hop_seconds, "
                        "0.5 for older exports), as the Sentinel does")
    a.add_argument("--eval", action="append", default=[], help="NAME=DIR of a `skyear evaluate --snr-db` run")
    a.add_argument("--int8", action="store_true",
                   help="add the eager MAE under dynamic int8 quantisation, one row per quantised engine")
    a.add_argument("--against", action="append", default=[],
                   help="NAME=ARCHIVE: a Sky-Ear row for another archive, timed in the same alternation")
    a.add_argument("--peer-only", help=argparse.SUPPRESS)  # eager | eager-int8-ENGINE | archive-fp32 | archive-bf16
    args = a.parse_args()
    torch.set_num_threads(1)
    files = {"skyear_meta.json": ""}
    torch.jit.load(args.model, _extra_files=files)
    meta = json.loads(files["skyear_meta.json"])
    if args.hop <= 0:
        args.hop = meta.get("calibration_hop_seconds", 0.5)
    preset = read_preset(args.preset)
    if args.peer_only:
        if args.peer_only == "eager":
            print(*python_ms_per_clip(meta, preset))
        elif args.peer_only.startswith("eager-int8-"):
            print(*python_ms_per_clip(meta, preset, int8_engine=args.peer_only[len("eager-int8-"):]))
        else:
            print(archive_ms_per_clip(args.model, meta, args.peer_only == "archive-bf16"), 0)
        return
    precision = meta.get("score_numerics", "fp32")
    rows = {f"skyear ({precision} as calibrated, this CPU)": [], "skyear fp32 (SKYEAR_CPU_BF16=0)": [],
            "python archive fp32": [], "python archive bf16 autocast": [], "python eager fp32": []}
    int8_engines = [e for e in ("fbgemm", "x86", "onednn", "qnnpack")
                    if args.int8 and e in torch.backends.quantized.supported_engines]
    for e in int8_engines:
        rows[f"python eager int8 dynamic ({e})"] = []
    against = []
    for spec in args.against:
        name, sep, path = spec.partition("=")
        if not sep or not name or not os.path.isfile(path):
            raise SystemExit(f"--against {spec!r}: expected NAME=ARCHIVE with an existing archive file")
        against.append((f"skyear, {name} ({path})", path))
        rows[against[-1][0]] = []
    names = list(rows)
    passes = 0
    for _ in range(args.repeats):
        rows[names[0]].append(skyear_ms_per_clip(args.bench, args.model, fp32=False))
        rows[names[1]].append(skyear_ms_per_clip(args.bench, args.model, fp32=True))
        for row, path in against:
            rows[row].append(skyear_ms_per_clip(args.bench, path, fp32=False))
        rows[names[2]].append(python_ms_in_process(args, "archive-fp32")[0])
        rows[names[3]].append(python_ms_in_process(args, "archive-bf16")[0])
        ms, passes = python_ms_in_process(args, "eager")
        rows[names[4]].append(ms)
        for e in int8_engines:
            rows[f"python eager int8 dynamic ({e})"].append(python_ms_in_process(args, "eager-int8-" + e)[0])
    med = {k: statistics.median(v) for k, v in rows.items()}
    ref = med[names[0]]
    print(f"sentinel per 0.96 s clip, 1 thread, frontend included; model {args.model} ({meta['scenario']}, "
          f"rho {meta['mask_ratio']} scored at {meta.get('score_mask_ratio', meta['mask_ratio'])}, {meta['score_mode']} "
          f"x {passes} passes, {meta['score_space']} space, {meta.get('score_norm', 'raw')} norm, calibrated in {precision}); "
          f"peer torch {torch.__version__} + torchaudio {torchaudio.__version__}; median of {args.repeats} alternating runs; "
          f"CPU s per audio s at hop {args.hop} s")
    print("| row | ms per clip | CPU s per audio s | clips/s | time / skyear default |")
    print("| --- | --- | --- | --- | --- |")
    for k in names:
        print(f"| {k} | {med[k]:.2f} | {med[k] / 1e3 / args.hop:.4f} | {1e3 / med[k]:.0f} | {med[k] / ref:.2f}x |")
    for spec in args.eval:
        name, aucs, prec = window_aucs(spec)
        keys = sorted(aucs, key=float)
        print(f"window AUC, {name} (scored in {prec}): " + " / ".join(f"{float(aucs[k]):.3f}" for k in keys) +
              " at SNR " + " / ".join(keys) + " dB")


if __name__ == "__main__":
    main()
