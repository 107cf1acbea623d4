#!/usr/bin/env python3
"""Frontend speed, Sky-Ear vs torchaudio, measured side by side in one run.

    /usr/bin/python3 bench/compare_frontend.py [--bench build/bin/frontend_bench] [--repeats 3]
    /usr/bin/python3 bench/compare_frontend.py --whole-process [--minutes 1 30 60] [--repeats 3]

Default mode: both compute the [64 x 96] log-Mel of one 0.96 s clip (15360 samples, 16 kHz,
n_fft 512, win 400, hop 160, centred reflect padding) on one thread: Sky-Ear's
LogMel::ComputeClip (Google Benchmark) and torchaudio MelSpectrogram + AmplitudeToDB under
inference_mode with torch.set_num_threads(1). Prints one line per mel scale with the
throughput ratio.

--whole-process: feature extraction of a long file as whole processes, start-up included:
`skyear features --input`, `skyear-data features --input` (the same command without LibTorch)
and bench/features_peer.py (Python + torchaudio + h5py), all with their default threads, on
files of --minutes minutes made by concatenating the 16 kHz mono recordings of --manifest
(16-bit WAV, 16 kHz: no resampling). Reports wall seconds, CPU seconds (user + system) and
peak RSS of each process (os.wait4), medians of the repeats, and the peer's wall time over
each program's.

Runs alternate so that machine load affects all; the median of the repeats is reported.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import time
import wave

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


def make_long_file(manifest, path, minutes, rate=16000):
    """Concatenates the manifest's mono recordings at `rate` (in manifest order, cycling) into a
    16-bit WAV of `minutes` minutes."""
    if os.path.exists(path):
        with wave.open(path) as w:
            if w.getnframes() == int(minutes * 60 * rate):
                return
    root = os.path.dirname(os.path.abspath(manifest))
    rows = list(csv.DictReader(open(manifest)))
    need, i, used = int(minutes * 60 * rate), 0, 0
    with wave.open(path + ".tmp", "wb") as out:
        out.setnchannels(1), out.setsampwidth(2), out.setframerate(rate)
        while need > 0:
            if i >= 10 * len(rows) and used == 0:
                sys.exit(f"{manifest}: no 16-bit mono recordings at {rate} Hz")
            r = rows[i % len(rows)]
            i += 1
            with wave.open(os.path.join(root, r["file"])) as w:
                if w.getframerate() != rate or w.getnchannels() != 1 or w.getsampwidth() != 2:
                    continue
                n = min(need, w.getnframes())
                out.writeframes(w.readframes(n))
                need, used = need - n, used + 1
    os.replace(path + ".tmp", path)


def run_process(argv, work):
    """Wall seconds, CPU seconds (user + system) and peak RSS in MiB of one whole process.
    Measured by GNU time: a child forked from this (torch-importing) process would report this
    process's RSS as its own peak, which Linux keeps across exec."""
    stats = os.path.join(work, "time.txt")
    t0 = time.perf_counter()
    r = subprocess.run(["/usr/bin/time", "-f", "%U %S %M", "-o", stats] + argv,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"{' '.join(argv)} failed ({r.returncode}):\n{r.stdout.decode(errors='replace')}")
    user, system, rss_kb = open(stats).read().split()[-3:]
    return wall, float(user) + float(system), float(rss_kb) / 1024.0


def whole_process(a, here):
    root = os.path.join(here, "..")
    config = os.path.join(root, "configs", "default.yaml")
    os.makedirs(a.work, exist_ok=True)
    programs = [
        ("skyear features", lambda i, o: [a.skyear, "--log-level", "warn", "features", "--config", config,
                                          "--input", i, "--output", o]),
        ("skyear-data features", lambda i, o: [a.skyear_data, "--log-level", "warn", "features", "--config", config,
                                               "--input", i, "--output", o]),
        ("python + torchaudio", lambda i, o: [sys.executable, os.path.join(here, "features_peer.py"), i, o]),
    ]
    if not os.path.exists("/usr/bin/time"):
        sys.exit("--whole-process needs GNU time (apt-get install time)")
    print(f"whole processes, {os.cpu_count()} cores, default threads; input: {a.manifest} recordings "
          f"concatenated, 16-bit mono 16 kHz WAV; median of {a.repeats} alternating runs; peer: torch "
          f"{torch.__version__}, torchaudio {torchaudio.__version__}")
    print(f"{'minutes':>7s}  {'program':22s} {'wall s':>7s} {'CPU s':>7s} {'peak RSS MiB':>12s}  peer wall / wall")
    for minutes in a.minutes:
        wav = os.path.join(a.work, f"dev_{minutes:g}min.wav")
        make_long_file(a.manifest, wav, minutes)
        runs = {name: [] for name, _ in programs}
        for r in range(a.repeats):
            order = programs if r % 2 == 0 else programs[::-1]
            for name, argv in order:
                out = os.path.join(a.work, f"out_{name.split()[0]}.h5")
                runs[name].append(run_process(argv(wav, out), a.work))
                os.remove(out)
        med = {name: [statistics.median(x[k] for x in v) for k in range(3)] for name, v in runs.items()}
        peer = med["python + torchaudio"][0]
        for name, (wall, cpu, rss) in med.items():
            print(f"{minutes:7g}  {name:22s} {wall:7.2f} {cpu:7.2f} {rss:12.0f}  {peer / wall:5.2f}x")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bench", default=os.path.join(here, "..", "build", "bin", "frontend_bench"))
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--whole-process", action="store_true", help="whole-process feature extraction of long files")
    p.add_argument("--minutes", type=float, nargs="+", default=[1, 30, 60])
    p.add_argument("--skyear", default=os.path.join(here, "..", "build", "bin", "skyear"))
    p.add_argument("--skyear-data", default=os.path.join(here, "..", "build", "bin", "skyear-data"))
    p.add_argument("--manifest", default=os.path.join(here, "..", "..", "shared", "data", "dev", "manifest.csv"))
    p.add_argument("--work", default="/tmp/skyear_compare_features", help="where the long files are made")
    a = p.parse_args()
    if a.whole_process:
        return whole_process(a, here)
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
