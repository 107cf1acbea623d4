#!/usr/bin/env python3
"""What a change of background recording does to an exported Sentinel's score, clip by clip.

Usage: /usr/bin/python3 scripts/splice_scores.py MODEL.pt EVAL/summary.json [--pairs 60] [--seed 1]

Takes the UAV recordings of an evaluation (`skyear evaluate`'s summary.json, background_files:
the held-out recordings, numbered slices joined in order), levels each once as the audio pool
does (active level: 50 ms frames within 30 dB of the loudest, at 75 dB SPL on a 120 dB SPL full
scale, i.e. -45 dBFS), and for random pairs A, B of recordings scores three 0.96 s clips with the
archive: A alone, B alone, and A's first half going on into B's second half through a 20 ms
equal-power crossfade, as test audio does when a recording runs out. B is also raised or lowered
by a level step (-6 .. 6 dB). Prints, per step, the spliced clips' scores in median absolute
deviations (MADs) of the pure clips' scores, and the per-frame squared reconstruction error of
the spliced clip beyond that of the same frames in the pure clips, by 8-frame column, so that one
can see whether the error rises only next to the change or over a whole half of the clip.
No victim and no ambience are added: it isolates the change. Scores are the archive's `forward`
of one clip (no k of n), in fp32.
"""
import argparse
import json
import math
import random

import numpy as np
import torch
import torchaudio

CLIP = 15360          # 0.96 s at 16 kHz
FADE = 320            # 20 ms, corpus.crossfade_seconds
LEVEL_DBFS = 75.0 - 120.0  # uav_db_spl on the array's full_scale_db_spl
STEPS_DB = (-6.0, -3.0, 0.0, 3.0, 6.0)


def recordings(summary_path):
    files = json.load(open(summary_path))["scenarios"]
    files = next(iter(files.values()))["background_files"]
    groups = {}
    for f in files:
        if "/uav/" in f:
            groups.setdefault(f.rsplit("_", 2)[0], []).append(f)
    out = {}
    for name, parts in sorted(groups.items()):
        xs = []
        for f in sorted(parts):
            w, sr = torchaudio.load(f)
            w = w.mean(0)
            if sr != 16000:
                w = torchaudio.functional.resample(w, sr, 16000)
            xs.append(w)
        x = torch.cat(xs)
        if len(x) < 2 * CLIP:
            continue
        power = x[: len(x) // 800 * 800].reshape(-1, 800).pow(2).mean(1)
        db = 10 * torch.log10(power + 1e-20)
        active = power[db >= db.max() - 30].mean().sqrt()
        out[name] = x / active * 10 ** (LEVEL_DBFS / 20)
    return out


def splice(a, b):
    t = torch.linspace(0, 1, FADE)
    h = CLIP // 2 - FADE // 2
    mid = a[h:h + FADE] * torch.cos(t * math.pi / 2) + b[h:h + FADE] * torch.sin(t * math.pi / 2)
    return torch.cat([a[:h], mid, b[h + FADE:]])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("model")
    p.add_argument("summary")
    p.add_argument("--pairs", type=int, default=60)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    torch.set_num_threads(1)
    m = torch.jit.load(a.model).eval()
    recs = recordings(a.summary)
    names = sorted(recs)
    rng = random.Random(a.seed)
    scores = {s: [] for s in STEPS_DB}
    excess = {s: [] for s in STEPS_DB}
    for _ in range(a.pairs):
        ka, kb = rng.sample(names, 2)
        A, B = recs[ka], recs[kb]
        sa, sb = rng.randrange(len(A) - CLIP), rng.randrange(len(B) - CLIP)
        ca, cb = A[sa:sa + CLIP], B[sb:sb + CLIP]
        for step in STEPS_DB:
            cb2 = cb * 10 ** (step / 20)
            x = torch.stack([ca, cb2, splice(ca, cb2)])
            with torch.inference_mode():
                lm = m.logmel(x)[:, :, :96]
                sc = m(lm)
                err = ((m.reconstruct(lm) - lm) ** 2).mean(1)  # [3, frames]
            scores[step].append(sc.numpy())
            excess[step].append((err[2] - torch.cat([err[0, :48], err[1, 48:]])).numpy())
    pure = np.concatenate([np.array(scores[0.0])[:, 0], np.array(scores[0.0])[:, 1]])
    med = np.median(pure)
    mad = 1.4826 * np.median(np.abs(pure - med))
    print(f"splice_scores: model {a.model}, recordings of {a.summary} ({len(names)} UAV recordings, each levelled once "
          f"to {LEVEL_DBFS:.0f} dBFS active level), {a.pairs} pairs, seed {a.seed}, {FADE / 16:.0f} ms crossfade, fp32, "
          f"one clip per score (no k of n)")
    print(f"pure clips: median score {med:.3f}, MAD {mad:.3f}, highest {pure.max():.3f} ({(pure.max() - med) / mad:.1f} MADs)")
    print("| level step of B | spliced: median / highest score, in MADs above the pure median | spliced above both its pure clips | "
          "per-frame squared error beyond the pure clips', by 8-frame column (dB^2) |")
    print("| --- | --- | --- | --- |")
    for step in STEPS_DB:
        v = np.array(scores[step])
        s, top = v[:, 2], np.maximum(v[:, 0], v[:, 1])
        cols = np.array(excess[step]).mean(0).reshape(12, 8).mean(1)
        print(f"| {step:+.0f} dB | {(np.median(s) - med) / mad:+.1f} / {(s.max() - med) / mad:+.1f} | {np.mean(s > top):.0%} | "
              + " ".join(f"{c:+.1f}" for c in cols) + " |")


if __name__ == "__main__":
    main()
