#!/usr/bin/env python3
"""Scores inputs with an exported Sky-Ear model from Python, as any PyTorch user would.

Usage: score_exported.py MODEL LOGMEL.f32 WAVE.f32 OUT_DIR
  LOGMEL.f32: float32 [B, F, T] (B from the size); WAVE.f32: float32 [B, clip_samples].
Writes OUT_DIR/forward.f32 (D_re of the log-Mel input), OUT_DIR/error_map.f32 and
OUT_DIR/score_waveform.f32, and prints the metadata's scenario, threshold and score precision.
A model calibrated in bf16 (metadata score_numerics) is scored under CPU autocast to bf16,
as Sky-Ear's runtime scores it: its threshold was set on those numbers. Like the runtime
(runtime/score_precision.h), it scores in fp32 on a CPU without bf16 matrix products
(no avx512_bf16 or amx_bf16 in /proc/cpuinfo, or SKYEAR_CPU_BF16=0) and prints the precision used.
"""
import contextlib
import json
import os
import sys

import numpy as np
import torch


def cpu_has_bf16():
    if os.environ.get("SKYEAR_CPU_BF16") == "0":
        return False
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line.split(":", 1)[1].split() for line in f if line.startswith("flags")), [])
    except OSError:
        return False
    return "avx512_bf16" in flags or "amx_bf16" in flags


def main(model_path, logmel_path, wave_path, out_dir):
    files = {"skyear_meta.json": ""}
    model = torch.jit.load(model_path, _extra_files=files)
    meta = json.loads(files["skyear_meta.json"])
    f, t = meta["frontend"]["n_mels"], meta["frontend"]["n_frames"]
    logmel = torch.from_numpy(np.fromfile(logmel_path, dtype=np.float32).reshape(-1, f, t))
    wave = torch.from_numpy(np.fromfile(wave_path, dtype=np.float32).reshape(-1, meta["clip_samples"]))
    precision = meta.get("score_numerics", "fp32")
    if precision == "bf16" and not cpu_has_bf16():
        precision = "fp32"  # the runtime's fallback: emulated bf16 would be slow and is not what it scores
    numerics = torch.cpu.amp.autocast(dtype=torch.bfloat16) if precision == "bf16" else contextlib.nullcontext()
    with torch.no_grad(), numerics:
        outputs = {"forward": model(logmel), "error_map": model.error_map(logmel), "score_waveform": model.score_waveform(wave)}
    for name, value in outputs.items():
        value.numpy().astype(np.float32).tofile(os.path.join(out_dir, name + ".f32"))
    print(meta["scenario"], meta["threshold"], precision)


if __name__ == "__main__":
    main(*sys.argv[1:5])
