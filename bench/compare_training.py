#!/usr/bin/env python3
"""Training throughput, Sky-Ear vs Python eager PyTorch, measured in one run.

    /usr/bin/python3 bench/compare_training.py [--manifest ../shared/data/dev/manifest.csv] [--threads 2] [--no-cli]

Runs build/bin/train_bench (ref preset, batch 64, rho 0.1 and 0.75, mixing + log-Mel +
training step, 2 LibTorch threads, 2 loader workers) and bench/train_peer.py (the same model,
optimiser and data path in Python with torchaudio and a 2-worker DataLoader), and prints
samples/s of each and the ratio. Machine load affects both: they run back to back.
Sky-Ear tunes glibc malloc at start (core/allocator.h); the peer is also run with the same
tuning through glibc's environment variables, so both figures are shown.

Then (unless --no-cli) the `skyear train` program itself on the same manifest, ref preset,
global batch 64, the same threads in total: one process, and as many data-parallel ranks of
one thread each (`skyear launch ... train --distributed`, c10d/Gloo on loopback), from the
samples/s of the last of two short epochs in metrics.jsonl (the first holds the warm-up and
loader start). On a machine with that many cores both use the same hardware: the ranks win by
meeting at one all-reduce per step instead of a thread barrier in every operator; a Python
user could run DDP too, so this is the toolkit's default way to use the cores against an eager
single-process script, not faster kernels.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--manifest", default=os.path.join(HERE, "..", "..", "shared", "data", "dev", "manifest.csv"))
    p.add_argument("--bench", default=os.path.join(HERE, "..", "build", "bin", "train_bench"))
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--steps", type=int, default=12)
    p.add_argument("--skyear", default=os.path.join(HERE, "..", "build", "bin", "skyear"))
    p.add_argument("--no-cli", action="store_true", help="skip the skyear train / launch figures")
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

    plains = {}
    for rho in (10, 75):
        plain, same_malloc = peer(rho, os.environ), peer(rho, tuned)
        plains[rho] = plain
        print(f"rho {rho / 100:.2f}: skyear {ours[rho]:7.1f} samples/s   python eager {plain:7.1f} samples/s "
              f"(ratio {ours[rho] / plain:5.2f}x)   python eager with skyear's malloc settings {same_malloc:7.1f} "
              f"(ratio {ours[rho] / same_malloc:5.2f}x)")
    if a.no_cli:
        return
    with tempfile.TemporaryDirectory() as tmp:
        def train(rho, ranks):
            out = os.path.join(tmp, f"rho{rho}_{ranks}")
            args = ["train", "--config", os.path.join(HERE, "..", "configs", "default.yaml"), "--manifest", a.manifest,
                    "--scenario", "desert", "--model", "ref", "--mask-ratio", str(rho / 100), "--epochs", "2",
                    "--seed", "0", "--out", out, "--set", "train.batch_size=64",
                    "--set", f"train.samples_per_epoch={64 * a.steps}", "--set", "train.validation_samples=64",
                    "--set", "train.warmup_epochs=1", "--set", "train.norm_samples=64",
                    "--set", f"train.workers={max(1, 2 // ranks)}"]
            if ranks == 1:
                cmd = [a.skyear, "--threads", str(a.threads), "--log-level", "warn"] + args
            else:
                cmd = [a.skyear, "--log-level", "warn", "launch", "--nproc", str(ranks), "--", "--threads",
                       str(max(1, a.threads // ranks)), "--log-level", "warn"] + args + ["--distributed"]
            subprocess.run(cmd, check=True, capture_output=True, text=True)
            with open(os.path.join(out, "metrics.jsonl")) as f:
                return json.loads(f.read().strip().splitlines()[-1])["samples_per_s"]

        for rho in (10, 75):
            one, ranks = train(rho, 1), train(rho, a.threads)
            print(f"rho {rho / 100:.2f}: skyear train 1 process x {a.threads} threads {one:7.1f} samples/s "
                  f"(ratio {one / plains[rho]:5.2f}x)   {a.threads} ranks x 1 thread (--distributed) {ranks:7.1f} "
                  f"(ratio {ranks / plains[rho]:5.2f}x) against python eager {plains[rho]:7.1f}")


if __name__ == "__main__":
    main()
