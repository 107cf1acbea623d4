#!/usr/bin/env python3
"""Does a threshold hold on recordings calibration never heard? An offline study.

For every MAE of an evaluation folder (skyear evaluate, which writes scores/<...>.h5 for
each detector) this re-derives D_th from the model's calibration scores (calib_scores.h5
beside its calib.json) under each target-far tail rule of calibrate/threshold_policy.cpp
(empirical; exponential and GPD tail fits at a few tail fractions; recording-shift where the
score file names each window's background recording), then counts, on the
evaluation's held-out audio, the false alarms per hour and the detection per SNR at that
D_th, and SNR90 as evaluation/snr_curve.cpp interpolates it. A last row per detector, the
"held-out oracle", sets D_th on the held-out victim-free audio itself (a diagnostic, never
a policy): what the model could reach if its threshold transferred perfectly. No scoring is
repeated, so a 17-model sweep is studied in seconds.

The rules are re-implemented here to be studied without rebuilding; the script checks that
the toolkit's own threshold (calib.json's, or evaluate's for a baseline) is one of its
re-derived ones before it reports.
Needs python3-h5py and numpy (Debian packages).

  scripts/threshold_tail_study.py --eval EVAL_DIR [--target-far 1] [--out table.md]
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np


def load_scores(path):
    f = h5py.File(path, "r")
    s = f["window_score"][:]
    au = f["window_audio"][:]
    start = f["window_start_s"][:]
    hv = f["audio_has_victim"][:] > 0.5
    vs, ve = f["audio_victim_start_s"][:], f["audio_victim_end_s"][:]
    snr = f["audio_snr_db"][:]
    clip = float(f.attrs["clip_seconds"])
    audios = []
    order = np.argsort(au, kind="stable")
    bounds = np.searchsorted(au[order], np.arange(len(hv) + 1))
    for i in range(len(hv)):
        idx = order[bounds[i]:bounds[i + 1]]
        audios.append(dict(scores=s[idx], start=start[idx], victim=bool(hv[i]), vs=vs[i], ve=ve[i], snr=snr[i]))
    return audios, clip


def audio_score(a, clip):  # calibrate/scored_audio.cpp AudioScore
    if not a["victim"]:
        return a["scores"].max()
    overlap = np.minimum(a["ve"], a["start"] + clip) - np.maximum(a["vs"], a["start"])
    return a["scores"][overlap > 0].max()


def events(a, t):  # runs of windows above t
    f = a["scores"] > t
    return int(f[0]) + int(np.sum(f[1:] & ~f[:-1]))


def far_per_hour(audios, t, seconds):
    free = [a for a in audios if not a["victim"]]
    return sum(events(a, t) for a in free) / (len(free) * seconds / 3600.0)


def empirical_threshold(audios, target, seconds):  # threshold_policy.cpp TargetFar, walk down
    free = [a for a in audios if not a["victim"]]
    cand = np.unique(np.concatenate([a["scores"] for a in free]))[::-1]
    allowed = target * len(free) * seconds / 3600.0
    t = cand[0]
    for c in cand[1:]:
        if sum(events(a, c) for a in free) > allowed + 1e-9:
            break
        t = c
    return t


def tail_level(audios, target, seconds, fraction, exponential):  # threshold_policy.cpp FitFalseAlarmTail
    free = [a for a in audios if not a["victim"]]
    allv = np.sort(np.concatenate([a["scores"] for a in free]))
    above = max(1, int(round(fraction * len(allv))))
    base = np.nextafter(allv[len(allv) - min(above, len(allv))], -np.inf)
    excess = []
    for a in free:
        peak, run = 0.0, False
        for s in a["scores"]:
            if s > base:
                peak = max(peak, s) if run else s
                run = True
            elif run:
                excess.append(peak - base)
                run = False
        if run:
            excess.append(peak - base)
    excess = np.sort(np.array(excess))
    n = len(excess)
    rate = n / (len(free) * seconds / 3600.0)
    if exponential:
        shape, scale = 0.0, excess.mean()
    else:
        p = (np.arange(1, n + 1) - 0.35) / n
        a0, a1 = excess.mean(), np.mean((1 - p) * excess)
        d = a0 - 2 * a1
        shape, scale = (2 - a0 / d, 2 * a0 * a1 / d) if d > 0 and a0 > 0 else (-1.0, excess[-1])
    if target >= rate:
        return base
    ratio = target / rate
    if abs(shape) < 1e-9:
        return base - scale * math.log(ratio)
    return base + scale / shape * (ratio ** (-shape) - 1)


def t_survival(t, nu):  # threshold_policy.cpp StudentTSurvival (A&S 26.7.3 / 26.7.4)
    x = abs(t)
    theta = math.atan(x / math.sqrt(nu))
    c2, sn = math.cos(theta) ** 2, math.sin(theta)
    if nu % 2 == 0:
        term = total = 1.0
        for k in range(2, nu - 1, 2):
            term *= c2 * (k - 1) / k
            total += term
        a = sn * total
    else:
        total = 0.0
        if nu > 1:
            term = total = math.cos(theta)
            for k in range(3, nu - 1, 2):
                term *= c2 * (k - 1) / k
                total += term
        a = 2 / math.pi * (theta + sn * total)
    upper = 0.5 * (1 - a)
    return upper if t >= 0 else 1 - upper


def recording_shift_level(path, target, seconds):  # threshold_policy.cpp FitRecordingShift
    """None when the score file does not name each window's recording (made before it did)."""
    f = h5py.File(path, "r")
    if "window_recording" not in f:
        return None
    s, lab, rec, au = f["window_score"][:], f["window_label"][:], f["window_recording"][:], f["window_audio"][:]
    free = lab == 0
    s, rec, au = s[free], rec[free], au[free]
    if (rec < 0).any() or len(np.unique(rec)) < 3:
        return None
    hours = len(np.unique(au)) * seconds / 3600.0
    recs = np.unique(rec)
    offset = {g: np.median(s[rec == g]) for g in recs}
    o = np.array([offset[g] for g in recs])
    g = len(o)
    mean, sd = o.mean(), o.std(ddof=1)
    e = s - np.array([offset[x] for x in rec])
    # f(x), the runs per hour with the residuals above x on (windows of one audio are
    # consecutive in the file), made non-increasing in x: a step at each level
    order = np.argsort(-e, kind="stable")
    on = np.zeros(len(e), bool)
    same_left = np.r_[False, au[1:] == au[:-1]]
    same_right = np.r_[au[1:] == au[:-1], False]
    events, env, levels, steps = 0, 0, [], []
    for j, i in enumerate(order):
        events += 1 - int(same_left[i] and on[i - 1]) - int(same_right[i] and on[i + 1])
        on[i] = True
        if (j + 1 == len(order) or e[order[j + 1]] < e[i]) and events > env:
            levels.append(e[i])
            steps.append((events - env) / hours)
            env = events
    spread = sd * math.sqrt(1 + 1 / g)

    def expected(t):  # sum_j step_j P(offset > t - level_j), offset ~ mean + spread t(g - 1)
        if spread <= 0:
            return sum(st for lv, st in zip(levels, steps) if t - mean - lv < 0)
        return sum(st * t_survival((t - mean - lv) / spread, g - 1) for lv, st in zip(levels, steps))

    lo, hi = mean + e.min(), mean + e.max() + 1e-9
    grow = 0
    while expected(hi) > target and grow < 200:
        hi += max(spread, 1e-9) * (grow + 1)
        grow += 1
    if expected(lo) <= target:
        return lo
    for _ in range(200):
        if hi - lo <= 1e-12 * (abs(hi) + 1):
            break
        mid = 0.5 * (lo + hi)
        if expected(mid) > target:
            lo = mid
        else:
            hi = mid
    return hi


def snr_at(curve, level):  # evaluation/snr_curve.cpp SnrAtDetectionRate
    """(value for the median: the lowest SNR when reached there, NaN when never; text for the table)"""
    curve = sorted(curve)
    if curve[0][1] >= level:
        return curve[0][0], f"<={curve[0][0]:g}"
    for (x0, y0), (x1, y1) in zip(curve, curve[1:]):
        if y1 >= level:
            text = f"{x0 + (level - y0) * (x1 - x0) / (y1 - y0):.2f}"
            return float(text), text  # the median of the values shown
    return float("nan"), "n.r."


def detection_curve(audios, t, clip):
    by = {}
    for a in audios:
        if a["victim"]:
            key = round(float(a["snr"]))
            by.setdefault(key, []).append(audio_score(a, clip) > t)
    return [(k, float(np.mean(v))) for k, v in sorted(by.items())]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--eval", required=True, help="skyear evaluate output folder (summary.json, scores/)")
    ap.add_argument("--target-far", type=float, default=1.0)
    ap.add_argument("--seconds", type=float, default=12.0, help="test audio duration (data.test_audio.duration_seconds)")
    ap.add_argument("--fractions", type=float, nargs="+", default=[0.05, 0.1, 0.2])
    ap.add_argument("--out", help="markdown table (default: print)")
    a = ap.parse_args()
    summary = json.load(open(os.path.join(a.eval, "summary.json")))
    rules = ([("empirical", None, None)] + [(k, f, k == "exponential") for k in ("exponential", "gpd") for f in a.fractions] +
             [("recording-shift", None, None)])
    rows, pooled = [], {}
    for scen, sj in summary["scenarios"].items():
        for m in sj["models"]:
            if m["detector"] == "mae":
                calib_file = m["calibration"]
                calib = json.load(open(calib_file))
                cal_path = os.path.join(os.path.dirname(calib_file), calib["scores_file"])
                cal, clip = load_scores(cal_path)
                recorded, name_shown = calib["threshold"], calib_file
            elif "calibration_scores_file" in m.get("scoring", {}):  # a baseline, calibrated by evaluate
                cal_path = os.path.join(a.eval, m["scoring"]["calibration_scores_file"])
                cal, clip = load_scores(cal_path)
                recorded, name_shown = m["threshold"], m["detector"]
            else:
                continue
            ev, _ = load_scores(os.path.join(a.eval, m["scores_file"]))
            emp = empirical_threshold(cal, a.target_far, a.seconds)
            thresholds = {}
            for name, frac, expo in rules + [("held-out oracle", None, None)]:
                if name == "held-out oracle":  # a diagnostic, not a policy: D_th set on the test audio itself
                    t = empirical_threshold(ev, a.target_far, a.seconds)
                elif name == "empirical":
                    t = emp
                elif name == "recording-shift":
                    level = recording_shift_level(cal_path, a.target_far, a.seconds)
                    if level is None:  # a score file without window recordings: the rule falls back
                        continue
                    t = max(emp, level)
                else:
                    t = max(emp, tail_level(cal, a.target_far, a.seconds, frac, expo))
                thresholds[(name, frac)] = t
            # The toolkit's D_th is one of the rules (the one its run used), re-derived here.
            if not any(abs(t - recorded) <= 1e-6 * max(1.0, abs(t)) for k, t in thresholds.items() if k[0] != "held-out oracle"):
                sys.exit(f"{name_shown}: the toolkit's threshold {recorded} is none of the re-derived ones {thresholds}")
            for (name, frac), t in thresholds.items():
                label = name if frac is None else f"{name} {frac:g}"
                far = far_per_hour(ev, t, a.seconds)
                curve = detection_curve(ev, t, clip)
                snr90, snr90_text = snr_at(curve, 0.9)
                rows.append((scen, m["detector"], m.get("mask_ratio"), label, t, far_per_hour(cal, t, a.seconds), far, snr90_text))
                p = pooled.setdefault((m["detector"], label), [0.0, 0, []])
                p[0] += far
                p[1] += 1
                p[2].append(snr90)
    lines = [f"Tail rules of target-far at {a.target_far:g} false alarm(s) per hour, thresholds from each model's "
             f"calibration scores, counted on the held-out audio of {a.eval}", "",
             "| scenario | detector | rho | rule | D_th | calib FA/h | held-out FA/h | SNR90 dB |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        rho = "-" if r[2] is None else f"{r[2]:.3f}"
        lines.append(f"| {r[0]} | {r[1]} | {rho} | {r[3]} | {r[4]:.4f} | {r[5]:.1f} | {r[6]:.1f} | {r[7]} |")
    lines += ["", "| detector | rule | models | mean held-out FA/h | median SNR90 dB | not reaching 90% |", "|---|---|---|---|---|---|"]
    for (detector, label), (far, n, s90) in pooled.items():
        s = np.array(s90)
        lines.append(f"| {detector} | {label} | {n} | {far / n:.2f} | {np.nanmedian(s):.2f} | {int(np.isnan(s).sum())} |")
    text = "\n".join(lines) + "\n"
    if a.out:
        open(a.out, "w").write(text)
    print(text)


if __name__ == "__main__":
    main()
