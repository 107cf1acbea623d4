#!/usr/bin/env python3
"""Training throughput, Sky-Ear vs Python eager PyTorch, measured in one run.

    /usr/bin/python3 bench/compare_training.py [--manifest ../shared/data/dev/manifest.csv] [--threads 2]

Runs build/bin/train_bench (ref preset, batch 64, rho 0.1 and 0.75, mixing + log-Mel +
training step, 2 LibTorch threads, 2 loader workers) and bench/train_peer.py (the same model,
optimiser and data path in Python with torchaudio and a 2-worker DataLoader), and prints
samples/s of each and the ratio. Machine load affects both: they run back to back.
Sky-Ear tunes glibc malloc at start (core/allocator.h); the peer is also run with the same
tuning through glibc's environment variables, so both figures are shown.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--manifest", default=os.path.join(HERE, "..", "..", "shared", "data", "dev", "manifest.csv"))
    p.add_argument("--bench", default=os.path.join(HERE, "..", "build", "bin", "train_bench"))
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--steps", type=int, default=12)
    a = p.parse_args()
    env = dict(os.environ, SKYEAR_BENCH_MANIFEST=os.path.abspath(a.manifest), SKYEAR_THREADS=str(a.threads))
    out = subprocess.run([a.bench, "--benchmark_format=json"], check=True, capture_output=True, text=True, env=env).stdout
    ours = {int(b["name"].split("/")[1]): b["samples_per_s"] for b in json.loads(out)["benchmarks"]}
    print(f"ref preset, batch 64, {a.threads} threads, desert mixes from {a.manifest}")
    tuned = dict(os.environ, MALLOC_MMAP_THRESHOLD_="33554432", MALLOC_TRIM_THRESHOLD_="1073741824")

    def peer(rho, peer_env):
        out = subprocess.run([sys.executable, os.path.join(HERE, "train_peer.py"), "--manifest", a.manifest,
                              "--rho", str(rho / 100), "--steps", str(a.steps), "--threads", str(a.threads)],
                             check=True, capture_output=True, text=True, env=peer_env).stdout
        return json.loads(out.strip().splitlines()[-1])["samples_per_s"]

    for rho in (10, 75):
        plain, same_malloc = peer(rho, os.environ), peer(rho, tuned)
        print(f"rho {rho / 100:.2f}: skyear {ours[rho]:7.1f} samples/s   python eager {plain:7.1f} samples/s "
              f"(ratio {ours[rho] / plain:5.2f}x)   python eager with skyear's malloc settings {same_malloc:7.1f} "
              f"(ratio {ours[rho] / same_malloc:5.2f}x)")


if __name__ == "__main__":
    main()
