#!/usr/bin/env python3
"""Frontend speed, Sky-Ear vs torchaudio, measured side by side in one run.

    /usr/bin/python3 bench/compare_frontend.py [--bench build/bin/frontend_bench] [--repeats 3]

Both compute the [64 x 96] log-Mel of one 0.96 s clip (15360 samples, 16 kHz, n_fft 512,
win 400, hop 160, centred reflect padding) on one thread: Sky-Ear's LogMel::ComputeClip
(Google Benchmark) and torchaudio MelSpectrogram + AmplitudeToDB under inference_mode with
torch.set_num_threads(1). Runs alternate so that machine load affects both; the median of
the repeats is reported. Prints one line per mel scale with the throughput ratio.
"""
import argparse
import json
import os
import statistics
import subprocess
import time

import torch
import torchaudio


def torchaudio_us_per_clip(scale, norm, seconds=1.5):
    mel = torchaudio.transforms.MelSpectrogram(
        sample_rate=16000, n_fft=512, win_length=400, hop_length=160, n_mels=64, power=2.0,
        center=True, pad_mode="reflect", mel_scale=scale, norm=norm)
    db = torchaudio.transforms.AmplitudeToDB("power", top_db=None)
    x = torch.randn(15360) * 0.1
    with torch.inference_mode():
        for _ in range(50):
            y = db(mel(x))[:, :96]
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            for _ in range(100):
                y = db(mel(x))[:, :96]
            n += 100
        elapsed = time.perf_counter() - t0
    assert tuple(y.shape) == (64, 96)
    return elapsed / n * 1e6


def skyear_us_per_clip(bench, name):
    out = subprocess.run([bench, "--benchmark_format=json", "--benchmark_min_time=1.5",
                          f"--benchmark_filter=BM_LogMelClip/{name}$"],
                         check=True, capture_output=True, text=True).stdout
    runs = json.loads(out)["benchmarks"]
    assert runs, f"no benchmark matched {name}"
    return runs[0]["cpu_time"]  # microseconds (the benchmark's unit)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bench", default=os.path.join(here, "..", "build", "bin", "frontend_bench"))
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    torch.set_num_threads(1)
    print(f"peer: torch {torch.__version__}, torchaudio {torchaudio.__version__}, 1 thread; "
          f"clip 15360 samples -> 64 x 96 log-Mel; median of {a.repeats} alternating runs")
    for name, scale, norm in (("htk", "htk", None), ("slaney", "slaney", "slaney")):
        ours, theirs = [], []
        for _ in range(a.repeats):
            ours.append(skyear_us_per_clip(a.bench, name))
            theirs.append(torchaudio_us_per_clip(scale, norm))
        o, t = statistics.median(ours), statistics.median(theirs)
        print(f"{name:7s} skyear {o:8.1f} us/clip ({1e6 / o:8.0f} clips/s)   torchaudio {t:8.1f} us/clip "
              f"({1e6 / t:7.0f} clips/s)   ratio {t / o:5.2f}x")


if __name__ == "__main__":
    main()
