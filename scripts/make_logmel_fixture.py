#!/usr/bin/env python3
"""Makes the golden log-Mel fixture in tests/fixtures/logmel/ with torchaudio.

Run from the repository root with Debian's python3-torch / python3-torchaudio:
    /usr/bin/python3 scripts/make_logmel_fixture.py tests/fixtures/logmel

Writes input.f32 (the waveform, float32 little-endian), and for each case <name>.f32
(torchaudio MelSpectrogram + AmplitudeToDB('power', top_db=None), shape [n_mels, frames],
float32 little-endian, row-major) plus cases.txt listing the parameters of each case.
"""
import os
import sys

import numpy as np
import torch
import torchaudio

CASES = [
    # name, sample_rate, n_fft, win_length, hop_length, n_mels, f_min, f_max, mel_scale, norm, center, pad_mode
    ("htk_default", 16000, 512, 400, 160, 64, 0.0, 8000.0, "htk", None, True, "reflect"),
    ("slaney_slaney", 16000, 1024, 400, 160, 80, 50.0, 7600.0, "slaney", "slaney", True, "reflect"),
    ("htk_nocenter", 16000, 400, 400, 100, 40, 20.0, 8000.0, "htk", "slaney", False, "reflect"),
]


def waveform():
    """0.5 s at 16 kHz: two tones, a chirp, a click and white noise; fixed seed."""
    rng = np.random.default_rng(20261214)
    t = np.arange(8000) / 16000.0
    x = 0.3 * np.sin(2 * np.pi * 440.0 * t) + 0.1 * np.sin(2 * np.pi * 3150.0 * t)
    x += 0.2 * np.sin(2 * np.pi * (200.0 * t + 6000.0 * t * t))
    x[4000:4010] += 0.8
    x += 0.02 * rng.standard_normal(t.size)
    return x.astype(np.float32)


def logmel(x, case):
    name, sr, n_fft, win, hop, n_mels, f_min, f_max, scale, norm, center, pad_mode = case
    mel = torchaudio.transforms.MelSpectrogram(
        sample_rate=sr, n_fft=n_fft, win_length=win, hop_length=hop, f_min=f_min, f_max=f_max,
        n_mels=n_mels, power=2.0, center=center, pad_mode=pad_mode, norm=norm, mel_scale=scale)
    db = torchaudio.transforms.AmplitudeToDB("power", top_db=None)
    return db(mel(torch.from_numpy(x))).numpy().astype(np.float32)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "tests/fixtures/logmel"
    os.makedirs(out, exist_ok=True)
    x = waveform()
    x.tofile(os.path.join(out, "input.f32"))
    with open(os.path.join(out, "cases.txt"), "w") as f:
        f.write("# name sample_rate n_fft win_length hop_length n_mels f_min f_max mel_scale norm center pad_mode frames\n")
        for case in CASES:
            y = logmel(x, case)
            y.tofile(os.path.join(out, case[0] + ".f32"))
            fields = [str(v) if v is not None else "none" for v in case]
            fields[10] = "1" if case[10] else "0"
            f.write(" ".join(fields + [str(y.shape[1])]) + "\n")
    print("torch", torch.__version__, "torchaudio", torchaudio.__version__)


if __name__ == "__main__":
    main()
