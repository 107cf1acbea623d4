#!/usr/bin/env python3
"""Python + torchaudio peer of `skyear features --input`, as a whole process.

    /usr/bin/python3 bench/features_peer.py IN.wav OUT.h5 [--hop S] [--channel C]

What one writes in Python for the same job: torchaudio.load the whole file, mix down (or pick
a channel), torchaudio.functional.resample to 16 kHz where the file has another rate, cut clips
of 15360 samples every hop, MelSpectrogram + AmplitudeToDB (the default config's frontend:
n_fft 512, win 400, hop 160, 64 mels, htk, power 2, centred reflect padding, amin 1e-10) clip
by clip (--batch 1, the fastest here: batches of 4 to 256 clips took 1x to 10x as long, their
multi-megabyte temporaries faulting in fresh pages; all 1875 clips of 30 minutes at once held
1.3 GB), the first 96 frames of each, normalisation statistics, and h5py writes
/logmel and /clip_index with the same attributes as the toolkit's store. Used by
bench/compare_frontend.py --whole-process.
"""
import argparse
import json

import h5py
import numpy as np
import torch
import torchaudio

SR, N_FFT, WIN, HOP, N_MELS, N_FRAMES, AMIN = 16000, 512, 400, 160, 64, 96, 1e-10


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("--hop", type=float, default=0.0)
    p.add_argument("--channel", type=int, default=-1)
    p.add_argument("--batch", type=int, default=1, help="clips per MelSpectrogram call")
    a = p.parse_args()
    x, rate = torchaudio.load(a.input)  # [channels, frames] float32
    x = x.mean(0) if a.channel < 0 else x[a.channel]
    if rate != SR:
        x = torchaudio.functional.resample(x, rate, SR)
    clip = N_FRAMES * HOP
    hop = round(a.hop * SR) if a.hop > 0 else clip
    clips = x.unfold(0, clip, hop)  # [n, clip], a view
    mel = torchaudio.transforms.MelSpectrogram(
        sample_rate=SR, n_fft=N_FFT, win_length=WIN, hop_length=HOP, n_mels=N_MELS, power=2.0,
        center=True, pad_mode="reflect", mel_scale="htk", norm=None)
    db = torchaudio.transforms.AmplitudeToDB("power", top_db=None)
    db.amin = AMIN
    y = np.empty((clips.shape[0], N_MELS, N_FRAMES), dtype=np.float32)
    with torch.inference_mode():
        for i in range(0, clips.shape[0], a.batch):
            y[i:i + a.batch] = db(mel(clips[i:i + a.batch]))[:, :, :N_FRAMES].numpy()
    v = y.astype(np.float64)
    mean = float(v.mean())
    std = max(1e-6, float(np.sqrt(max(0.0, (v * v).mean() - mean * mean))))
    with h5py.File(a.output, "w") as f:
        d = f.create_dataset("logmel", data=y)
        for k, val in (("sample_rate", SR), ("n_fft", N_FFT), ("win_length", WIN), ("hop_length", HOP),
                       ("n_mels", N_MELS), ("n_frames", N_FRAMES), ("f_min", 0.0), ("f_max", SR / 2),
                       ("mel_scale", "htk"), ("norm", "none"), ("power", 2.0), ("center", 1),
                       ("pad_mode", "reflect"), ("amin", AMIN), ("norm_mean", mean), ("norm_std", std),
                       ("provenance", json.dumps({"input": a.input, "peer": "torchaudio " + torchaudio.__version__}))):
            d.attrs[k] = val
        f.create_dataset("clip_index", data=np.arange(y.shape[0], dtype=np.int64))
    print(f"features_peer: {y.shape[0]} clips of [{N_MELS} x {N_FRAMES}] -> {a.output}; norm mean {mean:.6g} dB, std {std:.6g} dB")


if __name__ == "__main__":
    main()
