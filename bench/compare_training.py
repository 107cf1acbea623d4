#!/usr/bin/env python3
"""Training throughput, Sky-Ear vs Python eager PyTorch, fp32 and bf16, measured in one run.

    /usr/bin/python3 bench/compare_training.py [--manifest ../shared/data/dev/manifest.csv] [--threads 2]
        [--steps 12] [--ranks] [--train-bench]

For rho 0.1 and 0.75 (ref preset, batch 64, desert mixes of the manifest, the same threads
everywhere), back to back on the same machine:

- `skyear train` itself, one process, `train.precision=fp32` and `=bf16` (CPU autocast of the
  forward pass; weights and AdamW state fp32): samples/s of the last of two short epochs in
  metrics.jsonl (the first holds the warm-up and the loader start), and the step loop's share
  of that epoch (step_seconds / seconds: the rest is the wait for the data loader's mixes and
  log-Mels, which run on the same cores);
- bench/train_peer.py, the same model, optimiser and data path in eager Python with
  torchaudio and a 2-worker DataLoader, in fp32 and under torch.autocast("cpu", bfloat16);
- with --ranks: `skyear launch --nproc THREADS -- train --distributed` (ranks of one thread
  each, c10d/Gloo on loopback), in both precisions;
- with --train-bench: build/bin/train_bench (the C++ benchmark of mixing + log-Mel + step,
  fp32).

The ratios are against the eager fp32 peer of the same run. Machine load affects every row:
run it on an idle machine. Needs Debian's python3-torch and python3-torchaudio.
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
    p.add_argument("--ranks", action="store_true", help="also data-parallel ranks of one thread each")
    p.add_argument("--train-bench", action="store_true", help="also the C++ train_bench (fp32)")
    a = p.parse_args()
    print(f"ref preset, batch 64, {a.threads} threads, {a.steps} steps per epoch, desert mixes from {a.manifest}")

    def peer(rho, bf16):
        cmd = [sys.executable, os.path.join(HERE, "train_peer.py"), "--manifest", a.manifest, "--rho", str(rho / 100),
               "--steps", str(a.steps), "--threads", str(a.threads)] + (["--bf16"] if bf16 else [])
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        return json.loads(out.strip().splitlines()[-1])["samples_per_s"]

    with tempfile.TemporaryDirectory() as tmp:
        def train(rho, ranks, precision):
            out = os.path.join(tmp, f"rho{rho}_{ranks}_{precision}")
            args = ["train", "--config", os.path.join(HERE, "..", "configs", "default.yaml"), "--manifest", a.manifest,
                    "--scenario", "desert", "--model", "ref", "--mask-ratio", str(rho / 100), "--epochs", "2",
                    "--seed", "0", "--out", out, "--set", "train.batch_size=64",
                    "--set", f"train.samples_per_epoch={64 * a.steps}", "--set", "train.validation_samples=64",
                    "--set", "train.warmup_epochs=1", "--set", "train.norm_samples=64",
                    "--set", f"train.workers={max(1, 2 // ranks)}", "--set", f"train.precision={precision}"]
            if ranks == 1:
                cmd = [a.skyear, "--threads", str(a.threads), "--log-level", "warn"] + args
            else:
                cmd = [a.skyear, "--log-level", "warn", "launch", "--nproc", str(ranks), "--", "--threads",
                       str(max(1, a.threads // ranks)), "--log-level", "warn"] + args + ["--distributed"]
            subprocess.run(cmd, check=True, capture_output=True, text=True)
            with open(os.path.join(out, "metrics.jsonl")) as f:
                last = json.loads(f.read().strip().splitlines()[-1])
            return last["samples_per_s"], last.get("step_seconds", 0) / last["seconds"]

        for rho in (10, 75):
            base = peer(rho, False)
            peer_bf16 = peer(rho, True)
            print(f"rho {rho / 100:.2f}: python eager fp32 {base:7.1f} samples/s   python eager bf16 autocast "
                  f"{peer_bf16:7.1f} ({peer_bf16 / base:4.2f}x)")
            for precision in ("fp32", "bf16"):
                rate, share = train(rho, 1, precision)
                line = (f"rho {rho / 100:.2f}: skyear train {precision}, 1 process x {a.threads} threads {rate:7.1f} "
                        f"samples/s ({rate / base:4.2f}x the eager fp32 peer), steps {100 * share:3.0f}% of the epoch")
                if a.ranks:
                    ranks_rate, _ = train(rho, a.threads, precision)
                    line += f"   {a.threads} ranks x 1 thread {ranks_rate:7.1f} ({ranks_rate / base:4.2f}x)"
                print(line)

    if a.train_bench:
        env = dict(os.environ, SKYEAR_BENCH_MANIFEST=os.path.abspath(a.manifest), SKYEAR_THREADS=str(a.threads))
        out = subprocess.run([a.bench, "--benchmark_format=json"], check=True, capture_output=True, text=True,
                             env=env).stdout
        for b in json.loads(out)["benchmarks"]:
            print(f"train_bench {b['name']}: {b['samples_per_s']:7.1f} samples/s (fp32)")


if __name__ == "__main__":
    main()
