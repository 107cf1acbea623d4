#!/usr/bin/env python3
"""Reference peer: torchaudio MelSpectrogram + AmplitudeToDB on a float32 file.

    /usr/bin/python3 scripts/torchaudio_logmel.py IN.f32 OUT.f32 SR N_FFT WIN HOP N_MELS F_MIN F_MAX SCALE NORM CENTER PAD_MODE AMIN

Writes [n_mels, frames] float32 little-endian row-major; prints the frame count.
Used by tests/frontend/log_mel_test.cpp (live parity).
"""
import sys

import numpy as np
import torch
import torchaudio


def main():
    a = sys.argv[1:]
    x = torch.from_numpy(np.fromfile(a[0], dtype=np.float32))
    sr, n_fft, win, hop, n_mels = (int(v) for v in a[2:7])
    f_min, f_max = float(a[7]), float(a[8])
    scale, norm = a[9], (None if a[10] == "none" else a[10])
    center, pad_mode, amin = a[11] == "1", a[12], float(a[13])
    mel = torchaudio.transforms.MelSpectrogram(
        sample_rate=sr, n_fft=n_fft, win_length=win, hop_length=hop, f_min=f_min, f_max=f_max,
        n_mels=n_mels, power=2.0, center=center, pad_mode=pad_mode, norm=norm, mel_scale=scale)
    db = torchaudio.transforms.AmplitudeToDB("power", top_db=None)
    db.amin = amin
    y = db(mel(x)).numpy().astype(np.float32)
    y.tofile(a[1])
    print(y.shape[1])


if __name__ == "__main__":
    main()
